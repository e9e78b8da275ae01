"""The native twin: the firmware's application loop on the host.

- `run_script`: a scripted Wii Remote session (.wiis, docs/twin.md) run
  in-process on the extension (wiiarm._native.App), as fast as possible:
  nothing is started, nothing is written to disk.
- `run_script_program`, `run_replay`: the same through the twin program (the
  one the package ships, or PlatformIO's), for cross-checks and for the
  replay until it moves in-process.
- `wiiarm-twin`: the twin program itself, e.g. `wiiarm-twin --arm lynx6
  --script s.wiis --pty` for a fake board on a serial port (the device tests
  use it through tests/host/twin_fixtures.py).

A run is a TwinRun: decoded telemetry records (dicts as wiiarm.telemetry
decodes them), events, console replies, the serial servo byte stream with its
per-write index, PWM writes and what the firmware did to the remote."""

import functools
import json
import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wiiarm.cli import UserError
from wiiarm.native import NativeBuildError, ensure_built, extension


@dataclass
class TwinRun:
    ticks: list = field(default_factory=list)    # decoded telemetry records (dicts)
    events: list = field(default_factory=list)   # E lines as dicts
    replies: list = field(default_factory=list)  # other console lines
    ssc: bytes = b""                             # serial servo stream
    ssc_index: list = field(default_factory=list)  # (t_ms, offset, length) per write
    remote_log: list = field(default_factory=list)  # (t_ms, text)
    pwm: list = field(default_factory=list)      # (t_ms, output, pulse_us) per write
    settings: bytes = None                       # stored settings record at the end (in-process runs)


class TwinError(UserError):
    """The twin program failed; `stderr` holds what it said."""

    def __init__(self, message, stderr=""):
        super().__init__(message)
        self.stderr = stderr


def twin_binary():
    try:
        return ensure_built("twin")
    except NativeBuildError as err:
        raise UserError(str(err)) from err


def _floats(a):
    # float32 -> the shortest decimal that reads back to it, as telemetry.decode does
    return [float(str(v)) for v in np.asarray(a, dtype=np.float32).ravel()]


def telemetry_records(columns):
    """The extension's telemetry columns -> record dicts (wiiarm.telemetry's form)."""
    n = len(columns["t_ms"])
    if n == 0:
        return []
    fl = {k: _floats(columns[k]) for k in ("target", "ee", "gripper", "lambda")}
    q = np.asarray(columns["q"], dtype=np.float32)
    joints = columns["joints"]
    tick, t_ms, mode = columns["tick"].tolist(), columns["t_ms"].tolist(), columns["mode"].tolist()
    conn, fresh, valid = (columns[k].tolist() for k in ("connected", "fresh", "accel_valid"))
    buttons, accel = columns["buttons"].tolist(), columns["accel"].tolist()
    flags, limits = columns["flags"].tolist(), columns["limit_mask"].tolist()
    out = []
    for i in range(n):
        out.append({
            "tick": tick[i], "t_ms": t_ms[i], "mode": mode[i], "connected": conn[i],
            "fresh": fresh[i], "accel_valid": valid[i], "buttons": buttons[i], "accel": accel[i],
            "target": fl["target"][3 * i:3 * i + 3], "ee": fl["ee"][3 * i:3 * i + 3],
            "q": _floats(q[i, :joints[i]]), "gripper": fl["gripper"][i], "lambda": fl["lambda"][i],
            "flags": flags[i], "limit_mask": limits[i],
        })
    return out


def run_from_output(out):
    """A TwinRun from what wiiarm._native.App returned (take())."""
    return TwinRun(
        ticks=telemetry_records(out["telemetry"]),
        events=[json.loads(text) for _, text in out["events"]],
        replies=[text for _, text in out["replies"]],
        ssc=bytes(out["serial"]),
        ssc_index=[tuple(int(v) for v in row) for row in out["serial_index"]],
        remote_log=[(int(t), text) for t, text in out["remote"]],
        pwm=[tuple(int(v) for v in row) for row in out["pwm"]],
    )


def run_script(arm, script, workdir=None, settings=None, pair=False, pwm=False):
    """Runs a scripted session in-process as fast as possible; returns a
    TwinRun. settings: a file holding the stored settings record (read at
    boot, written back if the session saved; the pairing record beside it in
    SETTINGS.pairing, as the twin program keeps them); workdir: unused (the run is in
    memory), kept for callers of the former subprocess version. pwm: attach
    PWM outputs too (the twin program attaches them with --pwm-out)."""
    try:
        native = extension()
    except NativeBuildError as err:
        raise UserError(str(err)) from err
    # As the twin's file store (firmware/src/twin/file_store.h): the settings
    # record in SETTINGS, the pairing record in SETTINGS.pairing.
    files = {} if settings is None else {"settings": Path(settings), "pairing": Path(f"{settings}.pairing")}
    stored = {key: path.read_bytes() for key, path in files.items() if path.exists()}
    try:
        app = native.App(arm, settings=stored.get("settings"), pairing=stored.get("pairing"),
                         pair=pair, pwm=pwm, script=str(script))
    except ValueError as err:  # unknown arm, bad script (FILE:LINE: message)
        raise UserError(str(err)) from err
    run = run_from_output(app.run_script())
    run.settings = app.settings
    for key, path in files.items():
        data = getattr(app, key)
        if data is not None and data != stored.get(key):
            tmp = Path(f"{path}.tmp")
            tmp.write_bytes(data)
            os.replace(tmp, path)  # as the twin's file store: never half a record
    return run


# --- the twin program (subprocess) ----------------------------------------------

def parse_console(text):
    from wiiarm.telemetry import TelemetryError, decode
    run = TwinRun()
    for line in text.splitlines():
        if line.startswith("T "):
            try:
                run.ticks.append(decode(line))
            except TelemetryError:
                run.replies.append(line)  # kept visible; a test will see it
        elif line.startswith("E "):
            run.events.append(json.loads(line[2:]))
        elif line:
            run.replies.append(line)
    return run


def _collect(workdir, proc):
    if proc.returncode != 0:
        raise TwinError(f"the twin failed (exit {proc.returncode}): {proc.stderr.strip()}",
                        proc.stderr)
    run = parse_console((workdir / "console.txt").read_text())
    ssc = workdir / "ssc.bin"
    if ssc.exists():
        run.ssc = ssc.read_bytes()
        run.ssc_index = [tuple(int(v) for v in line.split())
                         for line in (workdir / "ssc.bin.idx").read_text().splitlines() if line]
    pwm = workdir / "pwm.txt"
    if pwm.exists():
        run.pwm = [tuple(int(v) for v in line.split()) for line in pwm.read_text().splitlines() if line]
    log = workdir / "remote.log"
    if log.exists():
        for line in log.read_text().splitlines():
            t, _, text = line.partition(" ")
            run.remote_log.append((int(t), text))
    return run


def run_script_program(arm, script, workdir, settings=None, pair=False, pwm=False, program=None,
                       timeout=120):
    """The same session through the twin program (subprocess, files in
    workdir): the reference the in-process run is checked against."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    argv = [str(program or twin_binary()), "--arm", arm, "--script", str(script),
            "--console-out", str(workdir / "console.txt"), "--ssc-out", str(workdir / "ssc.bin"),
            "--remote-log", str(workdir / "remote.log")]
    if pwm:
        argv += ["--pwm-out", str(workdir / "pwm.txt")]
    if settings:
        argv += ["--settings", str(settings)]
    if pair:
        argv.append("--pair")
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    return _collect(workdir, proc)


def run_replay(arm, replay_input, workdir, timeout=600):
    """Runs a replay input file (see firmware/src/twin/replay_remote.h)."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    argv = [str(twin_binary()), "--arm", arm, "--replay", str(replay_input),
            "--console-out", str(workdir / "console.txt")]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    return _collect(workdir, proc)


@functools.lru_cache(maxsize=None)
def param_entries(arm):
    """The `params` entries of the native firmware for `arm` (its own table
    with ranges and defaults), asked of the application loop in-process."""
    try:
        app = extension().App(arm)
    except NativeBuildError as err:
        raise UserError(str(err)) from err
    except ValueError as err:  # unknown arm
        raise TwinError(str(err)) from err
    replies = [text for _, text in app.console(["params"])["replies"]]
    table = next((json.loads(r) for r in replies if r.startswith('{"arm"') and '"params"' in r), None)
    if table is None:
        raise TwinError(f"the twin gave no parameter table for arm {arm}")
    return tuple(table["params"])


def param_table(arm):
    """The native firmware's parameter table for `arm` (a ParamTable)."""
    from wiiarm.paramtable import ParamTable
    return ParamTable(list(param_entries(arm)), f"the firmware's parameter table ({arm})")


def write_log(run, path):
    """A wiiarm log (logfile.py format) from a fast-mode twin run whose
    script asked for `id` and `params` before `telemetry on`: the same file
    `wiiarm record` makes from a device, for replay and offline tuning."""
    from wiiarm.logfile import LogWriter, make_header
    ident = next((json.loads(r) for r in run.replies if r.startswith('{"firmware"')), None)
    table = next((json.loads(r) for r in run.replies if r.startswith('{"arm"') and '"params"' in r), None)
    if ident is None or table is None:
        raise UserError("the script must send 'console id' and 'console params' before 'console telemetry on'")
    values = {p["name"]: p["value"] for p in table["params"]}
    with LogWriter(path, make_header(ident, values, table["params"], source="twin")) as log:
        events = iter(sorted(run.events, key=lambda e: e["t"]))
        pending = next(events, None)
        for tick in run.ticks:
            while pending is not None and pending["t"] <= tick["t_ms"]:
                log.event(pending)
                pending = next(events, None)
            log.tick(tick)
        while pending is not None:
            log.event(pending)
            pending = next(events, None)


def program_main():
    """`wiiarm-twin ARGS`: the twin program the package ships (its options:
    docs/twin.md, e.g. --arm lynx6 --script s.wiis --pty)."""
    try:
        binary = ensure_built("twin")
    except NativeBuildError as err:
        print(f"wiiarm-twin: error: {err}", file=sys.stderr)
        return 2
    os.execv(str(binary), [str(binary), *sys.argv[1:]])
