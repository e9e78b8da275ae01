"""Replaying a recorded log through the native build of the same firmware
code, and the metrics used to compare runs (`wiiarm replay`,
`wiiarm tune-offline`).

The replay applies the recorded parameters (from the log header, then every
`param` event at its time) and feeds every tick's remote input (connected,
fresh, buttons, accelerometer) to the twin, one control tick per recorded
tick.

A recording usually starts in the middle of a session, when the device's
internal state (tilt rest pose, filter, weight history) is not in the log.
So the replay is held on the recorded pose ("sync") until the first tick at
which the firmware re-derives that state from what the log shows: the remote
connecting or coming back, a mode change, a hold released, a re-center.
From that tick on (`free_from`) it runs free and is compared. A recording
that starts before the remote connects is free from its first connection.

Values are checked before the twin runs (check_log_values, parse_sets,
parse_sweep) against the log's parameter table; a value the firmware still
refuses in the replay (a rule between parameters) raises ReplayError naming
the log line it came from, and so does a complaint of the twin about its
input file: messages never name the temporary replay input."""

import math
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wiiarm import twin
from wiiarm.cli import UserError
from wiiarm.metrics import Metrics, compare, metrics  # noqa: F401  (their home; kept importable here)
from wiiarm.paramtable import ParamTable, ParamValueError, format_value

# Parameters that describe the device, not the control: not replayed.
NOT_REPLAYED = {"bt.paired", "tlm.boot", "tlm.hz", "out.kind", "out.baud"}
ALIASES = {"lambda": "ik.lambda"}


class ReplayError(UserError):
    """A log, a --set or a --sweep the replay cannot use; the message names
    the log line or the option."""


# Telemetry bits (teleop_controller.h TeleopFlag, remote_state.h Button).
FLAG_HOLD, FLAG_INPUT_LOST, FLAG_DISCONNECTED = 1 << 0, 1 << 2, 1 << 3
BUTTON_ONE = 1 << 6


def first_known_state(ticks):
    """Index of the first tick at which the firmware re-centres (target on
    the end effector, new tilt rest pose) for a reason the log shows; from
    there the replay can run free. len(ticks) when the log has none."""
    for i in range(1, len(ticks)):
        a, b = ticks[i - 1], ticks[i]
        fault = FLAG_INPUT_LOST | FLAG_DISCONNECTED
        if (b["connected"] and not a["connected"]) or b["mode"] != a["mode"] \
                or (a["flags"] & FLAG_HOLD and not b["flags"] & FLAG_HOLD) \
                or (a["flags"] & fault and not b["flags"] & fault) \
                or (b["buttons"] & BUTTON_ONE and not a["buttons"] & BUTTON_ONE and b["mode"] != 2):
            return i
    return len(ticks)


# --- the parameter table and the values a replay sets ------------------------

def _where(log, line):
    path = getattr(log, "path", None)
    if path is None:
        return f"log line {line}" if line else "the log"
    return f"{path}:{line}" if line else str(path)


def table_for(log, arm: str) -> ParamTable:
    """The parameter table to check values against: the one the log carries
    (the recording device's own ranges), else the native firmware's."""
    table = getattr(log, "table", None)
    return table if table is not None else twin.param_table(arm)


def check_log_values(log, table: ParamTable) -> None:
    """The header's values and every param/params event against `table`
    (the reader already did this when the log carries its own table)."""
    header, _, events = log
    lines = getattr(log, "event_lines", None) or [None] * len(events)
    for name, value in header.get("params", {}).items():
        problem = table.check(name, value)
        if problem:
            raise ReplayError(f"{_where(log, getattr(log, 'header_line', 1))}: header: {problem}")
    for ev, line in zip(events, lines):
        kind = ev.get("event")
        if kind == "param":
            changes = {ev["param"]: ev["value"]}
        elif kind == "params":
            changes = ev["params"]
        else:
            if kind == "params_unavailable":
                raise ReplayError(f"{_where(log, line)}: the recorder could not read the parameters "
                                  "after a settings change, so the replay does not know them from here")
            continue
        for name, value in changes.items():
            problem = table.check(name, value)
            if problem:
                raise ReplayError(f"{_where(log, line)}: {kind} event: {problem}")


def parse_sets(items, table: ParamTable) -> dict:
    """--set NAME=VALUE options as {name: typed value}, each checked against
    the table; NAME may be an alias (lambda). Raises ReplayError."""
    out = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        name = ALIASES.get(name.strip(), name.strip())
        if not sep or not name or not text.strip():
            raise ReplayError(f"--set {item!r}: expected NAME=VALUE, e.g. lambda=0.2")
        if name in NOT_REPLAYED:
            raise ReplayError(f"--set {item!r}: {name} describes the device (link, output, pairing) "
                              "and has no effect on a replay")
        try:
            out[name] = table.parse(name, text)
        except ParamValueError as err:
            raise ReplayError(f"--set {item!r}: {err}") from None
    return out


# --- the twin's input ----------------------------------------------------------

def _pose(tick):
    return f"{tick['mode']} {tick['gripper']!r} " + " ".join(repr(float(v)) for v in tick["q"])


@dataclass
class _Input:
    lines: list         # the replay input file, one entry per line
    origins: list       # per line: the log line it comes from (int), or a label, or None
    console: list       # per console line, in order: what it came from (for the twin's replies)
    counted: list       # per console line: True if a refusal is an error


def _build(header, ticks, events, overrides, free_from, log=None):
    overrides = dict(overrides or {})
    tick_lines = getattr(log, "tick_lines", None) or [None] * len(ticks)
    event_lines = getattr(log, "event_lines", None) or [None] * len(events)
    header_line = getattr(log, "header_line", 1) if log is not None else None
    inp = _Input(["# wiiarm replay input v1", f"init {_pose(ticks[0])}"], [None, tick_lines[0]], [], [])
    params = dict(header.get("params", {}))
    params.update(overrides)
    initial = [(name, v) for name, v in sorted(params.items()) if name not in NOT_REPLAYED]
    pending = []  # (console line, origin, counted)
    # The recorded values go in twice: a rule between parameters (q_a != q_b,
    # min < max) may refuse one of them while its partner still holds the
    # default; the second pass is the one that must be refused by nothing.
    for counted in (False, True):
        for name, v in initial:
            origin = ("--set", f"{name}={format_value(v)}") if name in overrides else \
                ("header", header_line, name)
            pending.append((f"set {name} {format_value(v)}", origin, counted))
    pending.append(("telemetry on", None, True))
    order = sorted(range(len(events)), key=lambda k: events[k]["t_ms"] or 0)
    ev = [k for k in order if events[k].get("event") in ("param", "params")]
    j = 0
    for i, tick in enumerate(ticks[1:], start=1):
        if 1 < i <= free_from:  # tick free_from itself starts from the recorded pose too
            inp.lines.append(f"sync {_pose(ticks[i - 1])}")
            inp.origins.append(tick_lines[i - 1])
        while j < len(ev) and (events[ev[j]]["t_ms"] or 0) <= tick["t_ms"]:
            e = events[ev[j]]
            changes = e["params"] if e["event"] == "params" else {e["param"]: e["value"]}
            for name, value in sorted(changes.items()):
                if name not in NOT_REPLAYED and name not in overrides:
                    pending.append((f"set {name} {format_value(value)}",
                                    ("event", event_lines[ev[j]], name), True))
            j += 1
        for text, origin, counted in pending:
            inp.lines.append(f"console {text}")
            inp.origins.append(origin[1] if origin and origin[0] != "--set" else origin)
            inp.console.append((text, origin))
            inp.counted.append(counted)
        pending = []
        inp.lines.append("tick {} {} {} {} {} {} {} {}".format(
            tick["t_ms"], int(tick["connected"]), int(tick["fresh"]), int(tick["accel_valid"]),
            tick["buttons"], *tick["accel"]))
        inp.origins.append(tick_lines[i])
    return inp


def build_input(header, ticks, events, overrides=None, free_from=1):
    """Text of a replay input file (firmware/src/twin/replay_remote.h): held
    on the recorded pose before tick `free_from`, free from there."""
    return "\n".join(_build(header, ticks, events, overrides, free_from).lines) + "\n"


def _refusal(log, origin, text, reply):
    reason = reply[4:] if reply.startswith("err ") else reply
    if origin is None:
        return f"the twin refused `{text}`: {reason}"
    if origin[0] == "--set":
        return f"--set {origin[1]}: the firmware refused it: {reason}"
    kind, line, name = origin
    what = "the header's" if kind == "header" else "the param event's"
    return f"{_where(log, line)}: the firmware refused {what} {name}: {reason}"


_TWIN_LINE = re.compile(r"^(?:twin: )?(\S+):(\d+): (.*)$", re.M)


def _twin_failure(err, inp, log, input_path):
    """A twin error about its input file, said about the log line instead."""
    text = str(err)
    m = _TWIN_LINE.search(getattr(err, "stderr", "") or text)
    if m and Path(m.group(1)).name == Path(input_path).name:
        number = int(m.group(2))
        origin = inp.origins[number - 1] if 0 < number <= len(inp.origins) else None
        if isinstance(origin, int):
            return ReplayError(f"{_where(log, origin)}: {m.group(3)}")
        if isinstance(origin, tuple):
            return ReplayError(f"--set {origin[1]}: {m.group(3)}")
        return ReplayError(f"{_where(log, None)}: {m.group(3)}")
    return ReplayError(f"replaying {_where(log, None)} failed: {text}")


@dataclass
class Replay:
    ticks: list      # replayed ticks, ticks[j] is the replay of recorded tick j + 1
    errors: list     # console replies that were errors (always empty: refusals raise)
    free_from: int   # first recorded tick the replay ran free (see the module doc)

    def recorded_part(self, recorded):
        """The recorded ticks the replay can be compared with."""
        return recorded[self.free_from:]

    def free_part(self):
        return self.ticks[self.free_from - 1:]


def replayable_from(ticks, log=None) -> int:
    """The first tick the replay runs free from (see the module doc); raises
    ReplayError for a log that cannot be replayed at all."""
    if len(ticks) < 2:
        raise ReplayError(f"{_where(log, None)}: the log has fewer than two ticks: nothing to replay")
    free_from = max(1, first_known_state(ticks))
    if free_from >= len(ticks):
        raise ReplayError(f"{_where(log, None)}: nothing in this log fixes the device's state (no "
                          "connection, mode change, hold release or re-center): record from before "
                          "the remote connects, or press 1 (re-center) during the recording")
    return free_from


def replay(header, ticks, events, overrides=None, workdir=None, log=None):
    """Runs the log through the twin; returns a Replay. `log` (the
    :class:`wiiarm.logfile.Log` the three came from) lets messages name the
    log's lines. Raises ReplayError when the firmware refuses a value."""
    free_from = replayable_from(ticks, log)
    inp = _build(header, ticks, events, overrides, free_from, log)
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(workdir or tmp)
        path = base / "replay.txt"
        path.write_text("\n".join(inp.lines) + "\n")
        try:
            run = twin.run_replay(header["arm"], path, base)
        except UserError as err:
            raise _twin_failure(err, inp, log, path) from None
    replies = [r for r in run.replies if r == "ok" or r.startswith(("ok ", "err "))]
    if len(replies) != len(inp.console):
        bad = [r for r in replies if r.startswith("err")]
        if bad:
            raise ReplayError(f"{_where(log, None)}: the firmware refused a value: {bad[0][4:]}")
    else:
        for (text, origin), counted, reply in zip(inp.console, inp.counted, replies):
            if counted and reply.startswith("err"):
                raise ReplayError(_refusal(log, origin, text, reply))
    return Replay(run.ticks, [], free_from)


def parse_sweep(text, table: ParamTable = None):
    """'lambda=0.02:1.0[:N]' -> ('ik.lambda', [values]): N values (default
    8), geometric spacing (damping matters on a log scale), rounded to 4
    digits, or to integers for an int parameter. With `table` every value
    is checked against the parameter's range before any replay runs."""
    try:
        name, spec = text.split("=", 1)
        parts = [float(v) for v in spec.split(":")]
    except ValueError as err:
        raise ReplayError(f"--sweep {text!r}: expected NAME=LO:HI[:COUNT]") from err
    name = ALIASES.get(name.strip(), name.strip())
    if len(parts) not in (2, 3) or not all(math.isfinite(v) for v in parts):
        raise ReplayError(f"--sweep {text!r}: expected NAME=LO:HI[:COUNT]")
    lo, hi = parts[0], parts[1]
    if len(parts) == 3 and parts[2] != int(parts[2]):
        raise ReplayError(f"--sweep {text!r}: COUNT must be a whole number")
    count = int(parts[2]) if len(parts) == 3 else 8
    if not (0 < lo < hi) or count < 2 or count > 50:
        raise ReplayError(f"--sweep {text!r}: need 0 < LO < HI and 2..50 values")
    kind = "float"
    if table is not None:
        if name not in table:
            raise ReplayError(f"--sweep {text!r}: {table.unknown(name)}")
        if name in NOT_REPLAYED:
            raise ReplayError(f"--sweep {text!r}: {name} has no effect on a replay")
        kind = table.type(name)
        if kind not in ("float", "int"):
            raise ReplayError(f"--sweep {text!r}: {name} is a {kind} parameter; only numbers can be swept")
    raw = list(np.geomspace(lo, hi, count))
    if kind == "int":
        values = list(dict.fromkeys(int(round(v)) for v in raw))
        if len(values) < 2:
            raise ReplayError(f"--sweep {text!r}: fewer than two distinct integers in {lo:g}..{hi:g}")
    else:
        values = [float(f"{v:.4g}") for v in raw]
    if table is not None:
        for v in values:
            problem = table.check(name, v)
            if problem:
                raise ReplayError(f"--sweep {text!r}: {problem}")
    return name, values
