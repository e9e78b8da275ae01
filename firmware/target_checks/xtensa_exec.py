#!/usr/bin/env python3
"""Executed instruction counts of firmware/lib on an Xtensa core, in CI.

    python3 firmware/target_checks/xtensa_exec.py [--write] [--jobs N]

Builds the named scenarios (xtensa_exec/scenarios*.cpp: WDLS steps, FK,
teleop ticks, servo encoders, telemetry, whole application ticks) for QEMU's
de233_fpu core and for the host (xtensa_exec_build.py), runs both, and
  - fails (exit 1) when any scenario's output differs, bit for bit, between
    the Xtensa run and the host run of the same source;
  - counts the instructions each scenario executes (xtensa_exec_count.py)
    and fails when one grew more than 5 % over the committed figure
    (xtensa_exec_figures.json) or the figures name other scenarios;
  - fails when docs/esp32_cost.md is not what the figures render to.
--write stores the new figures and regenerates docs/esp32_cost.md.
Exit 2: a tool is missing (qemu-system-misc, binutils-xtensa-lx106,
newlib-source; see .ci/run) or the arguments are wrong.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import xtensa_exec_build as build_mod  # noqa: E402
import xtensa_exec_count as count_mod  # noqa: E402
import xtensa_exec_doc as doc_mod  # noqa: E402
import xtensa_lib_check as lib_check  # noqa: E402

REPO = lib_check.REPO
FIGURES = Path(__file__).resolve().with_name("xtensa_exec_figures.json")
DOC = REPO / "docs" / "esp32_cost.md"
GROWTH = 1.05


def scenario_outputs(text):
    """[(name, [output lines])] in order."""
    out = []
    for line in text.splitlines():
        if line.startswith("S "):
            out.append((line[2:], []))
        elif out:
            out[-1][1].append(line)
        else:
            out.append(("(before the first scenario)", [line]))
    return out


def measure(jobs, build_dir):
    tools, elf, host = build_mod.build(build_dir, jobs)
    h = subprocess.run([str(host)], capture_output=True, text=True, stdin=subprocess.DEVNULL)
    with tempfile.TemporaryDirectory() as tmp:
        fifo = Path(tmp) / "exec.log"
        os.mkfifo(fifo)
        proc = subprocess.Popen([tools["qemu"], "-M", "sim", "-cpu", "de233_fpu", "-nographic", "-semihosting",
                                 "-monitor", "none", "-kernel", str(elf), "-singlestep", "-d", "exec,nochain",
                                 "-D", str(fifo)], stdout=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True)
        syms, c_names = count_mod.symbols(tools["nm"], elf)
        counter = count_mod.Counter(syms)
        with open(fifo, errors="replace") as log:
            counts = counter.feed(log)
        t_out = proc.stdout.read()
        rc = proc.wait()
    problems = []
    if rc != 0 or h.returncode != 0:
        problems.append(f"exit status: xtensa {rc}, host {h.returncode}\n{t_out[-500:]}\n{h.stdout[-500:]}")
    t_sc, h_sc = scenario_outputs(t_out), scenario_outputs(h.stdout)
    for i, (ts, hs) in enumerate(zip(t_sc, h_sc)):
        if ts != hs:
            problems.append(f"scenario {ts[0]!r}: xtensa output {ts[1][:2]} != host {hs[1][:2]}")
    if len(t_sc) != len(h_sc):
        problems.append(f"{len(t_sc)} scenarios ran on the xtensa core, {len(h_sc)} on the host")
    names = [n for n, _ in t_sc if n != "(before the first scenario)"]
    if len(names) != len(counts):
        problems.append(f"{len(counts)} marked regions for {len(names)} scenarios")
    results = {}
    for name, c in zip(names, counts):
        lib = {f: {"calls": c["calls"].get(f, 0), "instructions": n} for f, n in c["self"].items() if f in c_names}
        results[name] = {"instructions": c["instructions"], "window": c["window"],
                         "window_exceptions": c["window_exceptions"],
                         "functions": dict(sorted(c["self"].items(), key=lambda kv: -kv[1])), "library": lib}
    return results, problems


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write", action="store_true", help="store the figures and regenerate docs/esp32_cost.md")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--build-dir", type=Path, default=REPO / ".pio" / "xtensa_exec")
    a = ap.parse_args(argv)
    try:
        results, problems = measure(max(1, a.jobs), a.build_dir.resolve())
    except lib_check.CheckError as e:
        print(f"xtensa exec: {e}", file=sys.stderr)
        return 2
    except build_mod.BuildError as e:
        print(f"xtensa exec: build failed: {e}", file=sys.stderr)
        return 1
    for p in problems:
        print(f"mismatch: {p}", file=sys.stderr)
    if problems:
        print("xtensa exec FAILED: the Xtensa run and the host run disagree", file=sys.stderr)
        return 1
    old = json.loads(FIGURES.read_text()) if FIGURES.exists() else {"scenarios": {}}
    print(f"{'scenario':<44} {'instructions':>12} {'committed':>10} {'window':>7}")
    regressions = []
    for name, r in results.items():
        was = old["scenarios"].get(name, {}).get("instructions")
        print(f"{name:<44} {r['instructions']:>12} {was if was is not None else '-':>10} {r['window']:>7}")
        if was is not None and r["instructions"] > was * GROWTH:
            regressions.append(f"{name}: {r['instructions']} instructions > {was} committed + 5 %")
    if a.write:
        FIGURES.write_text(json.dumps({"_comment": "generated by xtensa_exec.py --write: executed instructions on "
                                       "QEMU's de233_fpu per scenario", "scenarios": results},
                                      indent=1, sort_keys=False) + "\n")
        DOC.write_text(doc_mod.render(results))
        print(f"wrote {FIGURES.relative_to(REPO)} and {DOC.relative_to(REPO)}")
        return 0
    if set(results) != set(old["scenarios"]):
        regressions.append("scenarios differ from the committed figures: "
                           f"new {sorted(set(results) - set(old['scenarios']))}, "
                           f"gone {sorted(set(old['scenarios']) - set(results))} (run with --write)")
    if DOC.read_text() != doc_mod.render(old["scenarios"]):
        regressions.append(f"{DOC.relative_to(REPO)} is not generated from the committed figures (run with --write)")
    for r in regressions:
        print(f"regression: {r}", file=sys.stderr)
    if regressions:
        return 1
    print(f"xtensa exec passed: {len(results)} scenarios bit-identical to the host, none over its figure + 5 %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
