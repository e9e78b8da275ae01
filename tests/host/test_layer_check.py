"""The layering check (firmware/target_checks/layer_check.py) fails where a
library reaches above its layer, past its declared dependencies, or where
the declared dependencies form a cycle -- and passes the real tree."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
CHECK = REPO / "firmware" / "target_checks" / "layer_check.py"

pytestmark = pytest.mark.skipif(shutil.which("g++") is None, reason="needs g++")


def lib(root, name, deps=(), header="", source=None):
    d = root / name / "src" / "wiiarm"
    d.mkdir(parents=True)
    (root / name / "library.json").write_text(json.dumps(
        {"name": f"wiiarm_{name}", "dependencies": [{"name": f"wiiarm_{x}"} for x in deps]}))
    (d / f"{name}.h").write_text(f"#pragma once\n{header}\nnamespace wiiarm {{ inline int {name}() {{ return 1; }} }}\n")
    if source is not None:
        (d / f"{name}.cpp").write_text(source)


def run(root, tmp_path):
    return subprocess.run([sys.executable, str(CHECK), "--lib-root", str(root), "--build-dir",
                           str(tmp_path / "build")], capture_output=True, text=True)


def test_the_firmware_libraries_point_down(tmp_path):
    r = run(REPO / "firmware" / "lib", tmp_path)
    assert r.returncode == 0, r.stderr
    assert "layers, bottom first: hal" in r.stdout


def test_an_include_of_a_higher_library_fails_naming_the_header(tmp_path):
    root = tmp_path / "lib"
    lib(root, "base")
    lib(root, "top", deps=["base"], header='#include "wiiarm/base.h"')
    # base reaches up to top: it builds in a shared include path, not alone.
    (root / "base" / "src" / "wiiarm" / "base.cpp").write_text('#include "wiiarm/top.h"\n')
    r = run(root, tmp_path)
    assert r.returncode == 1
    assert "base:" in r.stderr and "base.cpp" in r.stderr
    assert "wiiarm/top.h" in r.stderr


def test_an_undeclared_dependency_fails_even_if_it_points_down(tmp_path):
    root = tmp_path / "lib"
    lib(root, "base")
    lib(root, "top", header='#include "wiiarm/base.h"')  # uses base, declares nothing
    r = run(root, tmp_path)
    assert r.returncode == 1 and "top:" in r.stderr and "wiiarm/base.h" in r.stderr
    # Declared, it passes; a dependency reached through another is on the path too.
    shutil.rmtree(root / "top")
    lib(root, "middle", deps=["base"])
    lib(root, "top", deps=["middle"], header='#include "wiiarm/base.h"\n#include "wiiarm/middle.h"')
    r = run(root, tmp_path)
    assert r.returncode == 0, r.stderr
    assert "base | middle | top" in r.stdout


def test_a_cycle_and_an_unknown_dependency_are_refused(tmp_path):
    root = tmp_path / "lib"
    lib(root, "a", deps=["b"])
    lib(root, "b", deps=["a"])
    r = run(root, tmp_path)
    assert r.returncode == 1 and "cycle" in r.stderr
    root2 = tmp_path / "lib2"
    lib(root2, "a", deps=["nowhere"])
    r = run(root2, tmp_path)
    assert r.returncode == 1 and "'wiiarm_nowhere' is no library" in r.stderr


def test_a_header_only_library_is_checked_too(tmp_path):
    root = tmp_path / "lib"
    lib(root, "base")
    lib(root, "hdr", header='#include "wiiarm/base.h"')  # no source at all, undeclared use
    r = run(root, tmp_path)
    assert r.returncode == 1 and "hdr_headers.cpp" in r.stderr
