"""--port DEV: a board's telemetry live, through the device client
(wiiarm.device) and the telemetry decoder (wiiarm.telemetry).

One thread pumps the port (records and events arrive through the Device's
callbacks); the page's console commands share the Device, which takes one
command at a time. When the port goes away (a cable pulled, the board
reset) the view says so and opens it again every RETRY_S until it is back;
the records before stay (the trail goes on from where the board is then).
"""

import threading

from wiiarm.cli import UserError
from wiiarm.device import Device
from wiiarm.telemetry import TelemetryError, decode
from wiiarm.view.sources import Update, apply_param_events

RETRY_S = 1.0
PUMP_S = 0.02


class DeviceSource:
    kind = "device"
    writable = True

    def __init__(self, port, timeout=2.0, device_class=Device):
        self.port = port
        self.timeout = timeout
        self._device_class = device_class
        self._lock = threading.Lock()
        self._pending = Update()
        self._stop = threading.Event()
        self.bad_records = 0
        self.gaps = 0            # records the board sent that never arrived (tick numbers)
        self._last_tick = None
        self._tick_step = 1
        self.dev = None
        self.entries, self.values = [], {}   # filled by _open (events may arrive while it opens)
        self._reread = False     # a settings event: read the values again (in the pump thread)
        self._rearm = False      # the board booted: its telemetry is off again
        self._open()             # the first open must work: a wrong port is an error now
        ident = self.dev.id()
        self.arm = ident["arm"]
        self.joints = ident["joints"]
        self.dh_hash = ident.get("dh_hash")
        self._thread = threading.Thread(target=self._run, name="wiiarm-view-device", daemon=True)

    def _open(self):
        dev = self._device_class(self.port, timeout=self.timeout, on_event=self._on_event,
                                 on_telemetry=self._on_telemetry)
        try:
            self.entries = dev.param_entries(True)
            self.values = {e["name"]: e["value"] for e in self.entries}
            ctl, tlm = self.values.get("ctl.hz"), self.values.get("tlm.hz")
            if isinstance(ctl, int) and isinstance(tlm, int) and tlm > 0:
                self._tick_step = max(1, ctl // tlm)
            dev.telemetry_on(True)
        except BaseException:
            dev.close()
            raise
        self.dev = dev
        self._last_tick = None

    def start(self):
        with self._lock:
            self._pending.status = f"board on {self.port}"
        self._thread.start()

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=3)
        dev, self.dev = self.dev, None
        if dev is not None:
            try:
                dev.telemetry_on(False)
            except UserError:
                pass
            dev.close()

    def describe(self):
        return f"a board on {self.port}"

    def poll(self) -> Update:
        with self._lock:
            out, self._pending = self._pending, Update()
        return out

    def request(self, line, timeout=None):
        dev = self.dev
        if dev is None:
            raise UserError(f"{self.port} is not connected (retrying)")
        return dev.request(line, timeout)

    # --- Device callbacks (the reading thread, the Device's lock held) --------

    def _on_telemetry(self, line):
        try:
            rec = decode(line)
        except TelemetryError:
            self.bad_records += 1
            return
        if self._last_tick is not None:
            step = (rec["tick"] - self._last_tick) & 0xFFFFFFFF
            if step >= 0x80000000:     # went back: the board restarted (not a wrap)
                step = 0
            if step > self._tick_step:
                self.gaps += step // self._tick_step - 1
        self._last_tick = rec["tick"]
        with self._lock:
            self._pending.records.append(rec)

    def _on_event(self, ev):
        if apply_param_events(self.values, [ev]):
            self._reread = True
        if ev.get("event") == "boot":
            self._rearm = True
        with self._lock:
            self._pending.events.append(ev)

    # --- the pump ---------------------------------------------------------------

    def _run(self):
        while not self._stop.is_set():
            dev = self.dev
            if dev is None:
                try:
                    self._open()
                except UserError as err:
                    self._status(f"{self.port} is gone ({err}); retrying every {RETRY_S:g} s")
                    self._stop.wait(RETRY_S)
                    continue
                self._status(f"board on {self.port} (back)")
                continue
            try:
                dev.pump(PUMP_S)
                if self._rearm:
                    self._rearm = False
                    dev.telemetry_on(True)
                    self._status(f"the board on {self.port} restarted; telemetry on again")
                if self._reread:
                    self._reread = False
                    self.entries = dev.param_entries(True)
                    self.values.update({e["name"]: e["value"] for e in self.entries})
            except UserError as err:
                self.dev = None
                dev.close()
                self._status(f"lost {self.port}: {err}")

    def _status(self, text):
        with self._lock:
            self._pending.status = text
