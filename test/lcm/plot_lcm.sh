#!/bin/sh
# tools/plot_lcm.py on a real lcm-logger recording (issue 6).
# Usage: plot_lcm.sh BUILD_DIR   (make check runs it)
#
#  1. In a private network namespace: lcm-logger records vpms-bench's outputs
#     and health and vpms-sim --lcm's truth for a 3 s paper run at 1x.
#  2. plot_lcm.py LOG --csv: outputs/errors/estimates.csv agree with
#     vpms-log2csv's for the same log: same header, same rows, every number
#     within one unit of its 9th significant digit (%.9g); message counts
#     equal (the port's default channel names were found).
#  3. Figs. 2-5: five PNGs of 990x880 px, not blank (> 20 kB each), and
#     byte-identical to tools/plot_sim.py's from vpms-log2csv's CSVs (same
#     interpreter): the same figures, drawn from the same numbers.
#  4. A wrong channel prefix finds nothing and fails with a message.
# SKIPs loudly when the venv (tools/venv.sh) or a namespace cannot be had.
set -u
B=${1:-build}
B=$(cd "$B" && pwd)
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
VENV=${VPMS_VENV:-$B/venv}
PY=$VENV/bin/python
DUR=3
SEED=3
pass=0; fail=0
ok()   { pass=$((pass + 1)); echo "[  PASS  ] $1"; }
bad()  { fail=$((fail + 1)); echo "[  FAIL  ] $1"; }
skip() { echo "plot_lcm: SKIPPED: $1"; echo "plot_lcm: 0 passed, 0 failed, 1 skipped"; exit 0; }

for p in vpms-bench vpms-log2csv vpms-sim lcm/py/vpms/__init__.py; do
    [ -e "$B/$p" ] || { echo "plot_lcm: $B/$p missing (make lcm-tests)"; echo "plot_lcm: 0 passed, 1 failed"; exit 1; }
done
command -v lcm-logger >/dev/null || { echo "plot_lcm: lcm-logger missing (make deps)"; echo "plot_lcm: 0 passed, 1 failed"; exit 1; }
if ! sh "$ROOT/tools/venv.sh" --check "$VENV"; then
    skip "no venv matching tools/requirements-plot.txt in $VENV (tools/venv.sh could not make it: PyPI unreachable? see $VENV.log; run make venv)"
fi
if unshare -rn true 2>/dev/null; then NS="unshare -rn"
elif unshare -n true 2>/dev/null; then NS="unshare -n"
else skip "cannot create a private network namespace (unshare -rn / -n)"
fi

W=$(mktemp -d /tmp/vpms-plot-lcm.XXXXXX)
[ -n "${KEEP:-}" ] || trap 'rm -rf "$W"' EXIT

cat > "$W/inner.sh" <<INNER
set -u
ip link set lo up || exit 90
ip route add 224.0.0.0/4 dev lo || exit 91
URL='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
lcm-logger -q -f --flush-interval=60000 --lcm-url="\$URL" "$W/run.lcmlog" &
LOGGER=\$!
"$B/vpms-bench" --lcm-url "\$URL" --duration $DUR --seed $SEED --quiet > "$W/bench.out" 2>&1 &
BENCH=\$!
sleep 0.3
"$B/vpms-sim" --lcm "\$URL" --speed 1 --duration $DUR --seed $SEED --quiet > "$W/stream.out" 2>&1
wait \$BENCH
echo \$? > "$W/bench.rc"
sleep 0.2
kill -INT \$LOGGER
wait \$LOGGER
exit 0
INNER
$NS sh "$W/inner.sh"
rc=$?
[ $rc -eq 90 ] || [ $rc -eq 91 ] && skip "no loopback multicast route in the namespace (rc $rc)"
if [ "$(cat "$W/bench.rc" 2>/dev/null)" != 0 ] || [ ! -s "$W/run.lcmlog" ]; then
    bad "recording failed (bench rc $(cat "$W/bench.rc" 2>/dev/null)): $(cat "$W/bench.out" "$W/stream.out")"
    echo "plot_lcm: $pass passed, $fail failed"; exit 1
fi

"$B/vpms-log2csv" "$W/run.lcmlog" --out "$W/c" > "$W/l2c.out" 2>&1 || bad "vpms-log2csv failed: $(cat "$W/l2c.out")"
# plot_sim.py on vpms-log2csv's CSVs (the reference figures), beside plot_lcm.py
"$PY" "$ROOT/tools/plot_sim.py" "$W/c" > "$W/plot_sim.out" 2>&1 &
PSIM=$!
t0=$(date +%s.%N)
"$PY" "$ROOT/tools/plot_lcm.py" "$W/run.lcmlog" --types "$B/lcm/py" --out "$W/fig" --csv "$W/p" \
    > "$W/plot.out" 2>&1
prc=$?
t1=$(date +%s.%N)
cat "$W/plot.out"
[ $prc -eq 0 ] || bad "plot_lcm.py exited $prc"

# 2. CSV agreement and message counts
"$PY" - "$W/c" "$W/p" > "$W/cmp.out" 2>&1 <<'PYCMP'
import math, sys
a_dir, b_dir = sys.argv[1], sys.argv[2]
bad = 0
for name in ("outputs", "errors", "estimates"):
    a = open("%s/%s.csv" % (a_dir, name)).read().splitlines()
    b = open("%s/%s.csv" % (b_dir, name)).read().splitlines()
    if a[0] != b[0] or len(a) != len(b) or len(a) < 2:
        print("%s.csv: header or row count differ (%d vs %d lines)" % (name, len(a), len(b))); bad += 1
        continue
    worst = 0.0
    for la, lb in zip(a[1:], b[1:]):
        fa, fb = la.split(","), lb.split(",")
        if len(fa) != len(fb):
            print("%s.csv: field count differs: %s" % (name, la)); bad += 1; break
        for x, y in zip(fa, fb):
            x, y = float(x), float(y)
            if math.isnan(x) and math.isnan(y):
                continue
            m = max(abs(x), abs(y))
            if m == 0.0:
                continue
            # in units of the 9th significant digit (%.9g): nearby doubles
            # may round one unit apart, no more
            worst = max(worst, abs(x - y) / 10.0 ** (math.floor(math.log10(m)) - 8))
    if worst > 1.0 + 1e-6:
        print("%s.csv: numbers differ, worst by %.3g units of the 9th digit" % (name, worst)); bad += 1
    else:
        print("%s.csv %d rows x %d cols, worst difference %.3g units of the 9th digit%s"
              % (name, len(a) - 1, len(a[0].split(",")), worst,
                 ", byte-identical" if a == b else ""))
sys.exit(1 if bad else 0)
PYCMP
crc=$?
sed 's/^/  /' "$W/cmp.out"
[ $crc -eq 0 ] && ok "plot_lcm.py --csv agrees with vpms-log2csv: $(tr '\n' ';' < "$W/cmp.out")" \
    || bad "plot_lcm.py --csv disagrees with vpms-log2csv"
cnt_l2c=$(sed -n 's/^vpms-log2csv: \([0-9]*\) outputs, \([0-9]*\) health, \([0-9]*\) truth messages (\([0-9]*\) undecodable).*/\1 \2 \3 \4/p' "$W/l2c.out")
cnt_py=$(sed -n 's/^plot_lcm: \([0-9]*\) outputs, \([0-9]*\) health, \([0-9]*\) truth messages (\([0-9]*\) undecodable).*/\1 \2 \3 \4/p' "$W/plot.out")
if [ -n "$cnt_py" ] && [ "$cnt_py" = "$cnt_l2c" ] && [ "${cnt_py%% *}" -gt 2000 ]; then
    ok "same messages decoded on the default channels (outputs health truth bad: $cnt_py)"
else
    bad "message counts differ: plot_lcm '$cnt_py' vs vpms-log2csv '$cnt_l2c'"
fi

# 3. the figures
figs="fig2_displacement fig2b_dyn_displacement fig3_velocity fig4_acc_bias fig5_gyro_bias"
wait $PSIM || bad "plot_sim.py on vpms-log2csv's CSVs failed: $(cat "$W/plot_sim.out")"
shape=""; same=0; sizes=""
for f in $figs; do
    p=$W/fig/$f.png
    # PNG signature, then IHDR width and height (big-endian) at bytes 16..23
    sig=$(od -An -tx1 -N8 "$p" 2>/dev/null | tr -d ' \n')
    wh=$(od -An -tu1 -j16 -N8 "$p" 2>/dev/null | awk '{print ($1*16777216+$2*65536+$3*256+$4) "x" ($5*16777216+$6*65536+$7*256+$8)}')
    sz=$(wc -c < "$p" 2>/dev/null || echo 0)
    sizes="$sizes $f=$((sz / 1024))kB"
    { [ "$sig" = 89504e470d0a1a0a ] && [ "$wh" = 990x880 ] && [ "$sz" -gt 20000 ]; } || shape="$shape $f($sig $wh $sz B)"
    cmp -s "$p" "$W/c/$f.png" && same=$((same + 1))
done
[ -z "$shape" ] && ok "five PNGs, 990x880 px, not blank:$sizes" || bad "figures missing or trivial:$shape"
[ $same -eq 5 ] && ok "the five figures are byte-identical to plot_sim.py's from vpms-log2csv's CSVs" \
    || bad "only $same of 5 figures equal plot_sim.py's from vpms-log2csv's CSVs"

# 4. a prefix with no messages: a clear failure, not empty figures
if "$PY" "$ROOT/tools/plot_lcm.py" "$W/run.lcmlog" --types "$B/lcm/py" --prefix NOPE_ --out "$W/none" \
        > "$W/none.out" 2>&1; then
    bad "plot_lcm.py --prefix NOPE_ succeeded on a log without such channels"
elif grep -q "0 outputs, 0 health, 0 truth" "$W/none.out" && grep -q "need outputs (NOPE_OUTPUT)" "$W/none.out" \
        && [ ! -e "$W/none/fig2_displacement.png" ]; then
    ok "--prefix NOPE_: no messages, exits non-zero naming the channels, draws nothing"
else
    bad "--prefix NOPE_: unexpected output: $(cat "$W/none.out")"
fi
echo "plot_lcm.py took $(awk "BEGIN { printf \"%.2f\", $t1 - $t0 }") s (decode, CSVs, five figures)"
echo "plot_lcm: $pass passed, $fail failed"
[ $fail -eq 0 ]
