#!/bin/sh
# Python virtual environment for tools/plot_lcm.py (plots read straight from
# LCM logs): Debian's /usr/bin/python3 -m venv, then exactly the pins of
# tools/requirements-plot.txt from PyPI (binary wheels only, --no-deps, then
# `pip check`: the file is the whole closure).
#
#   sh tools/venv.sh [DIR]          default DIR: ${BUILD:-build}/venv
#   sh tools/venv.sh --check [DIR]  exit 0 iff DIR is up to date (changes nothing)
#
# Called at the end of tools/deps.sh (make deps / check / demo) and by
# `make venv`. Idempotent: DIR/.vpms-pins records the interpreter version and
# the requirements it was built from; when they match, nothing is done. Any
# mismatch rebuilds DIR from scratch.
# Never fails its caller: when the venv cannot be made (python3-venv missing,
# PyPI unreachable) it says what is missing and exits 0, and the plot test
# (test/lcm/plot_lcm.sh) skips loudly. The pip log is kept in DIR.log.
set -u
CHECK=0
[ "${1:-}" = --check ] && { CHECK=1; shift; }
ROOT=$(cd "$(dirname "$0")/.." && pwd)
REQ=$ROOT/tools/requirements-plot.txt
PY=/usr/bin/python3
VENV=${1:-${BUILD:-build}/venv}
STAMP=$VENV/.vpms-pins
LOG=$VENV.log

warn() { echo "venv: WARNING: $*" >&2; }

if [ ! -x "$PY" ]; then
    [ $CHECK -eq 1 ] && exit 1
    warn "$PY not found (Debian package python3); no plotting venv, tools/plot_lcm.py unavailable"
    exit 0
fi
want=$(printf 'python %s\n' "$("$PY" -c 'import sys; print(sys.version.split()[0])')"; cat "$REQ")
up_to_date() { [ -x "$VENV/bin/python" ] && [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ]; }
up_to_date && exit 0
[ $CHECK -eq 1 ] && exit 1

mkdir -p "$(dirname "$VENV")" || { warn "cannot create $(dirname "$VENV")"; exit 0; }
# Two builds sharing DIR (parallel make check) must not install into it at once.
if command -v flock >/dev/null 2>&1; then
    exec 9>"$VENV.lock"
    flock 9
    up_to_date && exit 0
fi

echo "venv: creating $VENV from tools/requirements-plot.txt (log: $LOG)"
rm -rf "$VENV"
if ! "$PY" -m venv "$VENV" > "$LOG" 2>&1; then
    warn "'$PY -m venv' failed: Debian package python3-venv missing? (as root: apt-get install -y python3-venv)"
    sed 's/^/venv:   /' "$LOG" | tail -n 3 >&2
    rm -rf "$VENV"
    exit 0
fi
if ! "$VENV/bin/python" -m pip install --disable-pip-version-check --no-input \
        --timeout 20 --retries 2 --only-binary=:all: --no-deps -r "$REQ" >> "$LOG" 2>&1; then
    warn "could not install the pinned packages of tools/requirements-plot.txt from PyPI (offline or unreachable?); tools/plot_lcm.py unavailable, its test will skip. Last lines of $LOG:"
    tail -n 4 "$LOG" | sed 's/^/venv:   /' >&2
    rm -rf "$VENV"
    exit 0
fi
if ! "$VENV/bin/python" -m pip check >> "$LOG" 2>&1; then
    warn "pip check failed: tools/requirements-plot.txt is not a consistent closure (see $LOG)"
    tail -n 4 "$LOG" | sed 's/^/venv:   /' >&2
    exit 0
fi
if ! "$VENV/bin/python" -c 'import lcm, numpy, matplotlib, allantools, scipy.optimize; lcm.EventLog' >> "$LOG" 2>&1; then
    warn "the installed packages do not import (see $LOG)"
    exit 0
fi
printf '%s\n' "$want" > "$STAMP"
echo "venv: $VENV ready: $(grep -E '^(lcm|numpy|matplotlib)==' "$REQ" | tr '\n' ' ')"
