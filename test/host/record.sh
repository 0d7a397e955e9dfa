#!/bin/sh
# The README's record -> replay recipe, as written, in a private network
# namespace: vpms-bench listens, vpms-sim --lcm streams 10 s of the paper
# scenario (sensors and truth: 3.1 k messages per simulated second) at --speed
# 1, 10 and 20 over UDP multicast, and vpms-record (deep subscription
# queue) records the bus; lcm-logger records it too, for comparison. vpms-record
# must keep every sensor/truth message and every bench output at every speed;
# lcm-logger's counts are reported (it keeps LCM's 30-message subscription
# queue and drops under bursts). The 10x recording replays bit for bit
# (vpms-bench --replay --check).
#   sh test/host/record.sh BUILD
set -u
B=${1:-build}
B=$(cd "$B" && pwd)
PY=$B/venv/bin/python
SPEEDS=${RECORD_SPEEDS:-1 10 20}
DUR=10
pass=0; fail=0
ok() { echo "record: PASS $*"; pass=$((pass + 1)); }
ko() { echo "record: FAIL $*"; fail=$((fail + 1)); }
if unshare -rn true 2>/dev/null; then NS="unshare -rn"
elif unshare -n true 2>/dev/null; then NS="unshare -n"
else
    echo "record: SKIPPED: cannot create a private network namespace"
    echo "record: 0 passed, 0 failed, 1 skipped"; exit 0
fi
[ -x "$PY" ] || { echo "record: SKIPPED: $PY missing (make venv)"; echo "record: 0 passed, 0 failed, 1 skipped"; exit 0; }
W=$(mktemp -d /tmp/vpms-record.XXXXXX)
[ -n "${KEEP:-}" ] || trap 'rm -rf "$W"' EXIT
cat > "$W/inner.sh" <<INNER
set -u
ip link set lo up || exit 90
ip route add 224.0.0.0/4 dev lo || exit 91
URL='udpm://239.255.76.67:7667?ttl=0'
for S in $SPEEDS; do
    "$B/vpms-record" "$W/rec-\$S.lcm" --lcm-url "\$URL" --idle-s 1 --quiet &
    REC=\$!
    LOGGER=
    if command -v lcm-logger > /dev/null; then
        lcm-logger -q -f --lcm-url="\$URL&recv_buf_size=8388608" "$W/logger-\$S.lcm" &
        LOGGER=\$!
    fi
    "$B/vpms-bench" --lcm-url "\$URL" --duration $DUR --seed 5 --quiet > "$W/bench-\$S.out" 2>&1 &
    BENCH=\$!
    sleep 0.5
    "$B/vpms-sim" --lcm "\$URL" --speed \$S --duration $DUR --seed 5 --quiet > "$W/sim-\$S.out" 2>&1
    wait \$BENCH
    echo \$? > "$W/bench-\$S.rc"
    wait \$REC
    echo \$? > "$W/rec-\$S.rc"
    if [ -n "\$LOGGER" ]; then sleep 0.3; kill -INT \$LOGGER; wait \$LOGGER; fi
done
exit 0
INNER
$NS sh "$W/inner.sh"; rc=$?
if [ $rc -eq 90 ] || [ $rc -eq 91 ]; then
    echo "record: SKIPPED: no loopback multicast route in the namespace"; echo "record: 0 passed, 0 failed, 1 skipped"; exit 0
fi
count() { # log -> "sensor+truth messages" "bench outputs" (LCM's own LCM_SELF_TEST left out)
    [ -f "$1" ] || { echo "0 0"; return; }
    "$PY" -c 'import sys, lcm
n = [0, 0]
for e in lcm.EventLog(sys.argv[1], "r"):
    if e.channel in ("VPMS_IMU1", "VPMS_IMU2", "VPMS_DS", "VPMS_NS", "VPMS_TRUTH"): n[0] += 1
    elif e.channel == "VPMS_OUTPUT": n[1] += 1
print(n[0], n[1])' "$1" 2>/dev/null || echo "0 0"
}
for S in $SPEEDS; do
    sent=$(awk '/^sent_/ {s += $2} END {print s + 0}' "$W/sim-$S.out")
    set -- $(count "$W/rec-$S.lcm"); got=$1; gout=$2
    set -- $(count "$W/logger-$S.lcm"); lg=$1; lout=$2
    nout=$((DUR * 1000 + 1))
    echo "record: speed ${S}x: sent $sent + $nout outputs; vpms-record $got + $gout; lcm-logger $lg + $lout (lost $((sent - lg)) + $((nout - lout)))"
    [ "$sent" -gt 30000 ] && [ "$got" -eq "$sent" ] && [ "$gout" -eq $nout ] && [ "$(cat "$W/rec-$S.rc")" = 0 ] \
        && ok "vpms-record at ${S}x: all $sent sensor/truth messages and $nout outputs" \
        || ko "vpms-record at ${S}x: $got of $sent, $gout of $nout outputs"
    [ "$(cat "$W/bench-$S.rc")" = 0 ] || echo "record: note: the live bench at ${S}x exited $(cat "$W/bench-$S.rc") ($(tail -n 1 "$W/bench-$S.out"))"
done
if [ -f "$W/rec-10.lcm" ]; then
    "$B/vpms-bench" --replay "$W/rec-10.lcm" --seed 5 --duration $DUR --check > "$W/check.out" 2>&1 \
        && ok "10x recording replays: $(grep '^check:' "$W/check.out")" || ko "replay of the 10x recording: $(tail -n 2 "$W/check.out")"
fi
echo "record: $pass passed, $fail failed"
