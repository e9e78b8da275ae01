"""The in-process twin's console on a pseudo-terminal, so that every host
tool talks to the twin the view drives as to a board: `wiiarm status
--port /dev/pts/N`, `wiiarm record --port /dev/pts/N`, `wiiarm tune`.

Lines typed on the pty go to the twin's console (between two control
ticks); its replies and events come back, and telemetry once the pty's
user turned it on. Like a device's serial port it pushes back: what the
reader has no room for waits, up to OUT_LIMIT bytes; telemetry lines that
would not fit then are dropped whole (counted in `dropped`), never part of
a line, and replies are never dropped.
"""

import os
import select
import threading
import tty

OUT_LIMIT = 64 * 1024
MAX_LINE = 512


class PtyConsole:
    def __init__(self):
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)            # no echo, no line editing: a serial port
        os.set_blocking(self._master, False)
        self.path = os.ttyname(self._slave)
        self._out = bytearray()
        self._lock = threading.Lock()
        self._wake_r, self._wake_w = os.pipe()
        self._stop = threading.Event()
        self._thread = None
        self.dropped = 0

    def start(self, on_line):
        self._on_line = on_line
        self._thread = threading.Thread(target=self._run, name="wiiarm-view-pty", daemon=True)
        self._thread.start()

    def stop(self):
        self._stop.set()
        os.write(self._wake_w, b"x")
        if self._thread is not None:
            self._thread.join(timeout=2)
        for fd in (self._master, self._slave, self._wake_r, self._wake_w):
            try:
                os.close(fd)
            except OSError:
                pass

    def send(self, line, droppable=False):
        data = line.encode("ascii", errors="replace") + b"\n"
        with self._lock:
            if droppable and len(self._out) + len(data) > OUT_LIMIT:
                self.dropped += 1
                return
            self._out += data
        os.write(self._wake_w, b"x")

    def _run(self):
        buf = bytearray()
        while not self._stop.is_set():
            with self._lock:
                want_write = bool(self._out)
            readable, writable, _ = select.select([self._master, self._wake_r],
                                                  [self._master] if want_write else [], [], 0.5)
            if self._wake_r in readable:
                os.read(self._wake_r, 4096)
            if self._master in readable:
                try:
                    data = os.read(self._master, 4096)
                except (BlockingIOError, InterruptedError):
                    data = b""
                except OSError:        # nobody has the pty open now (EIO): wait for one
                    self._stop.wait(0.1)
                    data = b""
                buf += data
                while True:
                    cut = min((i for i in (buf.find(b"\n"), buf.find(b"\r")) if i >= 0), default=-1)
                    if cut < 0:
                        if len(buf) > MAX_LINE:   # no line break in sight: not a console line
                            buf.clear()
                        break
                    raw = bytes(buf[:cut])
                    del buf[:cut + 1]
                    self._line(raw)
            if self._master in writable:
                with self._lock:
                    chunk = bytes(self._out[:4096])
                try:
                    n = os.write(self._master, chunk)
                except (BlockingIOError, InterruptedError):
                    n = 0
                except OSError:
                    n = 0
                    self._stop.wait(0.1)
                with self._lock:
                    del self._out[:n]

    def _line(self, raw):
        # Every byte as typed: the firmware's console judges the line (a
        # control byte or a non-ASCII one gets its `err bad_char`).
        self._on_line(raw.decode("latin-1"))
