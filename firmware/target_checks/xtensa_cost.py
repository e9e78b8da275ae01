#!/usr/bin/env python3
"""Static cost of firmware functions on the ESP32's Xtensa LX6, from the
objects xtensa_lib_check.py builds (run it first; same flags, -O2).

    python3 firmware/target_checks/xtensa_cost.py ROOT_REGEX [ROOT_REGEX ...] [--markdown]

For each root (a regular expression on demangled names, e.g.
'WdlsSolver<5>::step') it disassembles (llc -filetype=asm) and reports:
instructions and bytes of the function, and of its static call tree
(every function it calls directly, transitively, counted once), the
instruction mix (FPU arithmetic, FPU loads/stores, integer, branches),
calls to runtime helpers and libm (__divsf3, sinf, cosf, atan2f, sqrtf,
...) by call site, indirect calls (virtual: not followed; give their
targets as roots) and backward branches (loops: executed more often than
counted here).

These are static counts, not executed instructions: nothing here can run
Xtensa code (QEMU has no ESP32 machine; no linker for windowed-ABI objects).
docs/esp32_cost.md turns them into a time estimate and says how.
"""

import argparse
import re
import subprocess
import sys
from collections import Counter, defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BUILD = REPO / ".pio" / "xtensa_check" / "obj"

FP_ARITH = {"add.s", "sub.s", "mul.s", "madd.s", "msub.s", "neg.s", "abs.s", "div0.s", "divn.s", "recip0.s",
            "sqrt0.s", "rsqrt0.s", "maddn.s", "float.s", "ufloat.s", "trunc.s", "utrunc.s", "round.s",
            "floor.s", "ceil.s", "oeq.s", "olt.s", "ole.s", "ueq.s", "ult.s", "ule.s", "un.s", "mov.s",
            "moveqz.s", "movnez.s", "movltz.s", "movgez.s", "movt.s", "movf.s", "const.s"}
FP_MEM = {"lsi", "ssi", "lsiu", "ssiu", "lsx", "ssx", "lsxu", "ssxu", "wfr", "rfr"}
BRANCH = re.compile(r"^(b\w*|j|jx|loop\w*)$")
CALL = {"call0", "call4", "call8", "call12", "callx0", "callx4", "callx8", "callx12"}


def demangle(names):
    r = subprocess.run(["llvm-cxxfilt-22"], input="\n".join(names), capture_output=True, text=True)
    out = r.stdout.splitlines() if r.returncode == 0 else names
    return dict(zip(names, out))


def parse_asm(text):
    """{symbol: function} with instructions, labels, literal map, call sites."""
    funcs = {}
    literals = {}
    cur = None
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].rstrip()
        if not line.strip():
            continue
        m = re.match(r"\s*\.literal\s+(\.LCPI\w+),\s*(\S+)", line)
        if m:
            literals[m.group(1)] = m.group(2)
            continue
        m = re.match(r"^([A-Za-z_.$][\w.$]*):", line)
        if m:
            name = m.group(1)
            if not name.startswith(".L"):
                cur = funcs.setdefault(name, {"insns": [], "labels": {}})
            elif cur is not None:
                cur["labels"][name] = len(cur["insns"])
            continue
        if cur is None or line.lstrip().startswith("."):
            if re.match(r"\s*\.Lfunc_end", line) or re.match(r"\s*\.size", line):
                cur = None if line.lstrip().startswith(".size") else cur
            continue
        parts = line.split(None, 1)
        if parts:
            cur["insns"].append((parts[0], parts[1] if len(parts) > 1 else ""))
    for f in funcs.values():
        f["literals"] = literals
    return funcs


def analyse(f):
    mix = Counter()
    calls = Counter()
    indirect = 0
    backward = 0
    reg_literal = {}
    for i, (op, args) in enumerate(f["insns"]):
        if op in FP_ARITH:
            mix["fpu"] += 1
        elif op in FP_MEM:
            mix["fpu_mem"] += 1
        elif op in CALL:
            mix["call"] += 1
        elif BRANCH.match(op):
            mix["branch"] += 1
            target = args.split(",")[-1].strip()
            if target in f["labels"] and f["labels"][target] <= i:
                backward += 1
        elif op in ("l32i", "l32i.n", "s32i", "s32i.n", "l8ui", "l16ui", "l16si", "s8i", "s16i", "l32r"):
            mix["load_store"] += 1
        else:
            mix["int"] += 1
        if op == "l32r":
            reg, lit = [a.strip() for a in args.split(",", 1)]
            reg_literal[reg] = f["literals"].get(lit)
        elif op.startswith("callx"):
            target = reg_literal.get(args.strip())
            if target and not re.match(r"^-?\d+$", target):
                calls[target] += 1
            else:
                indirect += 1
        elif op.startswith("call"):
            calls[args.strip()] += 1
    return mix, calls, indirect, backward


def load_all():
    objs = sorted(BUILD.glob("*.bc"))
    if not objs:
        sys.exit("xtensa_cost: no objects: run firmware/target_checks/xtensa_lib_check.py first")
    funcs = {}
    for bc in objs:
        if "_headers" in bc.name:
            continue
        asm = subprocess.run(["llc-22", "-mtriple=xtensa", "-mcpu=esp32", "-O2", "--combiner-disabled",
                              "--function-sections", "-filetype=asm", str(bc), "-o", "-"],
                             capture_output=True, text=True, check=True).stdout
        for name, f in parse_asm(asm).items():
            if name not in funcs or len(f["insns"]) > len(funcs[name]["insns"]):
                funcs[name] = f
    return funcs


def size_bytes(f):
    # Xtensa instructions are 3 bytes, narrow (.n) ones 2.
    return sum(2 if op.endswith(".n") else 3 for op, _ in f["insns"])


def tree(funcs, root):
    seen, stack = [], [root]
    while stack:
        n = stack.pop()
        if n in seen or n not in funcs:
            continue
        seen.append(n)
        stack.extend(analyse(funcs[n])[1])
    return seen


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("roots", nargs="+", help="regex on demangled function names")
    a = ap.parse_args(argv)
    funcs = load_all()
    names = demangle(list(funcs))
    for pattern in a.roots:
        rx = re.compile(pattern)
        roots = [n for n in funcs if rx.search(names[n])]
        if not roots:
            print(f"{pattern}: no function matches")
            continue
        for root in roots:
            members = tree(funcs, root)
            tot_mix, tot_calls, tot_ind, tot_back, tot_bytes = Counter(), Counter(), 0, 0, 0
            for m in members:
                mix, calls, ind, back = analyse(funcs[m])
                tot_mix += mix
                tot_ind += ind
                tot_back += back
                tot_bytes += size_bytes(funcs[m])
                tot_calls.update({c: k for c, k in calls.items() if c not in funcs})
            own_mix, own_calls, own_ind, own_back = analyse(funcs[root])
            print(f"## {names[root]}")
            print(f"  function: {len(funcs[root]['insns'])} instructions, {size_bytes(funcs[root])} bytes, "
                  f"{own_back} backward branches, {own_ind} indirect calls")
            print(f"  call tree: {len(members)} functions, {sum(len(funcs[m]['insns']) for m in members)} "
                  f"instructions, {tot_bytes} bytes, {tot_back} backward branches, {tot_ind} indirect calls")
            print("  mix (tree): " + ", ".join(f"{k} {v}" for k, v in sorted(tot_mix.items())))
            print("  external call sites (tree): " + ", ".join(f"{k} x{v}" for k, v in sorted(tot_calls.items())))
            print("  functions: " + "; ".join(names[m] for m in members[1:]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
