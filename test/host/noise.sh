#!/bin/sh
# vpms-noise recovers known noise figures: a seeded static recording (5 h at
# 10 Hz, test/host/gen_static.py: white noise, flicker bias instability, rate
# random walk per axis) -> every figure within 10 %; its config snippet passes
# vpms-config --check; an LCM log of the same samples gives the same figures;
# a wrong file or channel fails.
#   sh test/host/noise.sh BUILD
set -u
B=${1:-build}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
PY=$B/venv/bin/python
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
ok() { echo "noise: PASS $*"; pass=$((pass + 1)); }
ko() { echo "noise: FAIL $*"; fail=$((fail + 1)); }
if ! [ -x "$PY" ] || ! "$PY" -c 'import allantools, scipy, lcm' 2>/dev/null; then
    echo "noise: SKIP: $PY with allantools missing (make venv; offline?)"
    echo "noise: 0 passed, 0 failed, 1 skipped"
    exit 0
fi
"$PY" "$ROOT/test/host/gen_static.py" "$tmp/static.csv" --seed 1 > "$tmp/truth.json" || ko "generator"
if "$B/vpms-noise" "$tmp/static.csv" --out "$tmp/out" --json "$tmp/noise.json" > "$tmp/noise.txt" 2>&1; then
    ok "vpms-noise on a 5 h static recording"
else
    ko "vpms-noise (rc $?): $(tail -n 3 "$tmp/noise.txt")"
fi
"$PY" - "$tmp/truth.json" "$tmp/noise.json" <<'PYEOF' && ok "every figure within 10 %" || ko "figures"
import json, sys
truth = json.load(open(sys.argv[1])); est = json.load(open(sys.argv[2]))
bad = 0
for k, t in sorted(truth.items()):
    e = est[k]
    assert len(e) == 3
    rel = [e[i] / t[i] - 1.0 for i in range(3)]
    flag = any(abs(r) > 0.10 for r in rel)
    bad += flag
    print("noise: %-28s %s%s" % (k, " ".join("%+6.1f%%" % (100 * r) for r in rel), "  > 10 %" if flag else ""))
sys.exit(1 if bad else 0)
PYEOF
[ -s "$tmp/out/allan.png" ] && [ "$(head -c 4 "$tmp/out/allan.png" | od -An -c | tr -d ' ')" = "211PNG" ] \
    && ok "allan.png written" || ko "allan.png"
cat "$tmp/out/noise.ini"
"$B/vpms-config" --check "$tmp/out/noise.ini" > /dev/null && ok "noise.ini is a valid configuration snippet" \
    || ko "noise.ini rejected by vpms-config"
# the LCM reader: a 600 s log of imu_msg_t and the CSV of the same samples
if [ -f "$B/lcm/py/vpms/__init__.py" ]; then
    "$PY" "$ROOT/test/host/gen_static.py" "$tmp/short.csv" --seed 2 --duration 600 \
        --lcm "$tmp/short.lcm" --types "$B/lcm/py" > /dev/null || ko "LCM generator"
    "$B/vpms-noise" "$tmp/short.csv" --out "$tmp/o1" --json "$tmp/c.json" > /dev/null 2>&1 &&
    "$B/vpms-noise" "$tmp/short.lcm" --out "$tmp/o2" --json "$tmp/l.json" > /dev/null 2>&1 &&
    "$PY" - "$tmp/c.json" "$tmp/l.json" <<'PYEOF' && ok "LCM log and CSV of the same samples agree" || ko "LCM vs CSV"
import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
keys = [k for k in a if k.endswith(("sqrthz", "_rad_s", "_mps2"))]
assert keys and b["samples"] == a["samples"] == 6000
for k in keys:
    for x, y in zip(a[k], b[k]):
        assert abs(x - y) <= 1e-5 * abs(x), (k, x, y)
PYEOF
    out=$("$B/vpms-noise" "$tmp/short.lcm" --channel VPMS_IMU2 --out "$tmp/o3" 2>&1); rc=$?
    [ "$rc" -eq 1 ] && printf '%s' "$out" | grep -q "no imu_msg_t on channel VPMS_IMU2" \
        && ok "LCM log without the channel: $out" || ko "LCM wrong channel (rc $rc): $out"
else
    ko "$B/lcm/py missing (make lcm-py)"
fi
out=$("$B/vpms-noise" "$ROOT/README.md" --out "$tmp/o4" 2>&1); rc=$?
[ "$rc" -eq 1 ] && printf '%s' "$out" | grep -q "neither an LCM log nor a CSV" && ok "wrong file: exit 1" \
    || ko "wrong file (rc $rc): $out"
echo "noise: $pass passed, $fail failed"
