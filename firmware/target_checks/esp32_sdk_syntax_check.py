#!/usr/bin/env python3
"""Syntax-checks the ESP32 target's sources (firmware/src/esp32/*) against the
real SDK headers, for anyone who has the SDK but not a working build.

    python3 firmware/target_checks/esp32_sdk_syntax_check.py \\
        --idf ~/esp/esp-idf                 # ESP-IDF v5.4.x, with components/lwip/lwip
        --template firmware/esp32/bluepad32-template \\
        [--arduino PATH]                     # default: TEMPLATE/components/arduino
        [--arduino-lib PATH ...]             # ArduinoEigen 0.3.2, ArxTypeTraits (the lib_deps);
                                             #   default: .pio/libdeps/esp32dev/*
        [--hal-h PATH]                       # check against another hal.h (see below)
        [--build-dir DIR] [--compiler clang-22]

What it does:
 1. generates sdkconfig.h from firmware/esp32/sdkconfig.defaults with
    esp-idf-kconfig (`pip install esp-idf-kconfig`; its kconfgen is what
    ESP-IDF's build runs) over the Kconfig files of every ESP-IDF component,
    the template's components and Arduino-ESP32;
 2. compiles every firmware/src/esp32/*.c/.cpp with
    `clang-22 --target=xtensa -fsyntax-only` and ESP-IDF's warning flags
    (-Wall -Werror=all ..., as tools/cmake/build.cmake sets them), the
    firmware/lib include paths, and the components' include directories
    (found by name: include/, the esp32 ones, FreeRTOS's and lwIP's port
    directories, BTstack's list, Arduino's cores/variants/libraries).
C headers: newlib's (Debian libnewlib-dev, /usr/include/newlib), as the
ESP-IDF toolchain uses newlib. C++ headers: libc++ 22 with a bare-metal
__config_site (as xtensa_lib_check.py). Exit 0: no errors; 1: errors (every
file's diagnostics are printed); 2: a path or tool is missing.

--hal-h: a directory holding wiiarm/hal.h to use instead of the one in
firmware/lib/hal (put first on the include path), e.g. to check the ESP32
sources against an interface that is about to be merged.

It does not link and it is not GCC 14.2 (which ESP-IDF 5.4 ships): GCC-only
warnings such as -Wdangling-reference are not seen. docs/hardware.md records
the versions it was last run against and the result.
"""

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "firmware" / "src" / "esp32"
LIB = REPO / "firmware" / "lib"
DEFAULTS = REPO / "firmware" / "esp32" / "sdkconfig.defaults"
NEWLIB_INCLUDE = Path("/usr/include/newlib")
LIBCXX_INCLUDE = Path("/usr/lib/llvm-22/include/c++/v1")
EIGEN_INCLUDE = Path("/usr/include/eigen3")

sys.path.insert(0, str(Path(__file__).resolve().parent))
from xtensa_lib_check import IDF_WARNINGS, write_config_site  # noqa: E402

OTHER_TARGETS = re.compile(r"(^|/)(esp32(s2|s3|c2|c3|c5|c6|c61|h2|h21|h4|p4)|linux|riscv|riscv32|posix|mock|"
                           r"test|tests|test_apps|host_test|examples|fuzz|doc|docs)(/|$)")
# Everything is compiled as ESP-IDF builds its components (gnu17 / gnu++2b),
# with -fno-exceptions -fno-rtti (its defaults).
COMMON = ["--target=xtensa", "-fsyntax-only", "-fno-exceptions", "-fno-rtti", "-ffunction-sections",
          "-fdata-sections", "-D_GNU_SOURCE", "-DESP_PLATFORM", "-DIDF_VER=\"v5.4.1\"", "-DARDUINO=10812",
          "-DARDUINO_ARCH_ESP32", "-DARDUINO_BOARD=\"ESP32_DEV\"", "-DARDUINO_VARIANT=\"esp32\"",
          "-DESP32=ESP32", "-DEIGEN_NO_IO", "-D__XTENSA__", "-D__XTENSA_WINDOWED_ABI__=1",
          "-DSOC_MMU_PAGE_SIZE=CONFIG_MMU_PAGE_SIZE", "-DSOC_XTAL_FREQ_MHZ=CONFIG_XTAL_FREQ",
          "-DUNITY_INCLUDE_CONFIG_H", "-D_POSIX_READER_WRITER_LOCKS"]
# Warnings clang has and GCC (which builds the firmware) does not: reported,
# not fatal, as in xtensa_lib_check.py; plus what the SDK's own headers
# trigger in clang.
CLANG_ONLY = ["-Wno-error=unused-private-field", "-Wno-unknown-attributes", "-Wno-gnu-variable-sized-type-not-at-end",
              "-Wno-c2x-extensions", "-Wno-c23-extensions", "-Wno-extern-c-compat", "-Wno-unknown-warning-option",
              "-Wno-single-bit-bitfield-constant-conversion", "-Wno-tautological-pointer-compare",
              "-Wno-deprecated-volatile", "-Wno-error=deprecated-declarations"]


class SetupError(Exception):
    pass


def need(path, what):
    if not Path(path).exists():
        raise SetupError(f"{path} not found ({what})")
    return Path(path)


def component_dirs(idf, template, arduino):
    comps = sorted(p for p in (idf / "components").iterdir() if p.is_dir())
    comps += sorted(p for p in (template / "components").iterdir() if p.is_dir() and p.name != "arduino")
    return comps + [arduino]


def kconfig_files(comps):
    kconfigs, projbuilds = [], []
    for c in comps:
        if (c / "Kconfig").is_file():
            kconfigs.append(c / "Kconfig")
        if (c / "Kconfig.projbuild").is_file():
            projbuilds.append(c / "Kconfig.projbuild")
    return kconfigs, projbuilds


def generate_sdkconfig(idf, comps, out):
    """sdkconfig.h as ESP-IDF's tools/cmake/kconfig.cmake makes it."""
    try:
        import kconfgen  # noqa: F401
    except ImportError:
        raise SetupError("esp-idf-kconfig is not installed (pip install esp-idf-kconfig)") from None
    kconfigs, projbuilds = kconfig_files(comps)
    out.mkdir(parents=True, exist_ok=True)
    src_k, src_p = out / "kconfigs.in", out / "kconfigs_projbuild.in"
    src_k.write_text("".join(f'source "{k}"\n' for k in kconfigs))
    src_p.write_text("".join(f'source "{k}"\n' for k in projbuilds))
    version = re.findall(r"set\(IDF_VERSION_(MAJOR|MINOR|PATCH) (\d+)\)", (idf / "tools/cmake/version.cmake").read_text())
    idf_version = ".".join(v for _, v in version)
    env = {"COMPONENT_KCONFIGS": ";".join(map(str, kconfigs)),
           "COMPONENT_KCONFIGS_PROJBUILD": ";".join(map(str, projbuilds)),
           "COMPONENT_SDKCONFIG_RENAMES": ";".join(str(f) for c in comps
                                                   for f in (c / "sdkconfig.rename", c / "sdkconfig.rename.esp32")
                                                   if f.is_file()),
           "IDF_TARGET": "esp32", "IDF_TOOLCHAIN": "gcc", "IDF_VERSION": idf_version, "IDF_ENV_FPGA": "",
           "IDF_PATH": str(idf), "COMPONENT_KCONFIGS_SOURCE_FILE": str(src_k),
           "COMPONENT_KCONFIGS_PROJBUILD_SOURCE_FILE": str(src_p)}
    env_file = out / "config.env"
    env_file.write_text(json.dumps(env))
    sdkconfig = out / "sdkconfig"
    sdkconfig.unlink(missing_ok=True)
    cmd = [sys.executable, "-m", "kconfgen", "--list-separator=semicolon", "--kconfig", str(idf / "Kconfig"),
           "--sdkconfig-rename", str(idf / "sdkconfig.rename"), "--config", str(sdkconfig),
           "--defaults", str(DEFAULTS), "--env-file", str(env_file),
           "--output", "header", str(out / "sdkconfig.h"), "--output", "config", str(sdkconfig)]
    r = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "IDF_INIT_VERSION": idf_version,
                                                                  **env})
    if r.returncode != 0:
        raise SetupError(f"kconfgen failed:\n{r.stdout}\n{r.stderr}")
    # A defaults line that names no Kconfig option is silently dropped by
    # kconfgen: report it (a typo would otherwise go unnoticed).
    produced = sdkconfig.read_text()
    renames = {}
    for f in [idf / "sdkconfig.rename"] + [c / n for c in comps for n in ("sdkconfig.rename",
                                                                          "sdkconfig.rename.esp32")]:
        if f.is_file():
            for line in f.read_text().splitlines():
                parts = line.split()
                if len(parts) == 2 and parts[0].startswith("CONFIG_"):
                    renames[parts[0]] = parts[1].lstrip("!")
    unknown = []
    for line in DEFAULTS.read_text().splitlines():
        m = re.match(r"(CONFIG_\w+)=(.*)", line.strip())
        name = renames.get(m.group(1), m.group(1)) if m else None
        if m and not re.search(rf"^{name}=|^# {name} is not set", produced, re.M):
            unknown.append(m.group(1))
    return out / "sdkconfig.h", idf_version, unknown, r.stderr.strip()


def include_dirs(idf, template, arduino, comps):
    dirs = []

    def add(p):
        p = Path(p)
        if p.is_dir() and p not in dirs:
            dirs.append(p)

    c = idf / "components"
    # FreeRTOS and lwIP: the port directories their CMakeLists list.
    for rel in ["freertos/config/include", "freertos/config/include/freertos", "freertos/config/xtensa/include",
                "freertos/FreeRTOS-Kernel/include", "freertos/FreeRTOS-Kernel/portable/xtensa/include",
                "freertos/FreeRTOS-Kernel/portable/xtensa/include/freertos", "freertos/esp_additions/include",
                "newlib/platform_include", "esp_rom/include", "esp_rom/include/esp32", "esp_rom/esp32",
                "lwip/include", "lwip/include/apps", "lwip/include/apps/sntp", "lwip/lwip/src/include",
                "lwip/port/include", "lwip/port/freertos/include", "lwip/port/esp32xx/include",
                "lwip/port/esp32xx/include/arch", "bt/include/esp32/include", "soc/esp32", "soc/esp32/include", "soc/esp32/register",
                "hal/esp32/include", "xtensa/esp32/include", "xtensa/include", "esp_hw_support/include/soc"]:
        add(c / rel)
    for comp in comps:
        if comp.parent == c and comp.name == "bt":
            continue  # controller only (CONFIG_BT_CONTROLLER_ONLY): no Bluedroid/NimBLE headers
        if OTHER_TARGETS.search(comp.name):
            continue  # the linux host target's component, test components
        if comp == arduino or comp.name in ("btstack",):
            continue
        for d in sorted(comp.rglob("include")):
            rel = d.relative_to(comp).as_posix()
            if d.is_dir() and not OTHER_TARGETS.search(rel) and rel.count("/") <= 3:
                add(d)
    # BTstack: the list in its CMakeLists.txt.
    bt = template / "components" / "btstack"
    m = re.search(r"set\(include_dirs(.*?)\)", (bt / "CMakeLists.txt").read_text(), re.S)
    for rel in re.findall(r'"([^"$]+)"', m.group(1) if m else ""):
        add(bt / rel)
    add(bt / "include")
    # Arduino-ESP32: the core, the variant, every library's src.
    add(arduino / "cores" / "esp32")
    add(arduino / "variants" / "esp32")
    for lib in sorted((arduino / "libraries").glob("*/src")):
        add(lib)
    return dirs


def newlib_shim(build):
    """Debian's newlib 3.3 declares `struct _reent *const _global_impure_ptr`,
    ESP-IDF's platform_include/sys/reent.h (for the toolchain's newlib 4)
    redeclares it without const. This sys/reent.h sits between the two on
    the include path and hides the older declaration's name."""
    shim = build / "newlib_shim" / "sys" / "reent.h"
    shim.parent.mkdir(parents=True, exist_ok=True)
    shim.write_text("/* generated by esp32_sdk_syntax_check.py: see newlib_shim() */\n"
                    "#define _global_impure_ptr _wiiarm_newlib33_global_impure_ptr\n"
                    "#include_next <sys/reent.h>\n#undef _global_impure_ptr\n")
    return shim.parents[1]


def check(args):
    idf = need(args.idf, "ESP-IDF checkout").resolve()
    template = need(args.template, "esp-idf-arduino-bluepad32-template checkout").resolve()
    arduino = need(args.arduino or template / "components" / "arduino", "Arduino-ESP32").resolve()
    need(idf / "components" / "lwip" / "lwip" / "src" / "include", "ESP-IDF's lwip submodule (git submodule update)")
    need(arduino / "cores" / "esp32" / "Arduino.h", "Arduino-ESP32 core (template submodule components/arduino)")
    need(template / "components" / "bluepad32" / "include", "the template's bluepad32 component")
    compiler = shutil.which(args.compiler)
    if compiler is None:
        raise SetupError(f"{args.compiler} not found (apt-get install clang-22 libc++-22-dev)")
    for d, what in [(NEWLIB_INCLUDE, "libnewlib-dev"), (LIBCXX_INCLUDE, "libc++-22-dev"),
                    (EIGEN_INCLUDE, "libeigen3-dev")]:
        need(d, f"apt-get install {what}")

    build = Path(args.build_dir or tempfile.mkdtemp(prefix="wiiarm_sdk_check_")).resolve()
    comps = component_dirs(idf, template, arduino)
    header, idf_version, unknown, kconf_log = generate_sdkconfig(idf, comps, build / "config")
    cxx_config = write_config_site(build)
    arduino_version = ".".join(re.findall(r"ESP_ARDUINO_VERSION_(?:MAJOR|MINOR|PATCH)\s+(\d+)",
                                          (arduino / "cores/esp32/esp_arduino_version.h").read_text()))
    print(f"ESP-IDF {idf_version} ({idf}), Arduino-ESP32 {arduino_version} ({arduino}), template {template}")
    if unknown:
        print("note: these sdkconfig.defaults lines have no effect (no such option for this SDK and target, "
              "or its dependencies are off): " + ", ".join(unknown))

    incs = include_dirs(idf, template, arduino, comps)
    shim = newlib_shim(build)
    lib_incs = [LIB / p.name / "src" for p in sorted(LIB.iterdir()) if (LIB / p.name / "src").is_dir()]
    libdeps = [Path(p).resolve() for p in args.arduino_lib] or sorted((REPO / ".pio/libdeps/esp32dev").glob("*"))
    for lib in libdeps:
        lib_incs.append(lib / "src" if (lib / "src").is_dir() else lib)
    if not any((p / "ArduinoEigenDense.h").is_file() for p in lib_incs):
        raise SetupError("ArduinoEigen not found: give --arduino-lib PATH (hideakitai/ArduinoEigen 0.3.2 and "
                         "hideakitai/ArxTypeTraits), or run `pio pkg install -e esp32dev` first")
    if args.hal_h:
        lib_incs.insert(0, need(Path(args.hal_h) / "wiiarm" / "hal.h", "--hal-h DIR/wiiarm/hal.h").parents[1])
    workarounds = []
    if arduino_version.startswith("3.0."):
        # Arduino-ESP32 3.0.x tests SOC_TOUCH_VERSION_1, which ESP-IDF 5.4
        # renamed (SOC_TOUCH_SENSOR_VERSION): reading 3.0 headers with 5.4 only.
        workarounds.append("-DSOC_TOUCH_VERSION_1=1")
    base = [compiler, *COMMON, *workarounds, *IDF_WARNINGS, *CLANG_ONLY, "-include", str(header), f"-I{header.parent}",
            f"-I{SRC}", *[f"-I{p}" for p in lib_incs], *[f"-I{p}" for p in incs], "-nostdlibinc",
            "-isystem", str(EIGEN_INCLUDE)]
    sources = sorted(p for p in SRC.iterdir() if p.suffix in (".c", ".cpp"))
    failed = 0
    for src in sources:
        if src.suffix == ".c":
            lang = ["-x", "c", "-std=gnu17"]
        else:
            lang = ["-x", "c++", "-std=gnu++2b", "-nostdinc++", "-isystem", str(cxx_config), "-isystem",
                    str(LIBCXX_INCLUDE)]
        cmd = base[:1] + lang + base[1:] + ["-isystem", str(shim), "-isystem", str(NEWLIB_INCLUDE), str(src)]
        r = subprocess.run(cmd, capture_output=True, text=True)
        status = "ok" if r.returncode == 0 else "FAILED"
        warnings = r.stderr.count("warning:")
        print(f"{status:6} {src.relative_to(REPO)}" + (f" ({warnings} warnings)" if warnings else ""))
        if r.stderr.strip() and (r.returncode != 0 or args.verbose):
            print(r.stderr.strip())
        failed += r.returncode != 0
    print(f"{len(sources) - failed} of {len(sources)} sources pass the syntax check"
          + (f"; build dir {build}" if args.build_dir else ""))
    return 1 if failed else 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--idf", required=True, help="ESP-IDF checkout (v5.4.x, submodules present)")
    ap.add_argument("--template", required=True, help="esp-idf-arduino-bluepad32-template checkout")
    ap.add_argument("--arduino", help="Arduino-ESP32 (default: TEMPLATE/components/arduino)")
    ap.add_argument("--arduino-lib", action="append", default=[],
                    help="an Arduino library of platformio.ini's lib_deps (repeat; default .pio/libdeps/esp32dev/*)")
    ap.add_argument("--hal-h", help="directory with wiiarm/hal.h to use instead of firmware/lib/hal's")
    ap.add_argument("--build-dir", help="keep sdkconfig.h and the generated files here")
    ap.add_argument("--compiler", default="clang-22")
    ap.add_argument("-v", "--verbose", action="store_true", help="print warnings of passing files too")
    a = ap.parse_args(argv)
    try:
        return check(a)
    except SetupError as err:
        print(f"sdk check: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
