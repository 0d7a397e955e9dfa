#!/bin/sh
# LCM bench-runner benchmark (issue 6), over real UDP multicast in a private
# network namespace. Usage: bench-lcm.sh BUILD_DIR [--list | --report]
#   --list    nothing (no callgrind case: bench.sh protocol)
#   --report  "KEY VALUE" lines (default):
#     lcm_latency_p50_ms / lcm_latency_p99_ms  sensor sample arrival (LCM
#         receive time) -> the output that includes it published, at the target
#         load: two IMUs at 1 kHz + DS 100 Hz + NS 10 Hz (+ truth), real time, 10 s
#     lcm_max_rate_msgs  highest sensor message rate (IMU1+IMU2+DS+NS per
#         second of wall time) at which vpms-bench received every message and
#         ran every tick on its data (no loss, no timeout); speeds 10x, 20x, ...
#         (the streamer shares the 2 cores, so this is a lower bound)
set -u
B=$1; shift
mode=${1:---report}
[ "$mode" = "--list" ] && exit 0
B=$(cd "$B" && pwd)
# As real root a plain network namespace keeps CAP_SYS_NICE, so the runner can
# take a real-time priority as flight software would (a user namespace cannot).
if [ "$(id -u)" -eq 0 ] && unshare -n true 2>/dev/null; then NS="unshare -n"
elif unshare -rn true 2>/dev/null; then NS="unshare -rn"
else echo "bench-lcm: SKIPPED: no private network namespace" >&2; exit 0; fi
W=$(mktemp -d /tmp/vpms-lcm-bench.XXXXXX)
trap 'rm -rf "$W"' EXIT
cat > "$W/inner.sh" <<INNER
set -u
ip link set lo up; ip route add 224.0.0.0/4 dev lo
URL='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
RT=""
chrt -f 10 true 2>/dev/null && RT="chrt -f 10"
run() { # speed duration tag [stream options]
    \$RT "$B/vpms-bench" --lcm-url "\$URL" --duration \$2 --stats "$W/\$3.bench" --quiet &
    b=\$!
    sleep 0.3
    "$B/vpms-sim" --lcm "\$URL" --speed \$1 --duration \$2 --quiet \$4 > "$W/\$3.stream"
    wait \$b
}
run 1 10 lat ""
for s in 10 20 40 80 160 320; do
    run \$s \$s rate\$s --no-truth
done
INNER
$NS sh "$W/inner.sh" >/dev/null 2>&1
get() { sed -n "s/^$1 //p" "$2" 2>/dev/null; }
best=0
for s in 10 20 40 80 160 320; do
    st="$W/rate$s.stream"; bs="$W/rate$s.bench"
    [ -s "$bs" ] || break
    lossless=1
    for c in imu1 imu2 ds ns; do
        [ "$(get "sent_$c" "$st")" = "$(get "${c}_received" "$bs")" ] || lossless=0
        [ "$(get "${c}_gaps" "$bs")" = 0 ] || lossless=0
    done
    [ "$(get timed_out_ticks "$bs")" = 0 ] && [ "$(get complete "$bs")" = 1 ] || lossless=0
    [ $lossless -eq 1 ] || break
    best=$(awk -v a="$(get sent_imu1 "$st")" -v b="$(get sent_imu2 "$st")" -v c="$(get sent_ds "$st")" \
        -v d="$(get sent_ns "$st")" -v w="$(get wall_s "$st")" 'BEGIN { printf "%.0f", (a+b+c+d)/w }')
done
p50=$(get latency_p50_ms "$W/lat.bench"); p99=$(get latency_p99_ms "$W/lat.bench")
echo "lcm_max_rate_msgs $best"
echo "lcm_latency_p50_ms ${p50:-null}"
echo "lcm_latency_p99_ms ${p99:-null}"
