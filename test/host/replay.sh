#!/bin/sh
# A simulator recording replayed as if from real hardware: vpms-sim --lcm into
# a log file without truth, its configuration written out (vpms-sim
# --write-config), vpms-bench --replay LOG --config FILE aligns both IMUs from
# the first 2 s of the data (src/align.c) and runs without any simulator. Its
# output errors (against the truth of a second, identical recording) must be
# within 2x of the simulator's own run (vpms-bench --replay --seed --check:
# bit for bit the offline simulator); plot_lcm.py draws the truth-free figures.
#   sh test/host/replay.sh BUILD
set -u
B=${1:-build}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
PY=$B/venv/bin/python
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
ok() { echo "replay: PASS $*"; pass=$((pass + 1)); }
ko() { echo "replay: FAIL $*"; fail=$((fail + 1)); }
SEED=3; DUR=60
"$B/vpms-sim" --lcm "file://$tmp/rec.lcm?mode=w" --speed 0 --duration $DUR --seed $SEED --quiet --no-truth \
    > "$tmp/sim.out" 2>&1 && ok "recorded $DUR s without truth" || ko "vpms-sim --lcm file (no truth)"
"$B/vpms-sim" --lcm "file://$tmp/truth.lcm?mode=w" --speed 0 --duration $DUR --seed $SEED --quiet \
    > /dev/null 2>&1 || ko "vpms-sim --lcm file (truth)"
"$B/vpms-sim" --write-config "$tmp/cfg.ini" --seed $SEED && "$B/vpms-config" --check "$tmp/cfg.ini" > /dev/null \
    && ok "configuration written out and valid" || ko "--write-config"
if "$B/vpms-bench" --replay "$tmp/truth.lcm" --seed $SEED --duration $DUR --check --output-every 10 \
        --csv "$tmp/ref.csv" > "$tmp/ref.out" 2>&1 && grep -q "^check: all" "$tmp/ref.out"; then
    ok "reference: the simulator's own run ($(grep '^check:' "$tmp/ref.out"))"
else
    ko "reference run: $(tail -n 3 "$tmp/ref.out")"
fi
if "$B/vpms-bench" --replay "$tmp/rec.lcm" --config "$tmp/cfg.ini" --duration $DUR --output-every 10 \
        --csv "$tmp/rep.csv" --out-log "$tmp/out.lcm" > "$tmp/rep.out" 2>&1; then
    ok "replay with --config, aligned from the data"
    grep 'aligned from' "$tmp/rep.out" | sed 's/^/replay:   /'
else
    ko "replay (rc $?): $(tail -n 3 "$tmp/rep.out")"
fi
if [ -x "$PY" ] && [ -f "$B/lcm/py/vpms/__init__.py" ]; then
    "$PY" "$ROOT/test/host/replay_compare.py" "$tmp/truth.lcm" "$B/lcm/py" 50 "$tmp/ref.csv" "$tmp/rep.csv" 2 \
        > "$tmp/cmp.txt" 2>&1 && ok "every RMS error within 2x of the simulator's own run (last 50 s)" \
        || ko "RMS errors beyond 2x"
    sed 's/^/replay:   /' "$tmp/cmp.txt"
    if "$PY" "$ROOT/tools/plot_lcm.py" "$tmp/out.lcm" --out "$tmp/plots" --types "$B/lcm/py" > "$tmp/plot.out" 2>&1 \
            && [ -s "$tmp/plots/outputs.png" ] && [ -s "$tmp/plots/health.png" ] && [ -s "$tmp/plots/psd.png" ]; then
        ok "plot_lcm.py without truth: outputs, health, PSD ($(grep -o 'PSD peaks.*' "$tmp/plot.out"))"
    else
        ko "plot_lcm.py without truth: $(tail -n 2 "$tmp/plot.out")"
    fi
else
    echo "replay: SKIP comparison and plots: $PY or $B/lcm/py missing (make venv lcm-py)"
    echo "replay: $pass passed, $fail failed, 1 skipped"
    exit 0
fi
# a configuration the data cannot be aligned with: a log with no IMU2
out=$("$B/vpms-bench" --replay "$tmp/out.lcm" --config "$tmp/cfg.ini" 2>&1); rc=$?
[ "$rc" -eq 1 ] && printf '%s' "$out" | grep -q "alignment needs IMU1, IMU2, DS and NS" \
    && ok "a log without sensors: alignment refused" || ko "log without sensors (rc $rc): $out"
echo "replay: $pass passed, $fail failed"
