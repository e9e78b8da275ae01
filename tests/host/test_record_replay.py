"""Record a scripted session from the twin over its pty, the way a user
records a device (on the twin's virtual clock: the test steps twin time),
then replay the log through the twin: the replay must match the recording
tick by tick within float tolerance."""

from twin_fixtures import Twin, write_script

from wiiarm import replay
from wiiarm.commands.record import Recorder
from wiiarm.device import Device
from wiiarm.logfile import read_log

# The remote connects after the recording has started, so every piece of
# state the replay needs is in the log (see wiiarm/replay.py).
SESSION = [
    "0.0 paired operator",
    "1.5 connect",
    "2.0 tilt 20 10 over 0.5",
    "3.0 press UP",
    "3.5 console set ik.lambda 0.08",
    "4.0 release UP",
    "4.2 tilt 0 -15 over 0.3",
    "600 end",
]


def test_recorded_session_replays_exactly(tmp_path):
    twin = Twin(write_script(tmp_path / "s.wiis", SESSION), tmp_path / "nvs.bin", virtual_clock=True)
    try:
        log = tmp_path / "run.ndjson"
        with Device(twin.port) as dev:
            rec = Recorder(dev, log)
            rec.start_background()
            twin.advance(5000)
            rec.stop_background()
    finally:
        twin.stop()
    header, ticks, events = read_log(log)
    assert len(ticks) == 501 and rec.dropped == 0  # ticks at 0, 10, .., 5000 ms
    assert any(t["connected"] for t in ticks) and not ticks[0]["connected"]
    assert any(e.get("param") == "ik.lambda" for e in events)
    result = replay.replay(header, ticks, events)
    assert result.errors == []
    assert not ticks[result.free_from - 1]["connected"] and ticks[result.free_from]["connected"]
    diff = replay.compare(result.recorded_part(ticks), result.free_part())
    assert diff["ticks"] == len(ticks) - result.free_from
    assert diff["max_q_diff"] < 1e-5, diff
    moved = max(abs(a - b) for a, b in zip(ticks[0]["q"], ticks[-1]["q"]))
    assert moved > 0.05, "the session moved the arm"
