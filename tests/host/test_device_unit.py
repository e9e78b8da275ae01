"""Host side of the console protocol without a device: the telemetry decoder
against PROTOCOL.md's test vector, log reading/writing, CSV export, and the
clean error on a port that is not a WiiArm console (loop://)."""

import base64
import binascii
import io
import json
import struct
import time

import pytest

from wiiarm import telemetry
from wiiarm.cli import UserError, main
from wiiarm.commands.record import decimation
from wiiarm.device import Device, DeviceError, DeviceTimeout
from wiiarm.logfile import LogError, LogWarning, LogWriter, make_header, read_log, write_csv

VECTOR = ("T AQUEAwIBFc1bBwIFBQGAEASc/wMA/3/NzMw9zcxMPpqZmT7NzEy9zczMvZqZGb4AAIC/AABAvwAAAL8"
          "AAIC+AAAAAAAAAD/NzEw9owc=")


def test_decode_documented_vector():
    r = telemetry.decode(VECTOR + "\n")
    assert r == {
        "tick": 0x01020304, "t_ms": 123456789, "mode": 2, "connected": True, "fresh": False,
        "accel_valid": True, "buttons": 0x0410, "accel": [-100, 3, 32767],
        "target": [0.1, 0.2, 0.3], "ee": [-0.05, -0.1, -0.15],
        "q": [-1.0, -0.75, -0.5, -0.25, 0.0], "gripper": 0.5, "lambda": 0.05,
        "flags": 0x8001, "limit_mask": 0x05,
    }
    assert tuple(r) == telemetry.FIELDS
    assert telemetry.encode(r) == VECTOR
    assert telemetry.decode(VECTOR.encode()) == r          # bytes
    assert telemetry.decode(VECTOR[2:]) == r                # payload only
    assert telemetry.flag_names(r["flags"]) == ["hold"]     # bit 15 is not a known flag
    assert telemetry.button_names(r["buttons"]) == ["a", "home"]


def _reframe(frame: bytes) -> str:
    return "T " + base64.b64encode(frame).decode()


@pytest.mark.parametrize("mutate, message", [
    (lambda f: f[:-3] + bytes([f[-3] ^ 1]) + f[-2:], "CRC"),
    (lambda f: f[:-1], "bytes"),
    (lambda f: bytes([2]) + f[1:], "version 2"),
    (lambda f: f[:1] + bytes([7]) + f[2:], "joint count"),
    (lambda f: f[:1] + bytes([4]) + f[2:], "expected 73"),
    (lambda f: b"\x01", "too short"),
])
def test_decode_rejects_bad_frames(mutate, message):
    frame = base64.b64decode(VECTOR[2:])
    with pytest.raises(telemetry.TelemetryError, match=message):
        telemetry.decode(_reframe(mutate(frame)))


def test_decode_rejects_bad_base64():
    with pytest.raises(telemetry.TelemetryError, match="base64"):
        telemetry.decode("T AQUE!!!")
    with pytest.raises(telemetry.TelemetryError, match="base64"):
        telemetry.decode(VECTOR[:-1])


def test_encode_six_joints_round_trip():
    rec = telemetry.decode(VECTOR)
    rec["q"] = [0.5, -0.5, 1.0, 2.0, -3.0, 0.25]
    frame = telemetry.encode_frame(rec)
    assert len(frame) == telemetry.frame_size(6) == 81
    assert binascii.crc_hqx(frame[:-2], 0xFFFF) == struct.unpack("<H", frame[-2:])[0]
    assert telemetry.decode(telemetry.encode(rec)) == rec


def test_decimation_matches_protocol_budget():
    # PROTOCOL.md section 7: 100 Hz of 5-joint records fit 230400, not 115200 (d = 2).
    assert decimation(100, 100, 5, 230400) == 1
    assert decimation(100, 100, 5, 115200) == 2
    assert decimation(100, 30, 5, 230400) == 4
    assert decimation(500, 500, 6, 230400) == 5   # 100 Hz x 111 B <= 60 % of 23.04 kB/s


# --- logs -------------------------------------------------------------------

IDENT = {"firmware": "0.1.0", "protocol": 1, "arm": "lynx6", "joints": 5, "dh_hash": "0055e36e"}


def _write_log(path, n=5):
    rec = telemetry.decode(VECTOR)
    with LogWriter(path, make_header(IDENT, {"ik.lambda": 0.05, "ctl.hz": 100})) as w:
        for i in range(n):
            w.tick(dict(rec, tick=i, t_ms=10 * i))
            if i == 2:
                w.event({"t": 25, "event": "param", "param": "ik.lambda", "value": 0.2})
    return rec


def test_log_round_trip_and_csv(tmp_path):
    path = tmp_path / "a.ndjson"
    rec = _write_log(path)
    header, ticks, events = read_log(path)
    assert header["format"] == "wiiarm-log" and header["version"] == 1
    assert header["arm"] == "lynx6" and header["joints"] == 5 and header["id"] == IDENT
    assert header["params"] == {"ik.lambda": 0.05, "ctl.hz": 100}
    assert "T" in header["recorded_at"]
    assert [t["tick"] for t in ticks] == list(range(5))
    assert ticks[0]["q"] == rec["q"] and "type" not in ticks[0]
    assert events == [{"t_ms": 25, "event": "param", "param": "ik.lambda", "value": 0.2}]

    out = io.StringIO()
    assert write_csv(read_log(path), out, params=["ik.lambda"]) == 5
    rows = out.getvalue().splitlines()
    assert len(rows) == 1 + 5
    cols = rows[0].split(",")
    assert cols[:3] == ["tick", "t_ms", "mode"]
    assert [f"q{i}" for i in range(5)] == cols[cols.index("q0"):cols.index("q0") + 5]
    assert "target_x" in cols and "ee_z" in cols and "accel_y" in cols
    lam = [r.split(",")[-1] for r in rows[1:]]
    assert lam == ["0.05", "0.05", "0.05", "0.2", "0.2"]   # t_ms 0,10,20 then 30,40 after t=25


def test_read_log_truncated_last_line_warns_and_keeps_the_rest(tmp_path):
    path = tmp_path / "cut.ndjson"
    _write_log(path)
    data = path.read_bytes()
    path.write_bytes(data[:-20])
    with pytest.warns(LogWarning, match="truncated"):
        header, ticks, events = read_log(path)
    assert header["arm"] == "lynx6"
    assert len(ticks) == 4 and len(events) == 1


def test_read_log_errors(tmp_path):
    bad = tmp_path / "x.ndjson"
    for content, message in [
        (b"", "empty"),
        (b"hello\n", "not a wiiarm log"),
        (b'{"type":"tick","tick":1}\n', "no wiiarm-log header"),
        (b'{"type":"header","format":"other","version":1}\n', "no wiiarm-log header"),
        (b'{"type":"header","format":"wiiarm-log","version":9}\n', "version 9"),
        (json.dumps(make_header(IDENT, {})).encode() + b'\n{"type":"tick"\n{"type":"tick"}\n',
         "x.ndjson:2: corrupt"),
    ]:
        bad.write_bytes(content)
        with pytest.raises(LogError, match=message):
            read_log(bad)
    with pytest.raises(LogError, match="cannot read"):
        read_log(tmp_path / "missing.ndjson")
    assert issubclass(LogError, UserError)


def test_export_cli(tmp_path, capsys):
    path = tmp_path / "a.ndjson"
    _write_log(path, n=7)
    out = tmp_path / "a.csv"
    assert main(["export", str(path), "--csv", str(out)]) == 0
    assert len(out.read_text().splitlines()) == 1 + 7
    assert main(["export", str(tmp_path / "nope"), "--csv", str(out)]) == 2
    assert "cannot read" in capsys.readouterr().err


# --- ports that are not a console ------------------------------------------

def test_loop_port_gives_a_clean_timeout():
    t0 = time.monotonic()
    with Device("loop://", timeout=0.3) as dev:
        with pytest.raises(DeviceTimeout) as info:
            dev.get("ik.lambda")
    assert time.monotonic() - t0 < 2
    msg = str(info.value)
    assert "no reply from loop:// within 0.3 s" in msg
    assert "is the twin/device running?" in msg and "echoed" in msg


def test_loop_port_cli(capsys):
    assert main(["get", "--port", "loop://", "--timeout", "0.2", "ik.lambda"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wiiarm get: error: no reply from loop:// within 0.2 s")
    assert "Traceback" not in err


def test_missing_port_and_unopenable_port(capsys, monkeypatch):
    monkeypatch.delenv("WIIARM_PORT", raising=False)
    assert main(["status"]) == 2
    assert "no port given" in capsys.readouterr().err
    assert main(["status", "--port", "/dev/does-not-exist"]) == 2
    assert "cannot open /dev/does-not-exist" in capsys.readouterr().err


def test_device_error_is_a_user_error():
    e = DeviceError("out_of_range", "ik.lambda must be in (0, 10]", "set ik.lambda 0")
    assert isinstance(e, UserError)
    assert str(e) == "set ik.lambda 0: out_of_range: ik.lambda must be in (0, 10]"
    assert (e.code, e.message) == ("out_of_range", "ik.lambda must be in (0, 10]")


def test_ports_lists_without_error(capsys):
    assert main(["ports", "--json"]) == 0
    assert isinstance(json.loads(capsys.readouterr().out), list)
