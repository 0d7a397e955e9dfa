#!/bin/sh
# Real-kernel SocketCAN test (issue 7). The host kernel may have no AF_CAN, so
# this boots a stock Debian kernel under QEMU (TCG, microvm, the uncompressed
# vmlinux via its PVH entry) with an initramfs holding busybox, the CAN modules,
# can-utils' candump and our static programs, and runs inside:
#   1. the 20 s scenario offline (digest of every output),
#   2. the same scenario over vcan0 (CAN FD, MTU 72): vpms-sim --can -> bus ->
#      vpms-can-run in lockstep, candump recording the bus: digests equal, no loss,
#   3. a fault run in real time (slowed down 2x: see SLOW), 12 s: corrupted CRCs, repeated counters, error
#      frames (bus-off, error-passive, overflow) and the link taken down for 0.5 s at
#      about 3 s: all counted; and its accuracy (issue 10), judged by a monitor that
#      decodes the output frames from the bus (vpms-can-run --monitor) and by the
#      consumer itself, against the truth of the same seed: no output flagged valid
#      is beyond 5 sigma on any axis; once the bus is back the output is valid again
#      within 7 s; over 10-12 s at least half the outputs are valid and their
#      error RMS (worst axis) is within 2x the fault-free run's (the offline run of
#      step 1, same seed, same window). Accuracy is judged on the outputs flagged valid:
#      under machine load the real-time consumer misses deadlines now and then and
#      coasts, and says so in the integrity bits.
# Usage: qemu-test.sh BUILD_DIR   (needs BUILD/can-vm/vpms-can-{sim,run}: make can-vm)
# Prints "can-vm: N passed, N failed" (", 1 skipped" and SKIP lines when QEMU,
# busybox or the kernel package cannot be had).
set -u
build=${1:-build}
vm=$build/can-vm
skip() {
    echo "*** SKIP: SocketCAN real-kernel test: $1 ***"
    echo "can-vm: 0 passed, 0 failed, 1 skipped"
    exit 0
}
for tool in qemu-system-x86_64 cpio gzip xz; do
    command -v $tool >/dev/null 2>&1 || skip "$tool missing (apt-get install qemu-system-x86 cpio)"
done
bb=$(command -v busybox 2>/dev/null || true)
[ -n "$bb" ] && file "$bb" 2>/dev/null | grep -q 'statically linked' || bb=/bin/busybox
[ -x "$bb" ] || skip "busybox-static missing"
[ -x "$vm/vpms-sim" ] && [ -x "$vm/vpms-can-sim" ] && [ -x "$vm/vpms-can-run" ] || { echo "qemu-test: build $vm first (make can-vm)"; echo "can-vm: 0 passed, 1 failed"; exit 1; }

# ---- kernel: Debian's linux-image package, extracted (cached in BUILD) ----
kdir=$vm/kernel
mkdir -p "$kdir"
if [ ! -f "$kdir/vmlinux" ] || [ ! -d "$kdir/x/lib/modules" ]; then
    pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | sed -n 's/^ *Depends: \(linux-image-[0-9].*-amd64\)$/\1/p' | head -n 1)
    [ -n "$pkg" ] || skip "no linux-image-*-amd64 package known to apt (apt-get update?)"
    ( cd "$kdir" && rm -f linux-image-*.deb && apt-get download "$pkg" >download.log 2>&1 ) || skip "apt-get download $pkg failed (see $kdir/download.log)"
    rm -rf "$kdir/x" && dpkg-deb -x "$kdir"/linux-image-*.deb "$kdir/x" || skip "dpkg-deb failed"
    vmlinuz=$(ls "$kdir"/x/boot/vmlinuz-* | head -n 1)
    off=$(grep -abo "$(printf '\3757zXZ')" "$vmlinuz" | head -n 1 | cut -d: -f1)
    [ -n "$off" ] || skip "no xz payload in $vmlinuz"
    tail -c +$((off + 1)) "$vmlinuz" | xz -dc > "$kdir/vmlinux" 2>/dev/null
    head -c 4 "$kdir/vmlinux" | grep -q ELF || skip "could not extract vmlinux"
fi
mods=$(ls -d "$kdir"/x/lib/modules/* | head -n 1)

# ---- initramfs ----
root=$vm/root
rm -rf "$root" && mkdir -p "$root/bin" "$root/lib/can" "$root/lib64" "$root/lib/x86_64-linux-gnu" "$root/proc" "$root/sys" "$root/dev" "$root/tmp"
cp "$bb" "$root/bin/busybox"
for m in net/can/can.ko net/can/can-raw.ko net/can/can-bcm.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
    f=$(ls "$mods/kernel/$m"* 2>/dev/null | head -n 1)
    [ -n "$f" ] || skip "module $m not in the kernel package"
    case "$f" in
        *.xz) xz -dc "$f" > "$root/lib/can/$(basename "$m")" ;;
        *.zst) zstd -dcq "$f" > "$root/lib/can/$(basename "$m")" ;;
        *) cp "$f" "$root/lib/can/" ;;
    esac
done
cp "$vm/vpms-sim" "$vm/vpms-can-sim" "$vm/vpms-can-run" "$root/bin/"
have_candump=0
if command -v candump >/dev/null 2>&1; then
    cp "$(command -v candump)" "$root/bin/" && have_candump=1
    for l in $(ldd "$(command -v candump)" | sed -n 's/.*=> \(\/[^ ]*\).*/\1/p; s/^[[:space:]]*\(\/lib64\/[^ ]*\).*/\1/p'); do
        mkdir -p "$root$(dirname "$l")" && cp "$l" "$root$l"
    done
fi
cat > "$root/init" <<'INIT'
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev 2>/dev/null
for m in can can-raw can-bcm can-dev vcan; do insmod /lib/can/$m.ko || echo "VPMS-ERR insmod $m"; done
ip link add dev vcan0 type vcan && ip link set vcan0 mtu 72 && ip link set vcan0 up || echo "VPMS-ERR vcan0"
echo "VPMS-MTU $(cat /sys/class/net/vcan0/mtu)"
SEED=7; DUR=20
# (also the fault run's fault-free reference: its outputs up to 12 s are a 12 s run's)
vpms-can-run --offline --seed $SEED --duration $DUR --judge 10:12 > /tmp/off.txt 2>&1
echo "VPMS-OFF $(grep RESULT /tmp/off.txt)"
echo 16777216 > /proc/sys/net/core/rmem_max
[ -x /bin/candump ] && { candump -L -r 16777216 vcan0 > /tmp/dump.log & DUMP=$!; sleep 0.5; }
vpms-can-run --can vcan0 --seed $SEED --duration $DUR > /tmp/can.txt 2>&1 & RUN=$!
sleep 1
vpms-sim --can vcan0 --seed $SEED --duration $DUR > /tmp/sim.txt 2>&1
wait $RUN
sleep 1
[ -n "${DUMP:-}" ] && kill $DUMP
echo "VPMS-SIM $(cat /tmp/sim.txt)"
echo "VPMS-CAN $(grep RESULT /tmp/can.txt || cat /tmp/can.txt)"
if [ -f /tmp/dump.log ]; then
  echo "VPMS-DUMP lines=$(wc -l < /tmp/dump.log) imu1=$(grep -c ' vcan0 100##' /tmp/dump.log) first=$(head -n 1 /tmp/dump.log | cut -c1-60)"
fi
# fault run: real time slowed down SLOW times (1 s of data per SLOW s of wall time:
# the emulated CPU of a loaded host keeps up), 12 s of data; link down for 0.5 s of
# data at about 3 s; a monitor judges the output frames on the bus
SLOW=2
vpms-can-run --monitor vcan0 --seed $SEED --duration 12 --judge 10:12 --csv /tmp/mon.csv > /tmp/mon.txt 2>&1 & MON=$!
vpms-can-run --can vcan0 --seed $SEED --duration 12 --realtime 100000 --slow $SLOW --judge 10:12 > /tmp/fault.txt 2>&1 & RUN=$!
sleep 1
vpms-can-sim --can vcan0 --seed $SEED --duration 12 --realtime --slow $SLOW --fault-crc 5 --fault-repeat 4 --fault-errframes > /tmp/fsim.txt 2>&1 & SIM=$!
sleep $((3 * SLOW)); ip link set vcan0 down; sleep $(awk "BEGIN { print 0.5 * $SLOW }"); ip link set vcan0 up
wait $SIM; wait $RUN; wait $MON
echo "VPMS-FSIM $(cat /tmp/fsim.txt)"
echo "VPMS-FAULT $(grep RESULT /tmp/fault.txt || cat /tmp/fault.txt)"
echo "VPMS-MON $(grep RESULT /tmp/mon.txt || cat /tmp/mon.txt)"
echo "VPMS-CSV rows=$(wc -l < /tmp/mon.csv) valid=$(grep -c ',1,0x0,' /tmp/mon.csv) head=$(head -n 1 /tmp/mon.csv | cut -d, -f1-4)"
echo "VPMS-DONE"
poweroff -f
INIT
chmod +x "$root/init"
( cd "$root" && find . | cpio -o -H newc 2>/dev/null | gzip -1 ) > "$vm/initramfs.cpio.gz"

# ---- boot ----
log=$vm/qemu.log
echo "qemu-test: booting $(basename "$mods") under TCG (log: $log)"
t0=$(date +%s)
timeout 600 qemu-system-x86_64 -M microvm -accel tcg -cpu max -m 1024 -smp 1 -no-reboot \
    -kernel "$kdir/vmlinux" -initrd "$vm/initramfs.cpio.gz" \
    -append "console=ttyS0 tsc_early_khz=2000000 panic=-1 quiet" \
    -nodefaults -serial stdio -display none < /dev/null > "$log" 2>&1
echo "qemu-test: VM ran $(( $(date +%s) - t0 )) s"
tr -d '\r' < "$log" > "$log.txt"
grep '^VPMS-' "$log.txt"

pass=0; fail=0
check() {   # check NAME CONDITION-RESULT
    if [ "$2" = 1 ]; then pass=$((pass + 1)); echo "  ok   $1"; else fail=$((fail + 1)); echo "  FAIL $1"; fi
}
val() {     # val LINE-TAG KEY
    grep "^$1 " "$log.txt" | tr ' ' '\n' | sed -n "s/^$2=//p" | head -n 1
}
is() { [ "$1" = "$2" ] && echo 1 || echo 0; }
ge() { [ -n "$1" ] && [ "$1" -ge "$2" ] 2>/dev/null && echo 1 || echo 0; }
check "VM finished" "$(grep -q '^VPMS-DONE' "$log.txt" && echo 1 || echo 0)"
check "modules loaded, vcan0 up" "$(grep -q '^VPMS-ERR' "$log.txt" && echo 0 || echo 1)"
check "vcan0 CAN FD MTU 72" "$(is "$(grep '^VPMS-MTU' "$log.txt" | cut -d' ' -f2)" 72)"
d_off=$(val VPMS-OFF digest); d_can=$(val VPMS-CAN digest)
check "CAN run outputs == offline run (digest $d_off, 20001 ticks)" "$( [ -n "$d_off" ] && [ "$d_off" = "$d_can" ] && [ "$(val VPMS-CAN ticks)" = 20001 ] && echo 1 || echo 0)"
check "every frame accepted ($(val VPMS-CAN frames) = 2*20001 + 2001 + 3*201)" "$(is "$(val VPMS-CAN frames)" $((2 * 20001 + 2001 + 3 * 201)))"
for k in crc repeated lost length reassembly incomplete timeout bus_off overflow imu1_missing imu2_missing ds_missing; do
    check "clean run: $k = 0" "$(is "$(val VPMS-CAN $k)" 0)"
done
if [ $have_candump = 1 ]; then
    check "candump recorded the bus (IMU1 frames $(val VPMS-DUMP imu1) = 20001)" "$(is "$(val VPMS-DUMP imu1)" 20001)"
fi
check "fault run: 5 corrupted CRCs counted" "$(is "$(val VPMS-FAULT crc)" 5)"
check "fault run: 4 repeated counters counted" "$(is "$(val VPMS-FAULT repeated)" 4)"
check "fault run: bus-off counted (error frame + link down: $(val VPMS-FAULT bus_off))" "$(ge "$(val VPMS-FAULT bus_off)" 2)"
check "fault run: error-passive counted" "$(is "$(val VPMS-FAULT err_passive)" 1)"
check "fault run: controller overflow counted" "$(ge "$(val VPMS-FAULT overflow)" 1)"
check "fault run: reconnected after link up" "$(ge "$(val VPMS-FAULT reconnect)" 1)"
check "fault run: samples lost while down declared missing ($(val VPMS-FAULT imu1_missing))" "$(ge "$(val VPMS-FAULT imu1_missing)" 100)"
delivered=$(( $(val VPMS-FAULT imu1_accepted) + $(val VPMS-FAULT imu1_rejected) ))
check "fault run: data flowed again after the reconnect (IMU1 samples delivered $delivered of 12001, 0.5 s down)" "$(ge "$delivered" 8000)"
# accuracy (issue 10), judged on the outputs flagged valid
check "fault run, monitor: output sets decoded from the bus ($(val VPMS-MON sets) of 1201; the link was down 0.5 s)" "$(ge "$(val VPMS-MON sets)" 900)"
check "fault run, monitor: CSV of the decoded outputs ($(val VPMS-CSV rows) lines = 1 + $(val VPMS-MON sets), $(val VPMS-CSV valid) valid rows)" "$( [ "$(val VPMS-CSV rows)" = $(( $(val VPMS-MON sets) + 1 )) ] && [ "$(val VPMS-CSV valid)" = "$(val VPMS-MON valid)" ] && echo 1 || echo 0)"
check "fault run, monitor: every frame's FAULT bit agrees with the decoded valid flag" "$(is "$(val VPMS-MON status_mismatch)" 0)"
check "fault run, monitor: no output flagged valid beyond 5 sigma (worst |error|/sigma $(val VPMS-MON worst_valid_ratio))" "$(is "$(val VPMS-MON valid_beyond_5sigma)" 0)"
check "fault run, consumer: no output flagged valid beyond 5 sigma, outage included ($(val VPMS-FAULT valid) valid of $(val VPMS-FAULT judged), worst $(val VPMS-FAULT worst_valid_ratio))" "$(is "$(val VPMS-FAULT valid_beyond_5sigma)" 0)"
rec=$(val VPMS-MON recover_s)
# by design about 6 s: the outage early in convergence locks IMU1's filter out, which
# is reset after recovery_gate_s (2 s) gated, then flagged RESET and SETTLING for
# settle_s (2 s) each
check "fault run, monitor: valid again within 7 s of the bus coming back (back at $(val VPMS-MON back_s) s, valid after $rec s)" "$(awk -v r="$rec" 'BEGIN { print (r != "" && r + 0 >= 0 && r + 0 <= 7) ? 1 : 0 }')"
e_fault=$(val VPMS-MON win_rms_max); e_clean=$(val VPMS-OFF win_rms_max); n_win=$(val VPMS-MON win_valid)
check "fault run, monitor: accurate after the bus came back: 10-12 s, $n_win of $(val VPMS-MON win_n) outputs valid, their error $e_fault m (RMS, worst axis) <= 2 x fault-free $e_clean m" \
    "$(awk -v a="$e_fault" -v b="$e_clean" -v n="$n_win" -v w="$(val VPMS-MON win_n)" 'BEGIN { print (a != "" && b != "" && a + 0 == a + 0 && b + 0 > 0 && a + 0 <= 2 * (b + 0) && n + 0 >= (w + 0) / 2 && w + 0 >= 150) ? 1 : 0 }')"
echo "can-vm: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
