"""`wiiarm replay` and `wiiarm tune-offline` on logs made by the native twin
(the same format `wiiarm record` writes from a device)."""

import json

import pytest

from wiiarm import replay, twin
from wiiarm.cli import UserError, main
from wiiarm.logfile import read_log

@pytest.fixture
def log(session_log):
    """conftest.SESSION_SCRIPT run by the twin, as a log."""
    return session_log


def test_replay_matches_the_recording(log, capsys):
    header, ticks, events = read_log(log)
    assert any(e["event"] == "param" and e["param"] == "ik.lambda" for e in events)
    result = replay.replay(header, ticks, events)
    assert result.errors == []
    assert len(result.ticks) == len(ticks) - 1
    diff = replay.compare(result.recorded_part(ticks), result.free_part())
    assert diff["ticks"] == len(ticks) - result.free_from and not diff["length_mismatch"]
    assert diff["max_q_diff"] < 1e-6
    assert main(["replay", str(log), "--tolerance", "1e-6"]) == 0
    assert "largest difference" in capsys.readouterr().out


def test_another_lambda_changes_the_outcome(log, capsys):
    assert main(["replay", str(log), "--set", "lambda=0.5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["compare"]["max_q_diff"] > 1e-3
    assert out["replayed"]["rms_error_mm"] > out["recorded"]["rms_error_mm"], "more damping lags more"


def test_replay_writes_a_plot(log, tmp_path):
    png = tmp_path / "replay.png"
    assert main(["replay", str(log), "--plot", str(png)]) == 0
    assert png.stat().st_size > 10_000


def test_log_from_another_dh_table_is_refused(log, tmp_path, capsys):
    lines = log.read_text().splitlines()
    header = json.loads(lines[0])
    header["dh_hash"] = "deadbeef"
    bad = tmp_path / "other.ndjson"
    bad.write_text("\n".join([json.dumps(header)] + lines[1:]) + "\n")
    assert main(["replay", str(bad)]) == 2
    assert "DH table" in capsys.readouterr().err
    header["arm"] = "nosucharm"
    bad.write_text("\n".join([json.dumps(header)] + lines[1:]) + "\n")
    assert main(["replay", str(bad)]) == 2
    assert "nosucharm" in capsys.readouterr().err


def test_truncated_log_still_replays(log, tmp_path):
    text = log.read_text()
    cut = tmp_path / "cut.ndjson"
    cut.write_text(text[: int(len(text) * 0.6)])  # mid-line
    with pytest.warns(UserWarning):
        header, ticks, events = read_log(cut)
    result = replay.replay(header, ticks, events)
    assert replay.compare(result.recorded_part(ticks), result.free_part())["max_q_diff"] < 1e-6


def test_tune_offline_sweeps_lambda(log, capsys):
    """The shared session only brushes a singular pose at its end: a table,
    but no suggestion (tests/host/test_tune_offline.py has the rest)."""
    assert main(["tune-offline", str(log), "--sweep", "lambda=0.02:0.5:4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = out["values"]
    assert [round(r["value"], 3) for r in rows] == [0.02, 0.058, 0.171, 0.5]
    errs = [r["rms_error_mm"] for r in rows]
    assert errs == sorted(errs), "tracking error grows with damping"
    assert out["suggestion"] is None
    assert main(["tune-offline", str(log), "--sweep", "lambda=0.02:0.5:4"]) == 0
    assert "no suggestion: too little of this log stresses the solver" in " ".join(
        capsys.readouterr().out.split())


@pytest.mark.parametrize("bad", ["lambda", "lambda=1:0.1", "lambda=0:1", "lambda=a:b", "lambda=0.1:1:1"])
def test_bad_sweep_is_refused(bad):
    with pytest.raises(UserError):
        replay.parse_sweep(bad)


MID_SESSION = """\
0.0 paired operator
0.2 connect
0.5 tilt 20 0 over 0.5
1.8 console id
1.8 console params
2.0 console telemetry on
3.0 tap 1
3.5 tilt 0 25 over 0.5
4.5 press UP
5.5 release UP
6.5 end
"""


def test_mid_session_log_replays_from_the_first_known_state(tmp_path):
    """Recording started while the remote was connected and tilted: the
    device's rest pose is not in the log, so the replay holds the recorded
    pose until the operator re-centres (button 1), then runs free."""
    (tmp_path / "s.wiis").write_text(MID_SESSION)
    run = twin.run_script("lynx6", tmp_path / "s.wiis", tmp_path)
    twin.write_log(run, tmp_path / "mid.ndjson")
    header, ticks, events = read_log(tmp_path / "mid.ndjson")
    assert ticks[0]["connected"]
    result = replay.replay(header, ticks, events)
    assert abs(ticks[result.free_from]["t_ms"] - 3000) <= 10, "free from the re-center"
    diff = replay.compare(result.recorded_part(ticks), result.free_part())
    moved = max(abs(a - b) for a, b in zip(ticks[result.free_from]["q"], ticks[-1]["q"]))
    assert moved > 0.1
    assert diff["max_q_diff"] < 1e-6, diff


def test_log_without_a_known_state_is_refused(tmp_path):
    (tmp_path / "s.wiis").write_text(MID_SESSION.replace("3.0 tap 1\n", ""))
    run = twin.run_script("lynx6", tmp_path / "s.wiis", tmp_path)
    twin.write_log(run, tmp_path / "mid.ndjson")
    with pytest.raises(UserError, match="fixes the device's state"):
        replay.replay(*read_log(tmp_path / "mid.ndjson"))
