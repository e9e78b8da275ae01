"""`wiiarm demo` runs on the extension in this process: no program is
started and no temporary file is made (the checks of the plot and summary
are test_demo.py's); an unwritable plot path is a clear error."""

import subprocess
import tempfile

from wiiarm.cli import main
from wiiarm.native import extension


def test_demo_starts_no_process_and_writes_no_temporary_file(tmp_path, monkeypatch, capsys):
    extension()  # a checkout builds it first if stale: that may start cmake, the demo may not

    def refuse(*args, **kwargs):
        raise AssertionError(f"the demo must run in-process: {args[:1]}")

    for name in ("Popen", "run", "call", "check_call", "check_output"):
        monkeypatch.setattr(subprocess, name, refuse)
    # No work directory for the run (the plot itself is written through a
    # temporary file next to it and renamed: that one is allowed).
    for name in ("TemporaryDirectory", "mkdtemp"):
        monkeypatch.setattr(tempfile, name, refuse)
    png = tmp_path / "demo.png"
    assert main(["demo", "--out", str(png)]) == 0
    assert png.stat().st_size > 50_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.png"]
    assert "0 bad bytes" in capsys.readouterr().out


def test_demo_into_an_unwritable_place_is_a_clear_error(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "no" / "such" / "dir" / "x.png")]) == 2
    assert "cannot write" in capsys.readouterr().err
