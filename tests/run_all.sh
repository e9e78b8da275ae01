#!/usr/bin/env bash
# The one test command of the README: C++ suites on the host, then the host
# tools' pytest suite (which also drives the native twin end to end) on this
# checkout's code: host/ first on the path, and the native core (the Python
# extension and the twin/kin programs) built in place for it, incrementally.
set -euo pipefail
cd "$(dirname "$0")/.."
export PYTHONPATH="$PWD/host${PYTHONPATH:+:$PYTHONPATH}"
pio test -e native
python3 -m wiiarm.native build
python3 -m pytest -q tests/host
