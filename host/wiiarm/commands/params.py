"""`wiiarm params`, `get`, `set`: the device's parameter table (PROTOCOL.md
section 8). The table comes from the device every time; nothing here is
hard-coded."""

import fnmatch
import json

from wiiarm.cli import UserError
from wiiarm.device import port_options, open_device
from wiiarm.paramtable import ParamTable, ParamValueError
from wiiarm.paramtable import format_value as exact_value


def _num(v):
    if isinstance(v, float):
        return f"{v:.8g}"
    return str(v)


def format_range(e) -> str:
    if e["type"] == "bool":
        return "true/false"
    if e["type"] == "enum":
        return "|".join(e.get("values", []))
    lo = "(" if e.get("min_exclusive") else "["
    return f"{lo}{_num(e['min'])}, {_num(e['max'])}]"


def format_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return _num(v)


def select(entries, patterns):
    if not patterns:
        return entries
    out = [e for e in entries if any(fnmatch.fnmatchcase(e["name"], p) or e["name"] == p
                                     for p in patterns)]
    if not out:
        raise UserError(f"no parameter matches {' '.join(patterns)} (try `wiiarm params`)")
    return out


def table(entries, with_description=True) -> str:
    """The parameter table as aligned text: name, type, unit, min, max,
    value, description (changed values are marked with *)."""
    rows = [("name", "type", "unit", "min", "max", "value", "description")]
    for e in entries:
        if e["type"] in ("bool", "enum"):
            lo = hi = ""
            if e["type"] == "enum":
                lo = "|".join(e.get("values", []))
        else:
            lo = ("> " if e.get("min_exclusive") else "") + _num(e["min"])
            hi = _num(e["max"])
        value = format_value(e["value"]) + ("*" if e.get("value") != e.get("default") else "")
        rows.append((e["name"], e["type"], e.get("unit", ""), lo, hi, value,
                     e.get("description", "") if with_description else ""))
    widths = [max(len(r[i]) for r in rows) for i in range(6)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r[:6], widths)) + "  " + r[6] for r in rows]
    return "\n".join(line.rstrip() for line in lines)


def _params(args):
    with open_device(args) as dev:
        reply = dev.params()
    entries = select(reply["params"], args.pattern)
    if args.json:
        out = dict(reply, params=entries, count=len(entries)) if args.pattern else reply
        print(json.dumps(out, indent=None if args.compact else 1))
        return 0
    print(f"# arm {reply['arm']}, {reply['count']} parameters; * = differs from the arm-file default")
    print(table(entries, with_description=not args.brief))
    return 0


def _get(args):
    with open_device(args) as dev:
        for name in args.names:
            print(f"{name} {dev.get(name)}")
    return 0


def _set(args):
    if len(args.pairs) % 2:
        raise UserError("set takes NAME VALUE pairs: set ik.lambda 0.1 [NAME VALUE ...]")
    pairs = list(zip(args.pairs[::2], args.pairs[1::2]))
    with open_device(args) as dev:
        before = {}
        if len(pairs) > 1:
            # All or nothing: every pair is checked against the device's own
            # table first; a pair the device still refuses (a rule between
            # parameters) puts back the ones already set.
            entries = dev.param_entries(True)
            table = ParamTable(entries, "the device's parameter table")
            problems = []
            for name, value in pairs:
                try:
                    table.parse(name, value)
                except ParamValueError as err:
                    problems.append(str(err))
            if problems:
                raise UserError(f"{len(problems)} of {len(pairs)} values refused, nothing set:\n  "
                                + "\n  ".join(problems))
            before = {e["name"]: e["value"] for e in entries}
        done = []
        for name, value in pairs:
            try:
                stored = dev.set(name, value)
            except UserError as err:
                if done:
                    _put_back(dev, done, before, err)
                raise
            print(f"{name} {stored}")
            done.append(name)
        if args.save:
            print(f"saved ({dev.save()} bytes)")
        else:
            print("(not saved: `wiiarm save` keeps it across restarts)")
    return 0


def _put_back(dev, done, before, cause):
    """Undo the sets before `cause`, newest first; says so in its message."""
    failed = None
    for name in reversed(done):
        try:
            dev.set(name, exact_value(before[name]))
        except UserError as err:
            failed = f"{name}: {err}"
            break
    if failed:
        cause.args = (f"{cause}; putting back {', '.join(done)} failed ({failed})",)
    else:
        cause.args = (f"{cause}; {', '.join(done)} put back: nothing changed",)


def register(sub):
    common = port_options()
    p = sub.add_parser("params", parents=[common], help="list the device's parameters",
                       description="The parameter table: name, type, unit, min, max, value, description.")
    p.add_argument("pattern", nargs="*", help="only names matching these globs, e.g. 'j0.*' 'ik.*'")
    p.add_argument("--json", action="store_true", help="print the device's JSON reply")
    p.add_argument("--compact", action="store_true", help="with --json: on one line")
    p.add_argument("--brief", action="store_true", help="no descriptions")
    p.set_defaults(func=_params)

    p = sub.add_parser("get", parents=[common], help="read parameters",
                       description="Prints `NAME VALUE` per parameter, the value as the device stores it.")
    p.add_argument("names", nargs="+", metavar="NAME")
    p.set_defaults(func=_get)

    p = sub.add_parser("set", parents=[common], help="change parameters (not saved)",
                       description="Sets NAME VALUE pairs in order"
                                   "; several pairs are checked against the device's table first "
                                   "and set all or nothing. Not saved unless --save.")
    p.add_argument("pairs", nargs="+", metavar="NAME VALUE")
    p.add_argument("--save", action="store_true", help="save the settings afterwards")
    p.set_defaults(func=_set)
