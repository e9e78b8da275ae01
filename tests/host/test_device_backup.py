"""`wiiarm backup` / `restore` against the twin: a round trip restores every
value exactly (including pairs that must be set in a particular order), and
a backup of another arm or DH table is refused with nothing changed."""

import json

import pytest
from twin_fixtures import twin_factory  # noqa: F401  (fixture)

from wiiarm.cli import main
from wiiarm.device import Device

IDLE = ["600 end"]

TUNED = [
    ("ik.lambda", "0.125"), ("tilt.deadzone", "10"), ("tilt.full", "50"),
    ("j1.min", "3"), ("j1.max", "4"), ("j2.vmax", "1.2"), ("out.kind", "ssc32"),
    ("tlm.hz", "50"), ("grip.us_open", "1000"),
]


def test_backup_restore_round_trip(twin_factory, tmp_path, capsys):
    t = twin_factory(IDLE)
    backup = tmp_path / "b.json"
    with Device(t.port) as dev:
        for name, value in TUNED:
            dev.set(name, value)
        tuned = dev.values()
    assert main(["backup", str(backup), "--port", t.port]) == 0
    assert "backed up 72 parameters of lynx6" in capsys.readouterr().out
    data = json.loads(backup.read_text())
    assert data["format"] == "wiiarm-backup" and data["id"]["arm"] == "lynx6"
    assert data["params"] == tuned

    with Device(t.port) as dev:
        dev.defaults()
        # Make the order matter: j1.max below the backup's j1.min, tilt.full below its deadzone.
        dev.set("j1.max", 1.0)
        dev.set("tilt.full", 8)
        assert dev.values() != tuned
    assert main(["restore", str(backup), "--port", t.port, "--save"]) == 0
    out = capsys.readouterr().out
    assert "restored 9 parameters (62 already equal)" in out and "saved" in out and "FAILED" not in out
    with Device(t.port) as dev:
        assert dev.values() == tuned
        assert not [w for w in dev.status()["warnings"] if "settings" in w]
    # again: nothing to do
    assert main(["restore", str(backup), "--port", t.port]) == 0
    assert "restored 0 parameters (71 already equal)" in capsys.readouterr().out


def test_restore_refuses_another_arm(twin_factory, tmp_path, capsys):
    lynx = twin_factory(IDLE, settings=tmp_path / "a.bin")
    backup = tmp_path / "lynx.json"
    assert main(["backup", str(backup), "--port", lynx.port]) == 0
    other = twin_factory(IDLE, settings=tmp_path / "b.bin", arm="workpartner")
    with Device(other.port) as dev:
        before = dev.command("params")
    capsys.readouterr()
    assert main(["restore", str(backup), "--port", other.port]) == 2
    err = capsys.readouterr().err
    assert "is for arm lynx6 (DH 0055e36e)" in err and "runs arm workpartner" in err
    assert "refusing to restore" in err

    # same arm name, other DH table (e.g. a re-measured arm file)
    data = json.loads(backup.read_text())
    data["id"]["dh_hash"] = "deadbeef"
    forged = tmp_path / "forged.json"
    forged.write_text(json.dumps(data))
    assert main(["restore", str(forged), "--port", lynx.port]) == 2
    assert "(DH deadbeef)" in capsys.readouterr().err
    with Device(other.port) as dev:
        assert dev.command("params") == before


@pytest.mark.parametrize("content, message", [
    ("nope", "not JSON"),
    ('{"format":"x"}', "not a wiiarm backup"),
    ('{"format":"wiiarm-backup","version":2}', "version 2"),
])
def test_restore_rejects_files_that_are_not_backups(tmp_path, capsys, content, message):
    f = tmp_path / "x.json"
    f.write_text(content)
    assert main(["restore", str(f), "--port", "loop://"]) == 2
    assert message in capsys.readouterr().err


def test_restore_reports_values_the_device_refuses(twin_factory, tmp_path, capsys):
    t = twin_factory(IDLE)
    backup = tmp_path / "b.json"
    assert main(["backup", str(backup), "--port", t.port]) == 0
    data = json.loads(backup.read_text())
    data["params"]["ik.lambda"] = 99        # out of range
    data["params"]["ik.unknown"] = 1        # not in this firmware
    backup.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["restore", str(backup), "--port", t.port, "--save"]) == 2
    out, err = capsys.readouterr()
    assert "FAILED ik.lambda = 99: out_of_range" in out
    assert "not on this device: ik.unknown" in out
    assert "1 parameter(s) could not be restored; not saved" in err
