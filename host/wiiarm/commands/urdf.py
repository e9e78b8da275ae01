"""`wiiarm urdf --arm NAME [-o FILE]`: a URDF generated from the arm file,
with joint limits, simple link geometry and the tool frame, for RViz,
Foxglove, MeshCat or any URDF library."""

import sys
from pathlib import Path

from wiiarm.cli import UserError


def _write_atomically(path: Path, text: str) -> None:
    """All or nothing: a full disk or a kill mid-write never leaves half a
    file; a device or a FIFO (/dev/null, /dev/full) is written in place, not
    replaced by a rename (safe_write)."""
    from wiiarm.safe_write import replace_atomically
    with replace_atomically(path) as out:
        out.write(text)


def _run(args):
    from wiiarm.armfile import ArmFileError, load_arm
    from wiiarm.paths import ARMS_DIR
    from wiiarm.urdf import to_urdf

    path = ARMS_DIR / f"{args.arm}.toml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in ARMS_DIR.glob("*.toml")))
        raise UserError(f"--arm {args.arm}: no such arm (known: {known})")
    try:
        text = to_urdf(load_arm(path))
    except ArmFileError:
        raise
    if args.output in (None, "-"):
        sys.stdout.write(text)
    else:
        out = Path(args.output)
        if out.is_dir():
            raise UserError(f"-o {out}: is a directory")
        _write_atomically(out, text)
        print(f"wrote {out}", file=sys.stderr)
    return 0


def register(sub):
    p = sub.add_parser("urdf", help="write a URDF of an arm (from its arm file)", description=__doc__)
    p.add_argument("--arm", required=True, help="arm file name (lynx6, kesla2024, workpartner)")
    p.add_argument("-o", "--output", metavar="FILE", help="output file (default: stdout)")
    p.set_defaults(func=_run)
