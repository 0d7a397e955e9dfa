#!/bin/sh
# LCM end to end over real UDP multicast, in a private network namespace
# (issue 6). Usage: e2e_udp.sh BUILD_DIR   (make lcm-check runs it)
#
#  1. vpms-sim --lcm streams a 30 s paper
#     scenario (seed 7) at 10x real time; vpms-bench --check consumes it and
#     compares every tick's output with the offline simulator's, bit for bit.
#  2. every sample sent was received: per-channel counts equal, no gap.
#  3. upstream lcm-logger records a second live run (5 s at 2x); the log
#     replayed twice (file:// speed=0): identical dumps, and equal to the
#     offline run (--check).
#  4. vpms-log2csv of the log: errors.csv and estimates.csv byte-identical to
#     the offline vpms-sim's for the same seed and duration.
# Prints "N passed, N failed"; SKIPs loudly if no namespace can be made.
set -u
B=${1:-build}
B=$(cd "$B" && pwd)
SEED=7
DUR=30
SPEED=10
LDUR=5      # the lcm-logger recording: 5 s at 1x (lcm-logger 1.3.1 keeps
LSPEED=1    # LCM's 30-message queue: at 2x beside the bench it lost some)
pass=0; fail=0
ok()  { pass=$((pass + 1)); echo "[  PASS  ] $1"; }
bad() { fail=$((fail + 1)); echo "[  FAIL  ] $1"; }

for p in vpms-bench vpms-log2csv vpms-sim; do
    [ -x "$B/$p" ] || { echo "e2e_udp: $B/$p missing (make lcm-tests)"; echo "0 passed, 1 failed"; exit 1; }
done
command -v lcm-logger >/dev/null || { echo "e2e_udp: lcm-logger missing (make deps)"; echo "0 passed, 1 failed"; exit 1; }

if unshare -rn true 2>/dev/null; then NS="unshare -rn"
elif unshare -n true 2>/dev/null; then NS="unshare -n"
else
    echo "e2e_udp: SKIPPED: cannot create a private network namespace (unshare -rn / -n)"
    echo "e2e_udp: 0 passed, 0 failed, 1 skipped"
    exit 0
fi

W=$(mktemp -d /tmp/vpms-lcm-e2e.XXXXXX)
[ -n "${KEEP:-}" ] || trap 'rm -rf "$W"' EXIT

cat > "$W/inner.sh" <<INNER
set -u
ip link set lo up || exit 90
ip route add 224.0.0.0/4 dev lo || exit 91
URL='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
"$B/vpms-bench" --lcm-url "\$URL" --duration $DUR --seed $SEED --check \
    --stats "$W/bench.stats" > "$W/bench.out" 2>&1 &
BENCH=\$!
sleep 0.5
"$B/vpms-sim" --lcm "\$URL" --speed $SPEED --duration $DUR --seed $SEED --quiet \
    > "$W/stream.out" 2>&1
echo "stream_rc \$?" >> "$W/stream.out"
wait \$BENCH
echo \$? > "$W/bench.rc"
# phase 2: a recording with upstream lcm-logger, at a pace it keeps up with.
# lcm-logger 1.3.1 keeps LCM's default 30-message subscription queue and now
# and then drops a message under load (upstream, not ours): a recording that
# lost any is made again, at most 3 times, and the attempts are reported.
for attempt in 1 2 3; do
    rm -f "$W/run.lcmlog"
    lcm-logger -q -f --flush-interval=60000 --lcm-url="\$URL" "$W/run.lcmlog" &
    LOGGER=\$!
    "$B/vpms-bench" --lcm-url "\$URL" --duration $LDUR --seed $SEED --quiet > /dev/null 2>&1 &
    BENCH=\$!
    sleep 0.5
    "$B/vpms-sim" --lcm "\$URL" --speed $LSPEED --duration $LDUR --seed $SEED --quiet \
        > "$W/stream2.out" 2>&1
    wait \$BENCH
    sleep 0.3
    kill -INT \$LOGGER
    wait \$LOGGER
    echo \$attempt > "$W/attempts"
    "$B/vpms-log2csv" "$W/run.lcmlog" --out "$W/probe" > "$W/probe.out" 2>&1
    grep -q "^vpms-log2csv: $((LDUR * 1000 + 1)) outputs, $((LDUR * 100 + 1)) health, $((LDUR * 1000 + 1)) truth" \
        "$W/probe.out" && break
done
exit 0
INNER
$NS sh "$W/inner.sh"
rc=$?
if [ $rc -eq 90 ] || [ $rc -eq 91 ]; then
    echo "e2e_udp: SKIPPED: no loopback multicast route in the namespace (rc $rc)"
    echo "e2e_udp: 0 passed, 0 failed, 1 skipped"
    exit 0
fi
cat "$W/bench.out"
get() { sed -n "s/^$1 //p" "$2"; }

[ "$(get stream_rc "$W/stream.out")" = 0 ] && [ "$(get publish_errors "$W/stream.out")" = 0 ] \
    && ok "streamer: ${DUR} s at ${SPEED}x, $(get wall_s "$W/stream.out") s wall, no publish error" \
    || bad "streamer failed: $(cat "$W/stream.out")"
[ "$(cat "$W/bench.rc" 2>/dev/null)" = 0 ] && grep -q "^check: all 30001 ticks equal" "$W/bench.out" \
    && ok "live bench over UDP: all 30001 ticks equal the offline run bit for bit" \
    || bad "live bench outputs differ from the offline run (rc $(cat "$W/bench.rc" 2>/dev/null))"
lost=""
for s in imu1 imu2 ds ns; do
    sent=$(get "sent_$s" "$W/stream.out"); recv=$(get "${s}_received" "$W/bench.stats")
    gaps=$(get "${s}_gaps" "$W/bench.stats")
    { [ -n "$sent" ] && [ "$sent" = "$recv" ] && [ "$gaps" = 0 ]; } || lost="$lost $s:$sent/$recv/gaps=$gaps"
done
[ -z "$lost" ] && ok "every sample sent was received: imu1 $(get sent_imu1 "$W/stream.out"), imu2 $(get sent_imu2 "$W/stream.out"), ds $(get sent_ds "$W/stream.out"), ns $(get sent_ns "$W/stream.out"); 0 gaps" \
    || bad "samples lost (sent/received):$lost"

# replay of the lcm-logger log, twice: identical, and equal to the offline run
r1=0; r2=0
"$B/vpms-bench" --replay "$W/run.lcmlog" --duration $LDUR --seed $SEED --check --dump "$W/d1.bin" \
    --stats "$W/replay1.stats" > "$W/replay1.out" 2>&1 || r1=$?
"$B/vpms-bench" --replay "$W/run.lcmlog" --duration $LDUR --seed $SEED --dump "$W/d2.bin" \
    > "$W/replay2.out" 2>&1 || r2=$?
if [ $r2 -eq 0 ] && [ -s "$W/d1.bin" ] && cmp -s "$W/d1.bin" "$W/d2.bin"; then
    ok "replay of the lcm-logger log twice (file:// speed=0): identical outputs, $(wc -c < "$W/d1.bin") bytes"
else
    bad "replay of the recorded log not repeatable (rc $r1 $r2)"
fi
lost=""
for s in imu1 imu2 ds ns; do
    [ "$(get "${s}_received" "$W/replay1.stats")" = "$(get "sent_$s" "$W/stream2.out")" ] || lost="$lost $s"
done
if [ $r1 -eq 0 ] && [ -z "$lost" ]; then
    ok "the replay equals the offline run bit for bit ($(get ticks "$W/replay1.stats") ticks; log complete, recording attempt $(cat "$W/attempts"))"
else
    bad "replay vs offline: rc $r1, channels short in the log:${lost:- none}"; cat "$W/replay1.out"
fi

# log -> CSV: byte-identical to the simulator's own CSVs
"$B/vpms-log2csv" "$W/run.lcmlog" --out "$W/csv" > "$W/l2c.out" 2>&1
"$B/vpms-sim" --duration $LDUR --seed $SEED --quiet --out "$W/sim" > /dev/null 2>&1
for f in errors estimates; do
    if [ -s "$W/sim/$f.csv" ] && cmp -s "$W/csv/$f.csv" "$W/sim/$f.csv"; then
        ok "vpms-log2csv $f.csv byte-identical to vpms-sim's ($(($(wc -l < "$W/sim/$f.csv") - 1)) rows)"
    else
        bad "vpms-log2csv $f.csv differs from vpms-sim's: $(cat "$W/l2c.out")"
    fi
done
echo "e2e_udp: $pass passed, $fail failed"
[ $fail -eq 0 ]
