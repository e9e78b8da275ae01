#!/usr/bin/env bash
# What a new user does, proven on a wheel: install it into a fresh venv (no
# system site packages, no PlatformIO on PATH, no checkout around), then from
# an empty directory run the demo, the solver, and a record + replay against
# the twin program the package ships on a pty.
#
#   bash tests/fresh_venv_install.sh dist/wiiarm-*.whl     (CI: .ci/run)
#   bash tests/fresh_venv_install.sh ./host               (or any pip target)
set -euo pipefail
TARGET="$1"
WORK="$(mktemp -d)"
trap 'kill "${TWIN_PID:-}" 2>/dev/null || true; rm -rf "$WORK"' EXIT
python3 -m venv "$WORK/venv"
"$WORK/venv/bin/python" -m pip install -q "$TARGET"

# Only the venv and the base system: nothing the developer's python has.
export PATH="$WORK/venv/bin:/usr/bin:/bin"
unset PYTHONPATH
if command -v pio >/dev/null || command -v platformio >/dev/null; then
  echo "fresh venv check: PlatformIO is on PATH ($(command -v pio platformio))" >&2
  exit 1
fi
mkdir "$WORK/empty" && cd "$WORK/empty"
python -c 'import sys, wiiarm; assert sys.prefix != sys.base_prefix; print("wiiarm from", wiiarm.__file__)'

wiiarm demo --out demo.png
test -s demo.png
wiiarm fk --arm lynx6 --q 0 0 0 0 0 | tee fk.txt
grep -q "p        \[0.242000, 0.000000, 0.196000\] m" fk.txt

# A recorded log: the shipped twin program on a pty, the recorder on it.
cat > session.wiis <<'EOF'
0.0 paired operator
1.0 connect
1.5 tilt 20 0 over 1.0
3.0 tilt 0 15 over 0.5
600 end
EOF
wiiarm-twin --arm lynx6 --script session.wiis --pty > twin.out &
TWIN_PID=$!
for _ in $(seq 100); do grep -q "^console: " twin.out 2>/dev/null && break; sleep 0.1; done
PORT="$(sed -n 's/^console: //p' twin.out)"
test -n "$PORT"
wiiarm record session.ndjson --port "$PORT" --seconds 4
kill "$TWIN_PID"
wiiarm replay session.ndjson --tolerance 1e-6
ls -A
test -z "$(ls -A | grep -v -e '^demo.png$' -e '^fk.txt$' -e '^session' -e '^twin.out$')"
echo "fresh venv check: ok"
