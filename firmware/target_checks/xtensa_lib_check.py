#!/usr/bin/env python3
"""Compiles every portable firmware library (firmware/lib/*) for the ESP32's
Xtensa LX6 core and checks what the objects need from the world.

    python3 firmware/target_checks/xtensa_lib_check.py [--jobs N] [--json FILE]

No ESP32 toolchain exists on the project's machines, but Debian's
clang-22/llvm-22 carry LLVM's Xtensa backend with an `esp32` CPU. The clang
driver rejects -mcpu=esp32, so each source goes to LLVM IR with
--target=xtensa and `llc -mcpu=esp32` makes the object. C headers come from
picolibc-xtensa-lx106-elf, C++ headers from libc++-22-dev with a
__config_site (generated here from the installed one) that turns off
threads, locales, wide characters, filesystem and the random device.
llc needs --combiner-disabled (it aborts selecting float-constant selects,
"Cannot select ... TargetConstantPool [2 x float]") and --function-sections
(object emission fails with "fixup value must be 4-byte aligned" without).

Libraries and sources are discovered: every folder firmware/lib/<name>/,
every .c/.cpp under its src/ (every header too, in one generated unit per
library, so header-only libraries are compiled as well). Fails (exit 1) on
  - a source that does not compile under ESP-IDF's warning flags;
  - a soft-double helper (__adddf3, __muldf3, __extendsfdf2, ...) or a
    double-precision libm call outside the files allowed in
    xtensa_policy.json (the console's text and parameter code): the ESP32's
    FPU is single precision, every double operation is a library call;
  - any heap reference (malloc, calloc, realloc, free, operator new);
  - a library over its code-size budget (xtensa_policy.json; a library
    without an entry gets the default budget, so a new library is bounded
    from its first commit).
Exit 2: a tool is missing or the arguments are wrong.

Objects and IR are kept in --build-dir (default .pio/xtensa_check) and
rebuilt only when a source or one of its headers changed.
"""

import argparse
import concurrent.futures
import fnmatch
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
POLICY = Path(__file__).resolve().with_name("xtensa_policy.json")

TOOLS = {"clang": "clang-22", "llc": "llc-22", "nm": "llvm-nm-22", "size": "llvm-size-22"}
APT_HINT = "apt-get install clang-22 llvm-22 libc++-22-dev picolibc-xtensa-lx106-elf"
PICOLIBC_INCLUDE = Path("/usr/lib/xtensa-lx106-elf/include")
LIBCXX_INCLUDE = Path("/usr/lib/llvm-22/include/c++/v1")
EIGEN_INCLUDE = Path("/usr/include/eigen3")

# ESP-IDF 5.4.1's warning set for C/C++ (tools/cmake/build.cmake and the
# top-level CMakeLists.txt with CONFIG_COMPILER_DISABLE_DEFAULT_ERRORS=y,
# its default: -Werror becomes -Werror=all), as far as clang knows them.
IDF_WARNINGS = ["-Wall", "-Werror=all", "-Wno-error=unused-function", "-Wno-error=unused-variable",
                "-Wno-error=unused-but-set-variable", "-Wno-error=deprecated-declarations", "-Wextra",
                "-Wno-error=extra", "-Wno-unused-parameter", "-Wno-sign-compare", "-Wno-enum-conversion",
                # clang-only warnings GCC (which builds the firmware) does not have: reported, not fatal
                "-Wno-error=unused-private-field"]
# IDF defaults: no exceptions, no RTTI; function/data sections.
COMMON_FLAGS = ["--target=xtensa", "-O2", "-ffunction-sections", "-fdata-sections", "-fno-exceptions",
                "-fno-rtti", "-fno-threadsafe-statics", "-DEIGEN_NO_IO", "-DESP_PLATFORM"]
LLC_FLAGS = ["-mtriple=xtensa", "-mcpu=esp32", "-O2", "--combiner-disabled", "--function-sections",
             "--data-sections"]

HEAP = re.compile(r"^(malloc|calloc|realloc|free|strdup|strndup|aligned_alloc|posix_memalign|_Zn[wa]\w*)$")
SOFT_DOUBLE = re.compile(
    r"^(__(add|sub|mul|div|neg)df3|__extendsfdf2|__truncdfsf2|__fix(uns)?df[sd]i|__float(un)?[sd]idf"
    r"|__(eq|ne|lt|le|gt|ge|unord|cmp)df2"
    r"|sin|cos|tan|asin|acos|atan|atan2|sinh|cosh|tanh|sqrt|exp|exp2|log|log2|log10|pow|fmod|hypot"
    r"|floor|ceil|round|trunc|lround|nearbyint|rint|cbrt|strtod|atof)$")


class CheckError(Exception):
    """Exit 2: the check itself cannot run."""


def find_tools():
    found = {}
    for key, default in TOOLS.items():
        name = os.environ.get(f"WIIARM_XTENSA_{key.upper()}", default)
        path = shutil.which(name)
        if path is None:
            raise CheckError(f"{name} not found ({APT_HINT})")
        found[key] = path
    for d, what in [(PICOLIBC_INCLUDE, "picolibc-xtensa-lx106-elf"), (LIBCXX_INCLUDE, "libc++-22-dev"),
                    (EIGEN_INCLUDE, "libeigen3-dev")]:
        if not d.is_dir():
            raise CheckError(f"{d} missing (apt-get install {what})")
    return found


def write_config_site(build_dir):
    """libc++'s __config_site for a bare-metal, single-threaded picolibc target."""
    src = (LIBCXX_INCLUDE / "__config_site").read_text()
    flips = {"_LIBCPP_HAS_THREADS": "0", "_LIBCPP_HAS_MONOTONIC_CLOCK": "0", "_LIBCPP_HAS_FILESYSTEM": "0",
             "_LIBCPP_HAS_RANDOM_DEVICE": "0", "_LIBCPP_HAS_LOCALIZATION": "0", "_LIBCPP_HAS_WIDE_CHARACTERS": "0",
             "_LIBCPP_HAS_TIME_ZONE_DATABASE": "0", "_LIBCPP_LIBC_PICOLIBC": "1"}
    for name, value in flips.items():
        src, n = re.subn(rf"#define {name} \d+", f"#define {name} {value}", src)
        if n != 1:
            raise CheckError(f"{LIBCXX_INCLUDE}/__config_site has no '#define {name} N': unknown libc++ layout")
    src = src.replace("#define _LIBCPP_PSTL_BACKEND_STD_THREAD", "#define _LIBCPP_PSTL_BACKEND_SERIAL")
    out = build_dir / "include" / "__config_site"
    out.parent.mkdir(parents=True, exist_ok=True)
    if not out.exists() or out.read_text() != src:
        out.write_text(src)
    return out.parent


def discover(lib_root):
    """{library name: ([sources], [headers])} for every folder of lib_root, as
    PlatformIO's library finder sees them: sources under src/ if it exists,
    else the whole folder (a library.json is optional)."""
    libs = {}
    for lib in sorted(p for p in lib_root.iterdir() if p.is_dir() and not p.name.startswith(".")):
        root = lib / "src" if (lib / "src").is_dir() else lib
        files = sorted(p for p in root.rglob("*") if p.is_file())
        libs[lib.name] = ([p for p in files if p.suffix in (".c", ".cpp")],
                          [p for p in files if p.suffix in (".h", ".hpp")])
    if not libs:
        raise CheckError(f"no library under {lib_root}")
    return libs


def header_unit(build_dir, lib_root, name, headers):
    """A translation unit that includes every header of a library, so
    header-only libraries (solver, bp32_map) and headers no source includes
    are compiled for the target too."""
    src = build_dir / "headers" / f"{name}_headers.cpp"
    src.parent.mkdir(parents=True, exist_ok=True)
    base = lib_root / name / "src" if (lib_root / name / "src").is_dir() else lib_root / name
    text = "// generated by xtensa_lib_check.py: every header of firmware/lib/%s\n" % name
    text += "".join(f'#include "{h.relative_to(base).as_posix()}"\n' for h in headers)
    if not src.exists() or src.read_text() != text:
        src.write_text(text)
    return src


def stale(obj, dep):
    if not obj.exists() or not dep.exists():
        return True
    t = obj.stat().st_mtime
    text = dep.read_text().replace("\\\n", " ")
    deps = text.split(":", 1)[1].split() if ":" in text else []
    return any(not Path(d).exists() or Path(d).stat().st_mtime > t for d in deps)


def compile_one(tools, src, out_dir, includes, config_dir):
    """(obj, error text or None, warnings). IR first, then llc to an object."""
    rel = src.relative_to(REPO) if src.is_relative_to(REPO) else src
    stem = out_dir / (hashlib.sha1(str(src).encode()).hexdigest()[:10] + "_" + src.stem)
    bc, obj, dep = stem.with_suffix(".bc"), stem.with_suffix(".o"), stem.with_suffix(".d")
    if not stale(obj, dep):
        return obj, None, ""
    std = ["-std=gnu17"] if src.suffix == ".c" else ["-std=gnu++17", "-nostdinc++", "-isystem", str(config_dir),
                                                      "-isystem", str(LIBCXX_INCLUDE)]
    cmd = [tools["clang"], *COMMON_FLAGS, *IDF_WARNINGS, *std, "-nostdlibinc", "-isystem", str(PICOLIBC_INCLUDE),
           "-isystem", str(EIGEN_INCLUDE), *[f"-I{i}" for i in includes], "-MD", "-MF", str(dep),
           "-emit-llvm", "-c", str(src), "-o", str(bc)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        return None, f"{rel}: clang failed\n{r.stderr.strip()}", ""
    warnings = r.stderr.strip()
    r = subprocess.run([tools["llc"], *LLC_FLAGS, "-filetype=obj", str(bc), "-o", str(obj)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        obj.unlink(missing_ok=True)
        return None, f"{rel}: llc failed\n{r.stderr.strip()[-2000:]}", warnings
    return obj, None, warnings


def undefined_symbols(tools, obj):
    r = subprocess.run([tools["nm"], "-u", "-j", str(obj)], capture_output=True, text=True, check=True)
    return sorted(set(r.stdout.split()))


def sections(tools, obj):
    """[(name, size)] of the object's allocated sections."""
    r = subprocess.run([tools["size"], "-A", str(obj)], capture_output=True, text=True, check=True)
    out = []
    for line in r.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[1].isdigit() and parts[0].startswith((".text", ".literal", ".rodata",
                                                                             ".data", ".bss", ".sdata", ".sbss")):
            out.append((parts[0], int(parts[1])))
    return out


def kind(section):
    if section.startswith((".text", ".literal")):
        return "code"
    if section.startswith(".rodata"):
        return "rodata"
    return "ram"


def allowed(policy_globs, rel):
    return any(fnmatch.fnmatch(rel, g) for g in policy_globs)


def run(lib_root, build_dir, jobs, json_out, policy_path):
    tools = find_tools()
    policy = json.loads(policy_path.read_text())
    found = discover(lib_root)
    libs = {name: srcs for name, (srcs, _) in found.items()}
    includes = [lib_root / n / "src" if (lib_root / n / "src").is_dir() else lib_root / n for n in libs]
    config_dir = write_config_site(build_dir)
    obj_dir = build_dir / "obj"
    obj_dir.mkdir(parents=True, exist_ok=True)

    work = [(name, src) for name, srcs in libs.items() for src in srcs]
    headers_only = {header_unit(build_dir, lib_root, name, hdrs): name for name, (_, hdrs) in found.items() if hdrs}
    work += [(name, src) for src, name in headers_only.items()]
    errors, objects = [], {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(compile_one, tools, src, obj_dir, includes, config_dir): (name, src)
                   for name, src in work}
        for fut in concurrent.futures.as_completed(futures):
            name, src = futures[fut]
            obj, err, warn = fut.result()
            if warn:
                print(f"warning (not fatal): {warn}", file=sys.stderr)
            if err:
                errors.append(err)
            elif src not in headers_only:  # header units compile, but their inline code is counted where used
                objects[src] = (name, obj)

    violations = []
    seen_sections = set()  # a COMDAT (template, inline) section counts once, like after linking
    report = {"libraries": {}, "files": {}}
    for name in libs:
        report["libraries"][name] = {"code": 0, "rodata": 0, "ram": 0, "sources": len(libs[name])}
    for src in sorted(objects, key=lambda p: str(p)):
        name, obj = objects[src]
        rel = str(src.relative_to(REPO)) if src.is_relative_to(REPO) else str(src)
        und = undefined_symbols(tools, obj)
        heap = [s for s in und if HEAP.match(s)]
        doubles = [s for s in und if SOFT_DOUBLE.match(s)]
        if heap:
            violations.append(f"{rel}: heap use: {', '.join(heap)} (the control path must not allocate)")
        if doubles and not allowed(policy["double_allowed"], rel):
            violations.append(f"{rel}: double precision on a single-precision FPU: {', '.join(doubles)} "
                              "(use float and the f-suffixed libm functions)")
        sizes = {"code": 0, "rodata": 0, "ram": 0}
        for sec, size in sections(tools, obj):
            key = sec if (".text._Z" in sec or ".rodata._Z" in sec or ".literal._Z" in sec) else None
            if key and key in seen_sections:
                continue
            if key:
                seen_sections.add(key)
            sizes[kind(sec)] += size
        for k, v in sizes.items():
            report["libraries"][name][k] += v
        report["files"][rel] = {"library": name, **sizes, "undefined": und}

    budgets = policy["budgets"]
    for name, got in report["libraries"].items():
        got["flash"] = got["code"] + got["rodata"]
        budget = budgets.get(name, budgets["default"])
        got["budget"] = budget
        for k in ("flash", "ram"):
            if got[k] > budget[k]:
                violations.append(f"library {name}: {k} {got[k]} bytes > budget {budget[k]} "
                                  f"({policy_path.name}: raise it only with a reason)")
    # The total is what the ESP32 image may carry: libraries it never links
    # (policy "not_in_image": the twin's simulated servos) are checked like the
    # others but not counted in it.
    in_image = {n: v for n, v in report["libraries"].items() if n not in policy.get("not_in_image", ())}
    total = {k: sum(v[k] for v in in_image.values()) for k in ("code", "rodata", "ram", "flash")}
    report["total"] = total
    for k in ("flash", "ram"):
        if total[k] > budgets["total"][k]:
            violations.append(f"all libraries: {k} {total[k]} bytes > total budget {budgets['total'][k]}")

    print(f"{'library':<12} {'files':>5} {'code':>7} {'rodata':>7} {'flash':>7} {'ram':>5}   budget flash/ram")
    for name, got in report["libraries"].items():
        b = got["budget"]
        mark = "" if name in budgets else "  (default budget)"
        print(f"{name:<12} {got['sources']:>5} {got['code']:>7} {got['rodata']:>7} {got['flash']:>7} {got['ram']:>5}"
              f"   {b['flash']}/{b['ram']}{mark}")
    print(f"{'total':<12} {len(objects):>5} {total['code']:>7} {total['rodata']:>7} {total['flash']:>7} "
          f"{total['ram']:>5}   {budgets['total']['flash']}/{budgets['total']['ram']}")
    if json_out:
        Path(json_out).write_text(json.dumps(report, indent=1, sort_keys=True) + "\n")
    for e in errors:
        print(f"error: {e}", file=sys.stderr)
    for v in violations:
        print(f"violation: {v}", file=sys.stderr)
    if errors or violations:
        print(f"xtensa check FAILED: {len(errors)} compile error(s), {len(violations)} violation(s)", file=sys.stderr)
        return 1
    print(f"xtensa check passed: {len(objects)} sources in {len(libs)} libraries, no heap, "
          "no double outside the allowed files, within budget")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lib-root", type=Path, default=REPO / "firmware" / "lib")
    ap.add_argument("--build-dir", type=Path, default=REPO / ".pio" / "xtensa_check")
    ap.add_argument("--policy", type=Path, default=POLICY)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--json", help="write sizes and undefined symbols per file to this file")
    a = ap.parse_args(argv)
    try:
        return run(a.lib_root.resolve(), a.build_dir.resolve(), max(1, a.jobs), a.json, a.policy)
    except CheckError as err:
        print(f"xtensa check: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
