"""The ESP32 (Xtensa) compile check of firmware/lib catches what it promises:
on a small library tree of its own it fails on a double, on a heap call, on
a library over budget, on a source that does not compile, and exits 2 when a
tool is missing; a new library without a budget entry is held to the
default one. CI runs the check on the real tree (.ci/run).

Needs Debian's clang-22, llvm-22, libc++-22-dev and picolibc-xtensa-lx106-elf
(installed by tests/setup.sh); skipped without them."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
CHECK = REPO / "firmware" / "target_checks" / "xtensa_lib_check.py"

pytestmark = pytest.mark.skipif(
    not (shutil.which("clang-22") and shutil.which("llc-22")
         and Path("/usr/lib/xtensa-lx106-elf/include").is_dir()),
    reason="needs clang-22, llc-22 and picolibc-xtensa-lx106-elf")

CLEAN = """
#include <cmath>
#include <cstdint>
#include "wiiarm/probe.h"
namespace wiiarm {
float probe(float x) { return std::sin(x) * 2.0f + float(kProbeScale); }
}
"""
HEADER = "#pragma once\nnamespace wiiarm { constexpr int kProbeScale = 3; float probe(float x); }\n"


def make_tree(tmp_path, body=CLEAN, lib="probe", budgets=None, manifest=True):
    root = tmp_path / "lib"
    src = root / lib / "src" / "wiiarm"
    src.mkdir(parents=True)
    (src / "probe.h").write_text(HEADER)
    (src / "probe.cpp").write_text(body)
    if manifest:
        (root / lib / "library.json").write_text('{"name": "%s"}\n' % lib)
    policy = tmp_path / "policy.json"
    policy.write_text(json.dumps({
        "double_allowed": [],
        "budgets": {"default": {"flash": 4096, "ram": 256}, "total": {"flash": 65536, "ram": 1024},
                    **(budgets or {})}}))
    return root, policy


def run_check(tmp_path, root, policy, env=None):
    cmd = [sys.executable, str(CHECK), "--lib-root", str(root), "--policy", str(policy),
           "--build-dir", str(tmp_path / "build"), "--json", str(tmp_path / "report.json")]
    return subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, **(env or {})})


def test_clean_library_passes_and_is_measured(tmp_path):
    root, policy = make_tree(tmp_path)
    r = run_check(tmp_path, root, policy)
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    lib = report["libraries"]["probe"]
    assert 0 < lib["code"] < 4096
    assert lib["budget"] == {"flash": 4096, "ram": 256}     # no entry: the default budget
    assert "(default budget)" in r.stdout
    assert "sinf" in report["files"][next(iter(report["files"]))]["undefined"]


def test_double_fails(tmp_path):
    root, policy = make_tree(tmp_path, CLEAN.replace("2.0f", "2.0").replace("std::sin(x)", "std::sin(double(x))"))
    r = run_check(tmp_path, root, policy)
    assert r.returncode == 1
    assert "double precision" in r.stderr and "probe.cpp" in r.stderr


def test_double_allowed_where_the_policy_says(tmp_path):
    root, policy = make_tree(tmp_path, CLEAN.replace("2.0f", "2.0"))
    p = json.loads(policy.read_text())
    p["double_allowed"] = [str((root / "probe/src/wiiarm/probe.cpp").relative_to(REPO))
                           if (root / "probe").is_relative_to(REPO) else "*/probe.cpp"]
    policy.write_text(json.dumps(p))
    assert run_check(tmp_path, root, policy).returncode == 0


@pytest.mark.parametrize("call", ["std::malloc(16)", "new int[4]", "new Probe"])
def test_heap_fails(tmp_path, call):
    body = CLEAN.replace("namespace wiiarm {", "#include <cstdlib>\nnamespace wiiarm {\nstruct Probe { int v; };\n"
                         f"void* grab() {{ return (void*)({call}); }}")
    root, policy = make_tree(tmp_path, body)
    r = run_check(tmp_path, root, policy)
    assert r.returncode == 1
    assert "heap use" in r.stderr


def test_over_budget_fails(tmp_path):
    root, policy = make_tree(tmp_path, budgets={"probe": {"flash": 16, "ram": 256}})
    r = run_check(tmp_path, root, policy)
    assert r.returncode == 1
    assert "library probe: flash" in r.stderr


def test_new_library_without_manifest_is_found_and_held_to_the_default(tmp_path):
    big = CLEAN + "namespace wiiarm { float big(float* v) { float s = 0;\n" + "".join(
        f"  s = s * v[{i % 7}] + std::cos(v[{(i * 3) % 5}] * {i}.5f);\n" for i in range(400)) + "  return s; } }\n"
    root, policy = make_tree(tmp_path, big, lib="newlib", manifest=False)
    r = run_check(tmp_path, root, policy)
    assert r.returncode == 1, r.stdout
    assert "library newlib: flash" in r.stderr and "4096" in r.stderr


def test_compile_error_names_the_file(tmp_path):
    root, policy = make_tree(tmp_path, CLEAN + "\nint broken(\n")
    r = run_check(tmp_path, root, policy)
    assert r.returncode == 1
    assert "probe.cpp: clang failed" in r.stderr


def test_broken_header_of_a_header_only_library_fails(tmp_path):
    root, policy = make_tree(tmp_path)
    hdr = root / "hdronly" / "src" / "wiiarm"
    hdr.mkdir(parents=True)
    (hdr / "only.h").write_text("#pragma once\nnamespace wiiarm { inline int f() { return undeclared; } }\n")
    r = run_check(tmp_path, root, policy)
    assert r.returncode == 1
    assert "hdronly_headers.cpp: clang failed" in r.stderr and "undeclared" in r.stderr


def test_missing_tool_exits_2(tmp_path):
    root, policy = make_tree(tmp_path)
    r = run_check(tmp_path, root, policy, env={"WIIARM_XTENSA_LLC": "llc-does-not-exist"})
    assert r.returncode == 2
    assert "llc-does-not-exist not found" in r.stderr and "apt-get install" in r.stderr


def test_changed_header_rebuilds(tmp_path):
    root, policy = make_tree(tmp_path)
    assert run_check(tmp_path, root, policy).returncode == 0
    (root / "probe/src/wiiarm/probe.h").write_text(HEADER.replace("= 3", "= undeclared_name"))
    r = run_check(tmp_path, root, policy)
    assert r.returncode == 1, "a header change must recompile its sources"
