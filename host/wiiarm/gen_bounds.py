"""The firmware's parameter bounds as a Python module, so the arm-file loader
checks against the very numbers the device validates with (one fact, one
place: the C++). `wiiarm gen` writes host/wiiarm/param_bounds.py from

- firmware/lib/console/src/wiiarm/param_defs.h: the `constexpr` bounds
  (kRevoluteBound, kPrismaticSpeedMax, kRawMax, ...);
- firmware/lib/console/src/wiiarm/param_defs.cpp: the rows of the parameter
  table (name, scope, type, range, exclusive minimum);
- firmware/lib/solver/src/wiiarm/joint_types.h: kMaxJoints;
- firmware/lib/console/src/wiiarm/settings.h: kArmNameSize;
- firmware/lib/servo_out/src/wiiarm/output_kinds.h: kOutputKindCount (the rows of the output table);
- firmware/lib/teleop/src/wiiarm/teleop_config.h: kMinInputTimeoutMs;

and `wiiarm gen --check` (and a test) fail when the module is stale. The
parser reads only these simple forms and fails loudly on anything else, so a
change it cannot follow is noticed rather than guessed at."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

MODULE_NAME = "param_bounds.py"
SOURCES = (
    "firmware/lib/console/src/wiiarm/param_defs.h",
    "firmware/lib/console/src/wiiarm/param_defs.cpp",
    "firmware/lib/solver/src/wiiarm/joint_types.h",
    "firmware/lib/console/src/wiiarm/settings.h",
    "firmware/lib/servo_out/src/wiiarm/output_kinds.h",
    "firmware/lib/teleop/src/wiiarm/teleop_config.h",
)
# name in C++ -> name in Python
CONSTANTS = {
    "kRevoluteBound": "REVOLUTE_BOUND",
    "kPrismaticBound": "PRISMATIC_BOUND",
    "kRevoluteSpeedMax": "REVOLUTE_SPEED_MAX",
    "kPrismaticSpeedMax": "PRISMATIC_SPEED_MAX",
    "kRawMax": "RAW_MAX",
    "kTiltRampMin": "TILT_RAMP_MIN",
    "kMaxJoints": "MAX_JOINTS",
    "kArmNameSize": "ARM_NAME_SIZE",
}

_CONSTEXPR = re.compile(
    r"^\s*constexpr\s+(float|double|int|size_t|u?int(?:8|16|32|64)_t)\s+(k\w+)\s*=\s*([^;]+);", re.M)
_ROW = re.compile(
    r'\{\s*"(?P<name>[a-z_.0-9]+)"\s*,\s*S::(?P<scope>k\w+)\s*,\s*T::(?P<type>k\w+)\s*,'
    r'\s*D::(?P<dim>k\w+)\s*,\s*(?P<unit>nullptr|"[^"]*")\s*,\s*(?P<lo>[^,]+?)\s*,'
    r'\s*(?P<hi>[^,]+?)\s*,\s*(?P<open>true|false)\s*,')
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?[fFuU]?$")
_TYPES = {"kFloat": "float", "kInt": "int", "kBool": "bool", "kEnum": "enum"}


class BoundsSourceError(RuntimeError):
    """The firmware sources no longer read as this parser expects."""


def _f32(text: str) -> float:
    return float(np.float32(float(text)))


def _value(expr: str, known: dict, is_float: bool, where: str) -> float:
    """A literal (10.f, 254, 6.2831855f), a known constant, `float(NAME)`, or `NAME - 1`."""
    expr = expr.strip()
    m = re.fullmatch(r"float\(\s*(k\w+)\s*\)", expr)
    if m:
        return _f32(str(_value(m.group(1), known, True, where)))
    m = re.fullmatch(r"(k\w+)\s*([-+])\s*(\d+)", expr)
    if m:
        base = _value(m.group(1), known, is_float, where)
        return base - int(m.group(3)) if m.group(2) == "-" else base + int(m.group(3))
    if expr in known:
        return known[expr]
    if _NUMBER.match(expr):
        literal = expr.rstrip("fFuU")
        return _f32(literal) if is_float or expr[-1] in "fF" else int(literal)
    raise BoundsSourceError(f"{where}: cannot read the value {expr!r}")


def parse(root: Path) -> dict:
    """{"constants": {NAME: value}, "params": {name: (scope, type, unit, lo, hi, lo_open)}}
    from the firmware sources under the checkout `root`."""
    root = Path(root)
    known: dict[str, float] = {}
    texts = {}
    for rel in SOURCES:
        path = root / rel
        try:
            texts[rel] = path.read_text(encoding="utf-8")
        except OSError as err:
            raise BoundsSourceError(f"cannot read {path}: {err.strerror or err}") from err
    for rel in SOURCES:
        for kind, name, expr in _CONSTEXPR.findall(texts[rel]):
            try:
                known[name] = _value(expr, known, kind in ("float", "double"), rel)
            except BoundsSourceError:
                continue  # a constant the bounds do not use (an expression we do not read)
    missing = [c for c in CONSTANTS if c not in known]
    if missing:
        raise BoundsSourceError(f"constants not found in {', '.join(SOURCES)}: {', '.join(missing)}")

    rows = {}
    table = texts[SOURCES[1]]
    for m in _ROW.finditer(table):
        where = f"{SOURCES[1]} ({m['name']})"
        lo = _value(m["lo"], known, True, where)
        hi = _value(m["hi"], known, True, where)
        unit = None if m["unit"] == "nullptr" else m["unit"][1:-1]
        if m["type"] not in _TYPES:
            raise BoundsSourceError(f"{where}: unknown type {m['type']}")
        rows[m["name"]] = (m["scope"], _TYPES[m["type"]], m["dim"], unit, float(lo), float(hi),
                           m["open"] == "true")
    starts = len(re.findall(r'^\s*\{"', table, re.M))  # every row starts a line with {"name"
    if len(rows) < 10 or starts != len(rows):
        raise BoundsSourceError(f"{SOURCES[1]}: read {len(rows)} parameter rows of {starts}: "
                                "the table's layout changed (update wiiarm/gen_bounds.py)")
    return {"constants": {CONSTANTS[c]: known[c] for c in CONSTANTS}, "params": rows}


def render(root: Path) -> str:
    facts = parse(root)
    lines = [
        f"# GENERATED by `wiiarm gen` from {', '.join(SOURCES)} \u2014 do not edit.",
        '"""The firmware\'s parameter bounds (see wiiarm/gen_bounds.py). Floats are',
        "the float32 values the firmware holds, written as Python floats. PARAMS:",
        "name -> (scope, type, dim, unit, lo, hi, lo_exclusive); for the per-joint",
        "rows (scope kJoint/kJointLimit) name is the suffix after j<i>., and",
        'dim other than kFixed means the range comes from the joint (see param_defs.cpp)."""',
        "",
    ]
    for name, value in facts["constants"].items():
        lines.append(f"{name} = {repr(value)}")
    lines += ["", "PARAMS = {"]
    for name, row in facts["params"].items():
        lines.append(f"    {name!r}: ({', '.join(repr(v) for v in row)}),")
    lines += ["}", ""]
    return "\n".join(lines)
