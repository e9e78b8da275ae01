"""Telemetry records of the device console (PROTOCOL.md section 7).

The device streams one ``T <base64>`` line per (decimated) control tick. Each
line holds one little-endian packed binary frame of ``57 + 4 N`` bytes ending
in a CRC-16/CCITT-FALSE. :func:`decode` turns a line into the dict the
recorder writes as a ``tick`` record (wiiarm/logfile.py); :func:`encode` is
the inverse, for tests and tools that need frames.

Decoded record (keys and types are part of the log format, keep them stable)::

    tick         int    control ticks since boot (u32, wraps)
    t_ms         int    ms since boot
    mode         int    0 cartesian, 1 spherical, 2 joint (MODE_NAMES)
    connected    bool   remote connected
    fresh        bool   a remote report arrived this tick
    accel_valid  bool   accelerometer data valid
    buttons      int    Button bits (BUTTON_NAMES, bit i)
    accel        [int, int, int]       raw counts, ~100 per g
    target       [float, float, float] m
    ee           [float, float, float] m
    q            [float] * N           rad or m
    gripper      float  0 open .. 1 closed
    lambda       float  damping used by this IK step
    flags        int    TeleopFlag bits (FLAG_NAMES, bit i)
    limit_mask   int    bit i = joint i on a limit

Floats are float32 on the wire; they are returned as the shortest decimal
that reads back to the same float32 (``0.1``, not ``0.10000000149011612``),
so JSON logs stay small and ``numpy.float32(value)`` is bit-exact.
"""

import base64
import binascii
import struct

import numpy as np

FRAME_VERSION = 1
MAX_JOINTS = 6
HEADER_SIZE = 47          # bytes before q
MODE_NAMES = ("cartesian", "spherical", "joint")
FLAG_NAMES = ("hold", "homing", "input_lost", "disconnected", "no_accel",
              "target_clamped", "at_limit", "step_limited", "ik_rejected", "ramping")
BUTTON_NAMES = ("up", "down", "left", "right", "a", "b", "one", "two", "plus", "minus", "home")

# The keys of a decoded record, in log/CSV order.
FIELDS = ("tick", "t_ms", "mode", "connected", "fresh", "accel_valid", "buttons", "accel",
          "target", "ee", "q", "gripper", "lambda", "flags", "limit_mask")


class TelemetryError(ValueError):
    """A ``T`` line that is not a valid frame (bad base64, size, version or
    CRC). The recorder counts these and goes on."""


def frame_size(joints: int) -> int:
    return 57 + 4 * joints


def _f32(values):
    # Shortest text that round-trips to the same float32, read back as float.
    return [float(str(v)) for v in np.asarray(values, dtype=np.float32)]


def _layout(n: int) -> str:
    return f"<BBIIBBBHH3h3f3f{n}fffH"


def decode_frame(frame: bytes) -> dict:
    """Decode one binary frame (already base64-decoded)."""
    if len(frame) < 2:
        raise TelemetryError(f"frame too short ({len(frame)} bytes)")
    version, n = frame[0], frame[1]
    if version != FRAME_VERSION:
        raise TelemetryError(f"unsupported telemetry frame version {version} (this host reads {FRAME_VERSION})")
    if not 1 <= n <= MAX_JOINTS:
        raise TelemetryError(f"bad joint count {n} in telemetry frame")
    if len(frame) != frame_size(n):
        raise TelemetryError(f"telemetry frame is {len(frame)} bytes, expected {frame_size(n)} for {n} joints")
    (crc,) = struct.unpack_from("<H", frame, len(frame) - 2)
    if binascii.crc_hqx(frame[:-2], 0xFFFF) != crc:
        raise TelemetryError("telemetry frame CRC mismatch")
    v = struct.unpack(_layout(n), frame)
    # v: version, n, tick, t_ms, mode, bits, limit_mask, flags, buttons,
    #    accel*3, target*3, ee*3, q*n, gripper, lambda, crc
    bits = v[5]
    floats = _f32(v[12:12 + 9 + n + 2])
    return {
        "tick": v[2],
        "t_ms": v[3],
        "mode": v[4],
        "connected": bool(bits & 1),
        "fresh": bool(bits & 2),
        "accel_valid": bool(bits & 4),
        "buttons": v[8],
        "accel": list(v[9:12]),
        "target": floats[0:3],
        "ee": floats[3:6],
        "q": floats[6:6 + n],
        "gripper": floats[6 + n],
        "lambda": floats[7 + n],
        "flags": v[7],
        "limit_mask": v[6],
    }


def decode(line) -> dict:
    """Decode a telemetry line (``"T <base64>"``, with or without the ``T ``
    prefix and trailing newline; str or bytes) into a record dict (see the
    module docstring). Raises :class:`TelemetryError` for anything invalid."""
    if isinstance(line, bytes):
        try:
            line = line.decode("ascii")
        except UnicodeDecodeError as err:
            raise TelemetryError("telemetry line is not ASCII") from err
    text = line.strip()
    if text.startswith("T "):
        text = text[2:].strip()
    try:
        frame = base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError) as err:
        raise TelemetryError(f"telemetry line is not valid base64 ({err})") from err
    return decode_frame(frame)


def encode_frame(rec: dict) -> bytes:
    """The binary frame of a record (inverse of :func:`decode_frame`)."""
    q = list(rec["q"])
    n = len(q)
    if not 1 <= n <= MAX_JOINTS:
        raise ValueError(f"q must have 1..{MAX_JOINTS} joints, has {n}")
    bits = (1 if rec["connected"] else 0) | (2 if rec["fresh"] else 0) | (4 if rec["accel_valid"] else 0)
    body = struct.pack(_layout(n)[:-1], FRAME_VERSION, n, rec["tick"] & 0xFFFFFFFF,
                       rec["t_ms"] & 0xFFFFFFFF, rec["mode"], bits, rec["limit_mask"], rec["flags"],
                       rec["buttons"], *rec["accel"], *rec["target"], *rec["ee"], *q,
                       rec["gripper"], rec["lambda"])
    return body + struct.pack("<H", binascii.crc_hqx(body, 0xFFFF))


def encode(rec: dict) -> str:
    """The ``T <base64>`` line of a record, without the newline."""
    return "T " + base64.b64encode(encode_frame(rec)).decode("ascii")


def flag_names(flags: int) -> list:
    return [name for i, name in enumerate(FLAG_NAMES) if flags >> i & 1]


def button_names(buttons: int) -> list:
    return [name for i, name in enumerate(BUTTON_NAMES) if buttons >> i & 1]
