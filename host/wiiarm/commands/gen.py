"""`wiiarm gen [--check]`: the C++ arm headers from arms/*.toml."""

import sys
from pathlib import Path

from wiiarm import gen_headers, paths
from wiiarm.armfile import all_arms


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "gen", help="generate the C++ arm headers from the arm files",
        description="Write arm_<name>.h per arm file and all_arms.h, and remove "
                    "headers whose arm file is gone.")
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 and list the stale, missing and extra "
                        "headers if the generated files are not up to date (for CI)")
    p.add_argument("--arms-dir", type=Path, default=paths.ARMS_DIR if paths.CHECKOUT else None,
                   help="directory of arm files (default: %(default)s)")
    p.add_argument("--out-dir", type=Path, default=paths.GENERATED_DIR,
                   help="directory of generated headers (default: %(default)s)")
    p.set_defaults(func=run)


def run(args) -> int:
    installed = args.out_dir is None
    if installed:  # an installed wiiarm: the checkout is the one we are in
        root = paths.require_checkout("wiiarm gen (it writes firmware/lib/arms/src/wiiarm/generated)")
        args.out_dir = paths.generated_dir(root)
        args.arms_dir = args.arms_dir or root / "arms"
    # Every arm file is loaded and rendered before anything is written, so a
    # bad file leaves the previous headers in place.
    files = gen_headers.render(all_arms(args.arms_dir))
    if args.check:
        drift = gen_headers.compare(files, args.out_dir)
        if drift:
            _report(drift, args.out_dir, sys.stderr)
            print("run `wiiarm gen` to update them", file=sys.stderr)
            return 1
        print(f"{args.out_dir}: {len(files)} generated headers up to date")
        return 0
    drift = gen_headers.write(files, args.out_dir)
    if drift:
        _report(drift, args.out_dir, sys.stdout, verbs=("updated", "created", "removed"))
        if installed:
            print("the installed wiiarm still has the old arm data: pip install ./host again")
    else:
        print(f"{args.out_dir}: {len(files)} generated headers already up to date")
    return 0


def _report(drift, out_dir: Path, stream, verbs=("stale", "missing", "extra")) -> None:
    for verb, names in zip(verbs, (drift.stale, drift.missing, drift.extra)):
        for name in names:
            print(f"{verb}: {Path(out_dir) / name}", file=stream)
