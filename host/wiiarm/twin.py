"""Running the native twin (firmware/src/twin) in fast mode and reading what
it produced: console output (replies, E events, T telemetry), the serial
servo byte stream and the remote log. The pty (real-time) mode is used by
the device tests through tests/host/twin_fixtures.py."""

import functools
import json
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from wiiarm.cli import UserError
from wiiarm.native import NativeBuildError, ensure_built


@dataclass
class TwinRun:
    ticks: list = field(default_factory=list)    # decoded telemetry records (dicts)
    events: list = field(default_factory=list)   # E lines as dicts
    replies: list = field(default_factory=list)  # other console lines
    ssc: bytes = b""                             # serial servo stream
    ssc_index: list = field(default_factory=list)  # (t_ms, offset, length) per write
    remote_log: list = field(default_factory=list)  # (t_ms, text)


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
    log = workdir / "remote.log"
    if log.exists():
        for line in log.read_text().splitlines():
            t, _, text = line.partition(" ")
            run.remote_log.append((int(t), text))
    return run


def run_script(arm, script, workdir, settings=None, pair=False, timeout=120):
    """Runs a scripted session as fast as possible; returns a TwinRun."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    argv = [str(twin_binary()), "--arm", arm, "--script", str(script),
            "--console-out", str(workdir / "console.txt"), "--ssc-out", str(workdir / "ssc.bin"),
            "--remote-log", str(workdir / "remote.log")]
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
    with ranges and defaults), from one short twin run."""
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "params.wiis"
        script.write_text("0.0 console params\n0.1 end\n")
        run = run_script(arm, script, tmp)
    table = next((json.loads(r) for r in run.replies if r.startswith('{"arm"') and '"params"' in r), None)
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
