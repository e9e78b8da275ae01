#!/usr/bin/env bash
# The one test command of the README: C++ suites on the host, then the host
# tools' pytest suite (which also drives the native twin end to end) on this
# checkout's code: host/ first on the path, and the native core (the Python
# extension and the twin/kin programs) built in place for it, incrementally.
# In the venv tests/setup.sh made, when there is one and no other is active.
set -euo pipefail
cd "$(dirname "$0")/.."
. tests/dev_env.sh
if wiiarm_use_venv; then echo "run_all: the venv $WIIARM_VENV"; fi
export PYTHONPATH="$PWD/host${PYTHONPATH:+:$PYTHONPATH}"
pio test -e native
python3 -m wiiarm.native build
python3 -m pytest -q tests/host
