"""Telemetry logs (`wiiarm record`): NDJSON, one JSON object per line.

Format "wiiarm-log", version 1. Line 1 is the header::

    {"type":"header","format":"wiiarm-log","version":1,
     "firmware":"0.1.0","arm":"lynx6","dh_hash":"0055e36e","joints":5,
     "id":{...the device's `id` reply...},
     "params":{"ik.lambda":0.05,...every parameter: value at the start...},
     "recorded_at":"2025-01-01T12:00:00+00:00",
     "table":[{"name":"ik.lambda","type":"float","unit":"m","min":0,"max":10,
               "min_exclusive":true,"default":0.05},...],
     "port":"/dev/pts/3","telemetry_hz":100,"ctl_hz":100,"tick_step":1}

(table: the device's parameter table, its `params` reply without values and
descriptions, so values in the log are checked against the ranges of the
device that recorded it; logs written before it existed lack it.)
(telemetry_hz: records/s the device sends; tick_step: the expected
difference between consecutive tick numbers, the decimation; a bigger one
is a dropped record). Then, in the order they arrived from the device:

    {"type":"tick","tick":..,"t_ms":..,"mode":..,"connected":..,"fresh":..,
     "accel_valid":..,"buttons":..,"accel":[3],"target":[3],"ee":[3],"q":[N],
     "gripper":..,"lambda":..,"flags":..,"limit_mask":..}
    {"type":"event","t_ms":..,"event":"<kind>",...the E line's other fields}

Ticks are decoded telemetry records (wiiarm/telemetry.py documents each
field; mode is the number, 0 cartesian, 1 spherical, 2 joint). Events are the
device's E lines with "t" renamed "t_ms"; the ones a replay needs:

- ``param``: ``{"param": name, "value": v}`` — one parameter changed.
- ``settings``: all settings were replaced (``source`` load/defaults/arm);
  the recorder then re-reads the table and writes
- ``params`` (written by the host, ``"host": true``): ``{"params": {name:
  value,...}, "source": .., "arm": .., "dh_hash": .., "joints": ..}``, all
  values after that replacement, with the t_ms of the ``settings`` event it
  follows. They are read back right after that event (one `get` each, so no
  telemetry is lost); a `set` made within those few ms may already show in
  it, and has its own ``param`` event as well.

So the parameters in effect at time t are the header's, updated by every
``param``/``params`` event with t_ms <= t. Other host events (``"host":
true``): ``record_end`` (ticks, dropped, bad_records, device_dropped, ...),
``params_unavailable`` (the re-read after a settings event failed). Unknown record
types and fields must be ignored by readers (they may be added without a
version change); a change that breaks readers bumps "version".

Floats are the shortest decimals of the device's float32 values.

Reading is strict (:func:`read_log`): every record is checked before a tool
does any work, and the first problem is reported as ``LOG:LINE: reason``
(:class:`LogError`): a tick without a field or with a field of the wrong
type, a non-finite number, a ``q`` whose length is not the header's joint
count, a tick number that does not increase (a repeated or reordered
record, or a device restart), time going backwards, an event without
``t_ms``, a parameter the log's table does not have or a value outside its
range, a second header. Only a last line cut off mid-record (a recorder
killed, a log still being written) is dropped, with a :class:`LogWarning`.
"""

import csv
import datetime
import json
import math
import os
import re
import warnings

from wiiarm.cli import UserError
from wiiarm.paramtable import ParamTable, ParamValueError, compact_entries
from wiiarm.telemetry import FIELDS, MAX_JOINTS, MODE_NAMES

FORMAT = "wiiarm-log"
VERSION = 1
MAX_LINE = 1 << 20   # bytes; a header with the whole table is ~15 kB, a tick ~400 B

VEC3 = ("accel", "target", "ee")
SCALARS_BEFORE = ("tick", "t_ms", "mode", "connected", "fresh", "accel_valid", "buttons")
SCALARS_AFTER = ("gripper", "lambda", "flags", "limit_mask")

_ARM_NAME = re.compile(r"[a-z][a-z0-9]{0,14}")   # as the arm files (armfile.py)
_DH_HASH = re.compile(r"[0-9a-f]{8}")
_U32 = 0xFFFFFFFF


class LogError(UserError):
    """Not a readable wiiarm log; the message reads ``LOG:LINE: reason``
    (or ``LOG: reason`` for the file as a whole)."""


class LogWarning(UserWarning):
    """A recoverable problem in a log (a truncated last line)."""


class Log(tuple):
    """``(header, ticks, events)``, so ``header, ticks, events = read_log(p)``
    works, plus where each record came from:

    - path: the file read;
    - tick_lines[i], event_lines[k]: the line number (from 1) of ticks[i]
      and events[k], for messages that name the line;
    - table: the log's parameter table (:class:`wiiarm.paramtable.ParamTable`)
      or None for a log recorded without one.
    """

    def __new__(cls, header, ticks, events, path=None, tick_lines=None, event_lines=None,
                table=None, header_line=1):
        self = super().__new__(cls, (header, ticks, events))
        self.path = path
        self.tick_lines = tick_lines if tick_lines is not None else []
        self.event_lines = event_lines if event_lines is not None else []
        self.table = table
        self.header_line = header_line
        return self

    header = property(lambda self: self[0])
    ticks = property(lambda self: self[1])
    events = property(lambda self: self[2])

    def where(self, line) -> str:
        """``LOG:LINE`` for messages."""
        return f"{self.path}:{line}" if line else str(self.path)


def version_problem(value, known: int, what: str) -> str | None:
    """A format version check that says what is wrong with the value itself
    (``"1"`` is a string, not version 1)."""
    if type(value) is not int:
        if value is None:
            return f"has no version number (a {what} has an integer \"version\")"
        return (f"has version {json.dumps(value)} ({type(value).__name__}); a {what} version is "
                f"an integer, this reader knows {known}")
    if value > known:
        return f"is a {what} version {value}; this reader knows version {known}: update the host tools"
    if value < 1:
        return f"has version {value}, which no {what} ever had (versions start at 1)"
    return None


_F32_MAX = 3.4028234663852886e38  # every float in a tick was a float32 on the device


def _finite(v) -> bool:
    return type(v) in (float, int) and -_F32_MAX <= v <= _F32_MAX  # NaN fails both


def _numbers(v, n) -> bool:
    return type(v) is list and len(v) == n and all(_finite(x) for x in v)


def _uint(v, top) -> bool:
    return type(v) is int and 0 <= v <= top


_FLOAT_TYPES = {float, int}
_KEYS = frozenset(FIELDS)


def _tick_ok(rec: dict, joints: int) -> bool:
    """The fast check of a good tick (the reader's hot loop); when it says
    no, tick_problem() says why."""
    if not _KEYS <= rec.keys():
        return False
    q, target, ee, accel = rec["q"], rec["target"], rec["ee"], rec["accel"]
    if not (type(q) is list and len(q) == joints and type(target) is list and len(target) == 3
            and type(ee) is list and len(ee) == 3 and type(accel) is list and len(accel) == 3):
        return False
    floats = q + target + ee
    floats.append(rec["gripper"])
    floats.append(rec["lambda"])
    ints = (rec["tick"], rec["t_ms"], rec["mode"], rec["buttons"], rec["flags"], rec["limit_mask"],
            *accel)
    try:
        if not (set(map(type, floats)) <= _FLOAT_TYPES and math.isfinite(sum(floats))
                and max(map(abs, floats)) <= _F32_MAX and all(type(v) is int for v in ints)):
            return False
    except OverflowError:  # an integer too large for a float
        return False
    return (0 <= rec["tick"] <= _U32 and 0 <= rec["t_ms"] <= _U32 and 0 <= rec["mode"] < len(MODE_NAMES)
            and 0 <= rec["buttons"] <= 0xFFFF and 0 <= rec["flags"] <= 0xFFFF
            and 0 <= rec["limit_mask"] <= 0xFF and all(-32768 <= a <= 32767 for a in accel)
            and type(rec["connected"]) is bool and type(rec["fresh"]) is bool
            and type(rec["accel_valid"]) is bool)


def tick_problem(rec: dict, joints: int) -> str | None:
    """What is wrong with one tick record (see wiiarm/telemetry.py for the
    fields), or None. Extra fields are allowed (forward compatible)."""
    for key in FIELDS:
        if key not in rec:
            return f"tick record has no {key!r}"
    if not _uint(rec["tick"], _U32):
        return f"tick {rec['tick']!r} is not a tick number (an integer 0..2^32-1)"
    if not _uint(rec["t_ms"], _U32):
        return f"t_ms {rec['t_ms']!r} is not a time in ms (an integer 0..2^32-1)"
    if not _uint(rec["mode"], len(MODE_NAMES) - 1):
        return f"mode {rec['mode']!r} is not a mode number (0..{len(MODE_NAMES) - 1})"
    for key in ("connected", "fresh", "accel_valid"):
        if type(rec[key]) is not bool:
            return f"{key} {json.dumps(rec[key])} is not true or false"
    for key, top in (("buttons", 0xFFFF), ("flags", 0xFFFF), ("limit_mask", 0xFF)):  # u16, u16, u8
        if not _uint(rec[key], top):
            return f"{key} {rec[key]!r} is not a bit set (an integer 0..{top})"
    accel = rec["accel"]
    if not (type(accel) is list and len(accel) == 3
            and all(type(a) is int and -32768 <= a <= 32767 for a in accel)):
        return f"accel {accel!r} is not 3 integer counts (int16)"
    for key in ("target", "ee"):
        if not _numbers(rec[key], 3):
            return f"{key} {rec[key]!r} is not 3 finite numbers (m)"
    q = rec["q"]
    if not _numbers(q, joints):
        if type(q) is list and len(q) != joints:
            return f"q has {len(q)} values, the log's arm has {joints} joints"
        return f"q {q!r} is not {joints} finite numbers"
    for key in ("gripper", "lambda"):
        if not _finite(rec[key]):
            return f"{key} {rec[key]!r} is not a finite number"
    return None


def _scalar_problem(name, value) -> str | None:
    if isinstance(value, bool) or isinstance(value, str) or _finite(value):
        return None
    return f"{name} = {json.dumps(value)} is not a parameter value (a finite number, true/false or a name)"


def _values_problem(values, table, what) -> str | None:
    if not isinstance(values, dict):
        return f"{what} must be an object {{name: value}}, got {json.dumps(values)[:60]}"
    for name, value in values.items():
        problem = table.check(name, value) if table is not None else _scalar_problem(name, value)
        if problem:
            return f"{what}: {problem}"
    return None


class _Reader:
    def __init__(self, path):
        self.path = path
        self.header = None
        self.header_line = 0
        self.table = None
        self.joints = 0
        self.ticks, self.tick_lines = [], []
        self.events, self.event_lines = [], []
        self.last_tick = None  # (tick, t_ms, line)

    def fail(self, line, reason):
        raise LogError(f"{self.path}:{line}: {reason}" if line else f"{self.path}: {reason}")

    def read(self) -> Log:
        try:
            f = open(self.path, "rb")
        except OSError as err:
            raise LogError(f"cannot read {self.path}: {err.strerror or err}") from err
        with f:
            try:
                self._lines(f)
            except OSError as err:
                raise LogError(f"cannot read {self.path}: {err.strerror or err}") from err
            except MemoryError:
                raise LogError(f"{self.path}: too large to read into memory") from None
        if self.header is None:
            self.fail(0, "is empty: no wiiarm-log header")
        return Log(self.header, self.ticks, self.events, self.path, self.tick_lines,
                   self.event_lines, self.table, self.header_line)

    def _lines(self, f):
        number = 0
        pending = None  # (number, raw) of an unparsable line without its newline
        while True:
            raw = f.readline(MAX_LINE + 1)
            if not raw:
                break
            number += 1
            if pending is not None:
                # More came after a line without its newline: the log is being
                # written as we read it, and that line was its end then.
                break
            if len(raw) > MAX_LINE:
                self.fail(number, f"line longer than {MAX_LINE} bytes: not a wiiarm log record")
            complete = raw.endswith(b"\n")
            if not raw.strip():
                continue
            try:
                rec = json.loads(raw)
                if not isinstance(rec, dict):
                    raise ValueError("not a JSON object")
            except (ValueError, RecursionError) as err:
                if not complete and self.header is not None:
                    pending = (number, raw)
                    continue
                if self.header is None:
                    self.fail(number, "not a wiiarm log (the first line is not a JSON header)")
                self.fail(number, f"corrupt record ({err})")
            self._record(rec, number)
        if pending is not None:
            warnings.warn(f"{self.path}:{pending[0]}: the last line is cut off (recording "
                          f"interrupted?); kept the {len(self.ticks)} ticks before it",
                          LogWarning, stacklevel=3)

    def _record(self, rec, line):
        kind = rec.pop("type", None)
        if self.header is None:
            if kind != "header" or rec.get("format") != FORMAT:
                self.fail(line, f"not a wiiarm log (no {FORMAT} header on its first line)")
            self._header(rec, line)
        elif kind == "tick":
            self._tick(rec, line)
        elif kind == "event":
            self._event(rec, line)
        elif kind == "header":
            self.fail(line, f"a second header (line {self.header_line} is the first): "
                            "two logs joined into one?")
        elif kind is None:
            self.fail(line, "record has no \"type\"")
        # other types: ignored (forward compatible)

    def _header(self, h, line):
        problem = version_problem(h.get("version"), VERSION, FORMAT)
        if problem:
            self.fail(line, problem)
        arm = h.get("arm")
        if not isinstance(arm, str) or not _ARM_NAME.fullmatch(arm):
            self.fail(line, f"header: arm {json.dumps(arm)} is not an arm name")
        if not isinstance(h.get("dh_hash"), str) or not _DH_HASH.fullmatch(h["dh_hash"]):
            self.fail(line, f"header: dh_hash {json.dumps(h.get('dh_hash'))} is not 8 hex digits")
        joints = h.get("joints")
        if type(joints) is not int or not 1 <= joints <= MAX_JOINTS:
            self.fail(line, f"header: joints {json.dumps(joints)} is not a joint count 1..{MAX_JOINTS}")
        for key in ("ctl_hz", "telemetry_hz", "tick_step"):
            if key in h and h[key] is not None and (type(h[key]) is not int or h[key] < 1):
                self.fail(line, f"header: {key} {json.dumps(h[key])} is not a positive integer")
        if "id" in h and not isinstance(h["id"], dict):
            self.fail(line, "header: id must be an object (the device's id reply)")
        if "table" in h:
            try:
                self.table = ParamTable(h["table"], "the log's parameter table")
            except ParamValueError as err:
                self.fail(line, f"header: {err}")
        if "params" not in h:
            self.fail(line, "header: no params (the parameter values at the start)")
        problem = _values_problem(h["params"], self.table, "header: params")
        if problem:
            self.fail(line, problem)
        h["type"] = "header"
        self.header, self.header_line, self.joints = h, line, joints

    def _tick(self, rec, line):
        if not _tick_ok(rec, self.joints):
            self.fail(line, tick_problem(rec, self.joints) or "bad tick record")
        if self.last_tick is not None:
            tick, t_ms, last_line = self.last_tick
            if rec["tick"] == tick:
                self.fail(line, f"tick {tick} repeats the tick of line {last_line}")
            if rec["tick"] < tick:
                self.fail(line, f"tick {rec['tick']} comes after tick {tick} (line {last_line}): "
                                "records out of order, or the device restarted during the recording")
            if rec["t_ms"] < t_ms:
                self.fail(line, f"time goes backwards: t_ms {rec['t_ms']} after {t_ms} (line {last_line})")
        self.last_tick = (rec["tick"], rec["t_ms"], line)
        self.ticks.append(rec)
        self.tick_lines.append(line)

    def _event(self, ev, line):
        kind = ev.get("event")
        if not isinstance(kind, str) or not kind:
            self.fail(line, "event record has no \"event\" kind")
        t = ev.get("t_ms")
        if not _uint(t, _U32) and not (t is None and ev.get("host") is True and "t_ms" in ev):
            what = "no t_ms" if "t_ms" not in ev else f"t_ms {json.dumps(t)}, not a time in ms"
            self.fail(line, f"{kind} event has {what}")
        if kind == "param":
            name = ev.get("param")
            if not isinstance(name, str) or "value" not in ev:
                self.fail(line, "param event needs \"param\" (a name) and \"value\"")
            problem = (self.table.check(name, ev["value"]) if self.table is not None
                       else _scalar_problem(name, ev["value"]))
            if problem:
                self.fail(line, f"param event: {problem}")
        elif kind == "params":
            problem = _values_problem(ev.get("params"), self.table, "params event")
            if problem:
                self.fail(line, problem)
        if kind in ("params", "settings") and "arm" in ev and ev["arm"] != self.header["arm"]:
            self.fail(line, f"the device switched to arm {json.dumps(ev['arm'])} here (the log is for "
                            f"{self.header['arm']}): the tools read one arm per log; split the log here")
        self.events.append(ev)
        self.event_lines.append(line)


def read_log(path) -> Log:
    """Reads and checks a wiiarm log. Returns a :class:`Log`, which unpacks
    as ``header, ticks, events``:

    - header: the header dict (see the module docstring);
    - ticks: list of tick dicts in file order, without the "type" key;
    - events: list of event dicts in file order, without the "type" key,
      each with "t_ms" and "event".

    A last line cut off mid-record (recorder killed, or the log is still
    being written) is dropped with a :class:`LogWarning`; everything before
    it is kept. Any other problem raises :class:`LogError` naming the line
    (see the module docstring), before the caller does any work.
    """
    return _Reader(path).read()


def make_header(ident: dict, values: dict, table=None, **extra) -> dict:
    """The header record for a device's `id` reply, `{name: value}` and
    (optionally) the `params` entries, kept as the log's table."""
    h = {
        "type": "header", "format": FORMAT, "version": VERSION,
        "firmware": ident.get("firmware"), "arm": ident.get("arm"),
        "dh_hash": ident.get("dh_hash"), "joints": ident.get("joints"),
        "id": ident, "params": values,
        "recorded_at": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="milliseconds"),
    }
    if table is not None:
        h["table"] = compact_entries(table)
    h.update(extra)
    return h


class LogWriter:
    """Writes a log: the header at once, then records. Each record is one
    complete line written with a single call, so an interruption between
    records never leaves half a line; `flush()` pushes it to the OS."""

    def __init__(self, path, header: dict):
        self.path = path
        try:
            self._f = open(path, "w", encoding="utf-8", newline="\n")
        except OSError as err:
            raise UserError(f"cannot write {path}: {err.strerror or err}") from err
        self.ticks = 0
        self.events = 0
        self.write(dict(header, type="header"))
        self.flush()

    def write(self, rec: dict):
        self._f.write(json.dumps(rec, separators=(",", ":")) + "\n")

    def tick(self, rec: dict):
        self.write({"type": "tick", **rec})
        self.ticks += 1

    def event(self, ev: dict):
        """A device event dict (E line, "t" in ms) or a host event."""
        ev = dict(ev)
        t = ev.pop("t", None)
        ev.pop("type", None)
        kind = ev.pop("event", "unknown")
        out = {"type": "event", "t_ms": ev.pop("t_ms", t), "event": kind}
        out.update(ev)
        self.write(out)
        self.events += 1

    def flush(self):
        self._f.flush()
        try:
            os.fsync(self._f.fileno())
        except OSError:
            pass

    def close(self):
        if not self._f.closed:
            self._f.flush()
            self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def csv_columns(joints: int) -> list:
    cols = list(SCALARS_BEFORE)
    for v in VEC3:
        cols += [f"{v}_{a}" for a in "xyz"]
    cols += [f"q{i}" for i in range(joints)]
    cols += list(SCALARS_AFTER)
    return cols


def tick_row(t: dict, joints: int) -> list:
    row = [int(t[k]) if isinstance(t[k], bool) else t[k] for k in SCALARS_BEFORE]
    for v in VEC3:
        row += list(t[v])
    q = list(t["q"])
    row += q + [""] * (joints - len(q))
    row += [t[k] for k in SCALARS_AFTER]
    return row


def params_over_time(header: dict, events: list):
    """[(t_ms, {name: value})] — the parameter values in effect from each
    change on, starting with the header's at t_ms = -inf."""
    current = dict(header.get("params") or {})
    out = [(float("-inf"), dict(current))]
    for ev in sorted(events, key=lambda e: (e.get("t_ms") is None, e.get("t_ms") or 0)):
        if ev.get("event") == "param" and "param" in ev:
            current[ev["param"]] = ev.get("value")
        elif ev.get("event") == "params" and isinstance(ev.get("params"), dict):
            current.update(ev["params"])
        else:
            continue
        out.append((ev.get("t_ms") or 0, dict(current)))
    return out


def check_csv_params(log, params) -> None:
    """Every name asked for as a CSV column must be a parameter of the log."""
    header, _, events = log
    known = set(header.get("params") or {})
    for ev in events:
        if ev.get("event") == "param":
            known.add(ev["param"])
        elif ev.get("event") == "params":
            known.update(ev["params"])
    for p in params:
        if p not in known:
            raise UserError(f"--param {p}: the log has no parameter {p}")


def write_csv(log: Log, out, params=()) -> int:
    """One row per tick to the text stream `out`, flattened columns
    (tick, t_ms, ..., accel_x.., target_x.., ee_x.., q0..qN-1, gripper,
    lambda, flags, limit_mask) plus one column per name in `params` holding
    the value in effect at that tick. Returns the number of rows."""
    check_csv_params(log, params)
    header, ticks, events = log
    joints = header["joints"]
    changes = params_over_time(header, events) if params else []
    w = csv.writer(out, lineterminator="\n")
    w.writerow(csv_columns(joints) + list(params))
    k = 0
    for t in ticks:
        row = tick_row(t, joints)
        if params:
            while k + 1 < len(changes) and changes[k + 1][0] <= t["t_ms"]:
                k += 1
            row += [changes[k][1].get(p, "") for p in params]
        w.writerow(row)
    return len(ticks)
