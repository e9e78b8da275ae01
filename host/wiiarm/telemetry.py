"""Telemetry records of the device console (PROTOCOL.md section 7), decoded
from the firmware's own description of them: the dictionary
(wiiarm.protocol). Nothing here knows a layout: field names, types, counts,
bit ranges and record codes come from the dictionary the device, the log
header or this package gives.

Version 2 records (one ``T <base64>`` line each):

    input       every control tick: tick (16 bits), t_ms (16 bits), link bits
                (connected, fresh, accel_valid, device), report_age_ms,
                buttons, accel, seq (console changes so far), [axes]
    state       decimated: tick, t_ms, mode, limit_mask, flags, target, ee,
                gripper, lambda, joints, q
    snapshot    the firmware's whole state before a tick (a replay starts there)
    health      once a second: late ticks, overruns, worst tick, drops

:func:`decode` turns one line into ``(kind, dict)``; :class:`Codec` decodes
many lines at once into numpy columns (:class:`Records`), which is what the
log reader and the replay use. A *tick* (:func:`joined_ticks`) is a state
record with the inputs of the same tick: the dict every tool has always
used, with these keys (stable; keep them)::

    tick t_ms mode connected fresh accel_valid buttons accel target ee q
    gripper lambda flags limit_mask

Floats are float32 on the wire; in dicts they are the shortest decimal that
reads back to the same float32 (``0.1``, not ``0.10000000149011612``), so
``numpy.float32(value)`` is bit-exact.
"""

import base64
import binascii
import struct
from collections.abc import Sequence

import numpy as np

from wiiarm import protocol

MAX_JOINTS = protocol.MAX_JOINTS
MODE_NAMES = protocol.MODE_NAMES
FLAG_NAMES = protocol.FLAG_NAMES
BUTTON_NAMES = protocol.BUTTON_NAMES

# The keys of a tick dict, in log/CSV order.
FIELDS = ("tick", "t_ms", "mode", "connected", "fresh", "accel_valid", "buttons", "accel",
          "target", "ee", "q", "gripper", "lambda", "flags", "limit_mask")

_NUMPY = {"u8": "u1", "bool": "u1", "i16": "<i2", "u16": "<u2", "u32": "<u4", "f32": "<f4"}
_STRUCT = {"u8": "B", "bool": "B", "i16": "h", "u16": "H", "u32": "I", "f32": "f"}
_SIZE = {"u8": 1, "bool": 1, "i16": 2, "u16": 2, "u32": 4, "f32": 4}


class TelemetryError(ValueError):
    """A ``T`` line that is not a valid record (bad base64, size, code, CRC
    or padding). The recorder counts these; a log reader names the line."""


def _crc_table():
    t = np.zeros(256, dtype=np.uint16)
    for b in range(256):
        c = b << 8
        for _ in range(8):
            c = ((c << 1) ^ 0x1021) if c & 0x8000 else (c << 1)
        t[b] = c & 0xFFFF
    return t


_CRC = _crc_table()


def crc16_columns(frames: np.ndarray) -> np.ndarray:
    """CRC-16/CCITT-FALSE of every row but its last two bytes (n frames of
    one size at once: the firmware's crc16Ccitt, vectorised)."""
    c = np.full(len(frames), 0xFFFF, dtype=np.uint16)
    for col in range(frames.shape[1] - 2):
        c = (c << 8) ^ _CRC[(c >> 8) ^ frames[:, col]]
    return c


def _padded(body: int) -> int:
    n = body + 2
    return n + (-n) % 3


class Layout:
    """One record layout of a dictionary ("input", "state", ...)."""

    def __init__(self, name: str, spec: dict):
        self.name = name
        self.code = spec["code"]
        self.fields = spec["fields"]
        self.doc = spec.get("doc", "")
        self.variable = any(f["type"] == "bytes" or "count_from" in f for f in self.fields)
        self.bits = {f["name"]: f["bits"] for f in self.fields if f.get("bits")}
        self._dtypes = {}

    def size(self, counts=None) -> int:
        """Frame bytes with the counted fields at `counts` ({field: n})."""
        body = 1
        for f in self.fields:
            n = (counts or {}).get(f["name"], f["count"]) if "count_from" in f else f["count"]
            body += _SIZE[f["type"]] * n
        return _padded(body)

    def dtype(self, size: int):
        """The numpy record type of frames of `size` bytes (None if no count
        of the counted field gives that size)."""
        if size in self._dtypes:
            return self._dtypes[size]
        counted = [f for f in self.fields if "count_from" in f]
        options = [None] if not counted else [{counted[0]["name"]: n} for n in range(counted[0]["count"] + 1)]
        found = None
        for counts in options:
            if self.size(counts) != size:
                continue
            names, formats, offsets, at = [], [], [], 1
            for f in self.fields:
                n = counts[f["name"]] if counts and f["name"] in counts else f["count"]
                if n:
                    names.append(f["name"])
                    formats.append(_NUMPY[f["type"]] if n == 1 and "count_from" not in f
                                   else (_NUMPY[f["type"]], (n,)))
                    offsets.append(at)
                at += _SIZE[f["type"]] * n
            found = (np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": size}), at)
            break
        self._dtypes[size] = found
        return found

    def decode(self, frame: bytes) -> dict:
        """One frame (CRC checked by the caller) into a dict: bit ranges
        expanded, counted arrays cut to their count, bytes as bytes."""
        out, at, end = {}, 1, len(frame) - 2
        for f in self.fields:
            n = f["count"]
            if "count_from" in f:
                n = out[f["count_from"]]
                if not 0 <= n <= f["count"]:
                    raise TelemetryError(f"{self.name} record: {f['count_from']} = {n} is more than {f['count']}")
            if f["type"] == "bytes":
                values = []
                for _ in range(n):
                    if at + 2 > end:
                        raise TelemetryError(f"{self.name} record ends inside {f['name']}")
                    (length,) = struct.unpack_from("<H", frame, at)
                    if at + 2 + length > end:
                        raise TelemetryError(f"{self.name} record ends inside {f['name']}")
                    values.append(bytes(frame[at + 2:at + 2 + length]))
                    at += 2 + length
                out[f["name"]] = values[0] if f["count"] == 1 else values
                continue
            size = _SIZE[f["type"]] * n
            if at + size > end:
                raise TelemetryError(f"{self.name} record ends inside {f['name']}")
            values = struct.unpack_from(f"<{n}{_STRUCT[f['type']]}", frame, at)
            at += size
            if f["type"] == "bool":
                values = tuple(bool(v) for v in values)
            if f["type"] == "f32":
                values = tuple(_f32(values))
            out[f["name"]] = values[0] if f["count"] == 1 and "count_from" not in f else list(values)
        if end - at > 2 or any(frame[at:end]):
            raise TelemetryError(f"{self.name} record: {end - at} bytes after the fields where only zero "
                                 "padding may be")
        for field, bits in self.bits.items():
            value = out[field]
            for name, (shift, width) in bits.items():
                v = value >> shift & ((1 << width) - 1)
                out[name] = bool(v) if width == 1 else v
        return out


class Codec:
    """Every layout of one dictionary, by name and by record code."""

    def __init__(self, dictionary: dict):
        self.dictionary = dictionary
        version = dictionary.get("telemetry_version")
        if version != protocol.TELEMETRY_VERSION:
            raise TelemetryError(f"telemetry version {version!r}; this host reads version "
                                 f"{protocol.TELEMETRY_VERSION}")
        self.layouts = {name: Layout(name, spec) for name, spec in dictionary["records"].items()}
        self.by_code = {lay.code: lay for lay in self.layouts.values()}

    def decode_frame(self, frame: bytes):
        """(kind, dict) of one binary frame."""
        if len(frame) < 3 or len(frame) % 3:
            raise TelemetryError(f"a record of {len(frame)} bytes (records are multiples of 3, at least 3)")
        (crc,) = struct.unpack_from("<H", frame, len(frame) - 2)
        if binascii.crc_hqx(frame[:-2], 0xFFFF) != crc:
            raise TelemetryError("record CRC mismatch")
        layout = self.by_code.get(frame[0])
        if layout is None:
            raise TelemetryError(f"unknown record code 0x{frame[0]:02x}")
        if not layout.variable and len(frame) != layout.size():
            raise TelemetryError(f"{layout.name} record of {len(frame)} bytes, expected {layout.size()}")
        return layout.name, layout.decode(frame)

    def decode(self, line):
        """(kind, dict) of one ``T <base64>`` line (str or bytes, with or
        without the ``T `` prefix and newline)."""
        return self.decode_frame(frame_of(line))

    def decode_many(self, payloads, lines=None):
        """Bulk decode of base64 payloads (bytes, no ``T ``, no newline):
        :class:`Records`. `lines` (the log line of each, for messages)
        defaults to the index. Raises TelemetryError naming the first bad
        one as ``line N: reason``."""
        lines = list(range(len(payloads))) if lines is None else list(lines)
        by_len = {}
        for i, p in enumerate(payloads):
            by_len.setdefault(len(p), []).append(i)
        parts = {}  # kind -> list of (line numbers, structured frames) or decoded dicts
        snapshots = []
        for length, idx in by_len.items():
            group = [payloads[i] for i in idx]
            frames = None
            if length % 4 == 0 and length:
                try:
                    raw = binascii.a2b_base64(b"".join(group), strict_mode=True)
                    if len(raw) == len(group) * length // 4 * 3:
                        frames = np.frombuffer(raw, dtype=np.uint8).reshape(len(group), length // 4 * 3)
                except binascii.Error:
                    frames = None
            if frames is None:  # some line of the group is not base64 of a frame: say which
                for i in idx:
                    try:
                        self.decode_frame(frame_of(payloads[i]))
                    except TelemetryError as err:
                        raise TelemetryError(f"line {lines[i]}: {err}") from None
                raise TelemetryError(f"line {lines[idx[0]]}: not a telemetry record")
            size = frames.shape[1]
            crc = frames[:, -2].astype(np.uint16) | (frames[:, -1].astype(np.uint16) << 8)
            bad = np.nonzero(crc16_columns(frames) != crc)[0]
            if len(bad):
                raise TelemetryError(f"line {lines[idx[bad[0]]]}: record CRC mismatch")
            codes = frames[:, 0]
            for code in np.unique(codes):
                rows = np.nonzero(codes == code)[0]
                layout = self.by_code.get(int(code))
                if layout is None:
                    raise TelemetryError(f"line {lines[idx[rows[0]]]}: unknown record code 0x{int(code):02x}")
                line_numbers = np.array([lines[idx[r]] for r in rows], dtype=np.int64)
                if any(f["type"] == "bytes" for f in layout.fields):
                    for r, ln in zip(rows, line_numbers):
                        try:
                            rec = layout.decode(frames[r].tobytes())
                        except TelemetryError as err:
                            raise TelemetryError(f"line {ln}: {err}") from None
                        rec["frame"] = frames[r].tobytes()
                        rec["line"] = int(ln)
                        snapshots.append((layout.name, rec))
                    continue
                found = layout.dtype(size)
                if found is None:
                    raise TelemetryError(f"line {line_numbers[0]}: {layout.name} record of {size} bytes "
                                         "(no field count gives that size)")
                dtype, end = found
                if (frames[rows][:, end:size - 2] != 0).any():
                    raise TelemetryError(f"line {line_numbers[0]}: {layout.name} record with data in its padding")
                view = np.ascontiguousarray(frames[rows]).view(dtype).reshape(len(rows))
                parts.setdefault(layout.name, []).append((line_numbers, view, layout))
        return Records(self, parts, snapshots)


def frame_of(line) -> bytes:
    if isinstance(line, bytes):
        try:
            line = line.decode("ascii")
        except UnicodeDecodeError as err:
            raise TelemetryError("telemetry line is not ASCII") from err
    text = line.strip()
    if text.startswith("T "):
        text = text[2:].strip()
    try:
        return base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError) as err:
        raise TelemetryError(f"telemetry line is not valid base64 ({err})") from err


class Records:
    """Decoded records by kind, as numpy columns, in stream order per kind.

    inputs / states / health: {field: array} (plus "line": the log line of
    each); inputs also carry the link bits as columns (connected, fresh,
    accel_valid, device) and, after :meth:`unwrap`, full "tick" and "t_ms"
    (the records carry 16 bits). snapshots: [dict] with "frame" (bytes),
    "line" and the decoded fields."""

    def __init__(self, codec, parts, snapshots):
        self.codec = codec
        self.snapshots = sorted((rec for _, rec in snapshots), key=lambda r: r["line"])
        self.inputs = self._columns(parts, ("input", "input_axes"))
        self.states = self._columns(parts, ("state",))
        self.health = self._columns(parts, ("health",))

    def _columns(self, parts, kinds):
        pieces = [p for k in kinds for p in parts.get(k, [])]
        if not pieces:
            return {}
        out = {}
        names = []
        for _, view, layout in pieces:
            for f in layout.fields:
                if f["name"] not in names:
                    names.append(f["name"])
        n = sum(len(v) for _, v, _ in pieces)
        order = np.argsort(np.concatenate([ln for ln, _, _ in pieces]), kind="stable")
        out["line"] = np.concatenate([ln for ln, _, _ in pieces])[order]
        for name in names:
            cols = []
            for _, view, layout in pieces:
                spec = next((f for f in layout.fields if f["name"] == name), None)
                if spec is None:  # input records without axes: zeros
                    ref = next(f for _, _, lay in pieces for f in lay.fields if f["name"] == name)
                    shape = (len(view), ref["count"]) if ref["count"] > 1 else (len(view),)
                    cols.append(np.zeros(shape, dtype=_NUMPY[ref["type"]]))
                    continue
                if name not in view.dtype.names:  # a counted field of count 0
                    cols.append(np.zeros((len(view), 0), dtype=np.float32))
                    continue
                col = view[name]
                if "count_from" in spec and col.ndim == 2 and col.shape[1] < spec["count"]:
                    padded = np.zeros((len(view), spec["count"]), dtype=col.dtype)
                    padded[:, :col.shape[1]] = col
                    col = padded
                cols.append(col)
            out[name] = np.concatenate(cols)[order] if n else cols[0]
            if out[name].dtype.kind == "u" and any(f["name"] == name and f["type"] == "bool"
                                                   for _, _, lay in pieces for f in lay.fields):
                out[name] = out[name] != 0
        for _, _, layout in pieces[:1]:
            for field, bits in layout.bits.items():
                for bname, (shift, width) in bits.items():
                    v = (out[field] >> shift) & ((1 << width) - 1)
                    out[bname] = v.astype(bool) if width == 1 else v.astype(np.uint8)
        return out

    def unwrap(self):
        """Full tick numbers and times of the input records, from the 16
        bits they carry and the 32-bit ones of the first snapshot (or state
        record) before them; returns the index where each run of consecutive
        ticks starts (a gap: records lost)."""
        inp = self.inputs
        if not inp:
            return np.zeros(0, dtype=np.int64)
        anchor = self.snapshots[0] if self.snapshots else None
        if anchor is None and self.states:
            anchor = {"tick": int(self.states["tick"][0]), "t_ms": int(self.states["t_ms"][0])}
        if anchor is None:
            raise TelemetryError("input records without a snapshot or state record to place them")
        t16 = inp["tick"].astype(np.int64)
        m16 = inp["t_ms"].astype(np.int64)
        d0 = ((t16[0] - anchor["tick"] + 0x8000) & 0xFFFF) - 0x8000
        e0 = ((m16[0] - anchor["t_ms"] + 0x8000) & 0xFFFF) - 0x8000
        dt = np.diff(t16) & 0xFFFF
        dm = np.diff(m16) & 0xFFFF
        inp["tick16"] = inp["tick"]
        inp["t16"] = inp["t_ms"]
        inp["tick"] = anchor["tick"] + d0 + np.concatenate([[0], np.cumsum(dt)])
        inp["t_ms"] = anchor["t_ms"] + e0 + np.concatenate([[0], np.cumsum(dm)])
        return np.concatenate([[0], np.nonzero(dt != 1)[0] + 1])


def decode(line, dictionary=None):
    """(kind, dict) of one telemetry line, decoded with `dictionary` (default:
    this package's firmware's). Raises :class:`TelemetryError`."""
    return _codec(dictionary).decode(line)


_CODECS = {}


def _codec(dictionary=None) -> Codec:
    d = dictionary if dictionary is not None else protocol.DICTIONARY
    key = id(d)
    if key not in _CODECS or _CODECS[key][0] is not d:
        _CODECS[key] = (d, Codec(d))
    return _CODECS[key][1]


def codec(dictionary=None) -> Codec:
    return _codec(dictionary)


def _f32(values):
    """Floats as the shortest decimal that reads back to the same float32."""
    a = np.asarray(values, dtype=np.float32).ravel()
    return [float(s) for s in a.astype("U24")]


class TickTable(Sequence):
    """Ticks as dicts (FIELDS), made from columns only when one is looked
    at: tools that work on arrays use ``.columns`` and pay nothing."""

    def __init__(self, columns: dict, joints):
        self.columns = columns
        self.joints = joints  # int, or an array (one count per tick)
        self._dicts = None

    def __len__(self):
        return len(self.columns["tick"]) if self.columns else 0

    def _build(self):
        c = self.columns
        n = len(self)
        if n == 0:
            return []
        fl = {k: _f32(c[k]) for k in ("target", "ee", "gripper", "lambda")}
        q = _f32(c["q"])
        width = c["q"].shape[1] if n else 0
        joints = np.broadcast_to(np.asarray(self.joints), (n,)).tolist()
        cols = {k: c[k].tolist() for k in ("tick", "t_ms", "mode", "connected", "fresh", "accel_valid",
                                            "buttons", "flags", "limit_mask")}
        accel = c["accel"].tolist()
        out = []
        for i in range(n):
            out.append({
                "tick": cols["tick"][i], "t_ms": cols["t_ms"][i], "mode": cols["mode"][i],
                "connected": cols["connected"][i], "fresh": cols["fresh"][i],
                "accel_valid": cols["accel_valid"][i], "buttons": cols["buttons"][i], "accel": accel[i],
                "target": fl["target"][3 * i:3 * i + 3], "ee": fl["ee"][3 * i:3 * i + 3],
                "q": q[width * i:width * i + joints[i]], "gripper": fl["gripper"][i],
                "lambda": fl["lambda"][i], "flags": cols["flags"][i], "limit_mask": cols["limit_mask"][i],
            })
        return out

    def __getitem__(self, i):
        if isinstance(i, (slice, np.ndarray, list)):
            idx = np.arange(len(self))[i] if isinstance(i, slice) else np.asarray(i, dtype=np.int64)
            return TickTable({k: v[idx] for k, v in self.columns.items()},
                             self.joints if np.ndim(self.joints) == 0 else np.asarray(self.joints)[idx])
        if self._dicts is None:
            self._dicts = self._build()
        return self._dicts[i]

    def __iter__(self):
        if self._dicts is None:
            self._dicts = self._build()
        return iter(self._dicts)

    def __eq__(self, other):
        return list(self) == list(other)


def joined_ticks(records: Records) -> TickTable:
    """The state records, each with the input record of its tick (connected,
    fresh, accel_valid, buttons, accel): ticks in the FIELDS form."""
    st, inp = records.states, records.inputs
    if not st:
        return TickTable({}, 0)
    n = len(st["tick"])
    cols = {k: st[k] for k in ("tick", "t_ms", "mode", "flags", "limit_mask", "target", "ee", "gripper",
                               "lambda", "q")}
    cols["tick"] = cols["tick"].astype(np.int64)
    cols["t_ms"] = cols["t_ms"].astype(np.int64)
    found = np.zeros(n, dtype=bool)
    pos = np.zeros(n, dtype=np.int64)
    if inp and "tick16" in inp:
        order = np.argsort(inp["tick"], kind="stable")
        sorted_ticks = inp["tick"][order]
        k = np.searchsorted(sorted_ticks, cols["tick"])
        k = np.clip(k, 0, len(sorted_ticks) - 1)
        found = sorted_ticks[k] == cols["tick"]
        pos = order[k]
    for name, dtype, width in (("connected", bool, 0), ("fresh", bool, 0), ("accel_valid", bool, 0),
                               ("buttons", np.int64, 0), ("accel", np.int64, 3)):
        shape = (n, width) if width else (n,)
        col = np.zeros(shape, dtype=dtype)
        if found.any():
            col[found] = inp[name][pos[found]]
        cols[name] = col
    return TickTable(cols, st["joints"])


def flag_names(flags: int) -> list:
    return [name for i, name in enumerate(FLAG_NAMES) if flags >> i & 1]


def button_names(buttons: int) -> list:
    return [name for i, name in enumerate(BUTTON_NAMES) if buttons >> i & 1]
