"""WiiArm host tools: arm headers, the compiled solver, device tuning, recording, replay.

Each subcommand lives in wiiarm/commands/<name>.py and exposes
`register(subparsers)`; the function it sets as `func` gets the parsed
arguments and returns the exit code."""

import argparse
import importlib
import pkgutil
import sys

from wiiarm import __version__, commands


class UserError(Exception):
    """A problem the user can fix (bad file, bad argument): printed without a
    traceback, exit code 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="wiiarm", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"wiiarm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"wiiarm.commands.{info.name}")
        module.register(sub)
    return parser


def _show_warning(args):
    """Warnings (a log cut off mid-line, ...) as one line naming the command,
    not Python's file:line and source."""
    def show(message, category, filename, lineno, file=None, line=None):
        print(f"wiiarm {args.command}: warning: {message}", file=file or sys.stderr)
    return show


def main(argv=None) -> int:
    import warnings
    try:
        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:  # Ctrl-C while the commands load: no traceback
        return 130
    previous = warnings.showwarning
    warnings.showwarning = _show_warning(args)
    try:
        return int(args.func(args) or 0)
    except UserError as err:
        print(f"wiiarm {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    finally:
        warnings.showwarning = previous


if __name__ == "__main__":
    sys.exit(main())
