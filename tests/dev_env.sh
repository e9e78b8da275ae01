# Where the development set-up lives, in one place. Sourced (not run) by
# tests/setup.sh, which makes it, and by tests/run_all.sh and .ci/run, which
# use it; the working directory is the checkout's root.
#
#   WIIARM_VENV     the virtual environment of the Python side (default .venv
#                   in the checkout; an absolute path, or one relative to it)
#   WIIARM_WHEEL    the directory of the wheel tests/setup.sh builds and
#                   installs (build/wheel: the in-place build adopts it, CI
#                   installs it again in a fresh venv)

WIIARM_VENV="${WIIARM_VENV:-.venv}"
case "$WIIARM_VENV" in /*) ;; *) WIIARM_VENV="$PWD/$WIIARM_VENV" ;; esac
WIIARM_WHEEL="$PWD/build/wheel"

# Puts the venv's programs (python3, pip, pio, wiiarm, wiiarm-twin) first on
# PATH when it exists and no other venv is active: the tests spawn them by
# name. Returns 1 (PATH unchanged) otherwise.
wiiarm_use_venv() {
  if [ -n "${VIRTUAL_ENV:-}" ] && [ "$VIRTUAL_ENV" != "$WIIARM_VENV" ]; then
    return 1
  fi
  [ -x "$WIIARM_VENV/bin/python3" ] || return 1
  case "$PATH" in "$WIIARM_VENV/bin:"*) ;; *) PATH="$WIIARM_VENV/bin:$PATH" ;; esac
  export PATH
}
