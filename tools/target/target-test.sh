#!/bin/sh
# target-test: the example firmware on the emulated Cortex-M7 (make target-test).
#   1. host replay: the generated stream through the firmware's application on
#      the host reproduces the recorded run (digest of every output byte);
#   2. the firmware under qemu-system-arm -M mps2-an500: same digest, bit for
#      bit, exit code 0 through semihosting, a painted-stack high-water mark
#      of at most STACK_MAX bytes (default 2048: the whole firmware, init
#      included, vpms_step's epoch inside the tick);
#   3. the split-scheduling firmware (SysTick interrupt + filter task) at
#      three fixed instruction rates: bit-identical at two, overload counted
#      at the third; negative control: a wrong expected digest exits 1;
#   4. the cross-built core has no fused multiply-add (VFMA/VFMS/VFNMA/VFNMS);
#   5. the instruction-counting plugin: its calibration block and tick count;
#   6. the filter-cycle firmware of the bench runs.
# Skips (loudly, not a failure) only when qemu-system-arm cannot be had.
set -u
B=${1:-build}; T=$B/target; D=$(dirname "$0")
STACK_MAX=${STACK_MAX:-2048}
pass=0; fail=0; skip=0
ok() { echo "target-test: ok   $1"; pass=$((pass + 1)); }
ko() { echo "target-test: FAIL $1"; fail=$((fail + 1)); }

if "$T/host-replay" > "$T/host-replay.log" 2>&1; then
    ok "host replay of the generated stream (step and split): $(sed -n 's/.*: \(step\|split\): .*digest \([0-9a-f]*\).*OK$/\1 \2/p' "$T/host-replay.log" | tr '\n' ' ')"
else cat "$T/host-replay.log"; ko "host replay"; fi

# Bit identity needs no fused multiply-add in the core: -std=c99 implies
# -ffp-contract=off (GCC contracts a*b+c into VFMA.F64 only in GNU modes).
X=${CROSS_COMPILE:-arm-none-eabi-}
nfma=$(${X}objdump -d "$B/cortex-m7/libvpms.a" | grep -c -E 'vfn?m[as]\.f64' || true)
if [ "$nfma" -eq 0 ]; then ok "no VFMA/VFMS in the cross-built core (fp contraction off)"
else ko "$nfma fused multiply-add instructions in the cross-built core"; fi

if ! command -v qemu-system-arm >/dev/null 2>&1; then
    echo "target-test: SKIP: qemu-system-arm not found (Debian package qemu-system-arm; make deps)"
    skip=7
else
    sh "$D/run-fw.sh" "$T/vpms-fw.elf" "$T/qemu.log"; rc=$?
    sed 's/^/    /' "$T/qemu.log"
    hw=$(sed -n 's/.*stack_high_water \([0-9]*\) of \([0-9]*\).*/\1 \2/p' "$T/qemu.log")
    if [ "$rc" -eq 0 ] && grep -q '^vpms-fw: PASS' "$T/qemu.log" && [ -n "$hw" ] &&
       awk -v a="${hw% *}" -v b="${hw#* }" -v m="$STACK_MAX" 'BEGIN { exit !(a > 0 && a < b && a <= m) }'; then
        ok "mps2-an500: outputs bit-identical to the host, exit 0, stack ${hw% *} B (limit $STACK_MAX) of ${hw#* }"
    else
        ko "mps2-an500 (exit $rc)"
    fi
    # Split scheduling as firmware runs it (SysTick tick + filter task), at a
    # fixed instruction rate (-icount: 2^shift ns per instruction): at ~500 and
    # ~125 MIPS the epochs meet their hand-off and the outputs equal the host's
    # split run bit for bit, whatever the preemption; at ~62 MIPS they cannot,
    # and the firmware must say so (late epochs counted, exit 1).
    for shift in 1 3; do
        FW_ICOUNT=shift=$shift,sleep=off sh "$D/run-fw.sh" "$T/vpms-fw-split.elf" "$T/qemu-split$shift.log"; rc=$?
        if [ "$rc" -eq 0 ] && grep -q '^vpms-fw: PASS' "$T/qemu-split$shift.log" &&
           grep -q ' late 0 skipped 0' "$T/qemu-split$shift.log"; then
            ok "split scheduling at $((1000 >> shift)) MIPS: bit-identical to the host's split run, no late epoch"
        else
            sed 's/^/    /' "$T/qemu-split$shift.log"; ko "split scheduling at shift $shift (exit $rc)"
        fi
    done
    FW_ICOUNT=shift=4,sleep=off sh "$D/run-fw.sh" "$T/vpms-fw-split.elf" "$T/qemu-split4.log"; rc=$?
    late=$(sed -n 's/.* late \([0-9]*\) .*/\1/p' "$T/qemu-split4.log")
    if [ "$rc" -eq 1 ] && [ -n "$late" ] && [ "$late" -gt 0 ]; then
        ok "split scheduling at 62 MIPS: overload detected ($late late epochs counted, exit 1)"
    else
        sed 's/^/    /' "$T/qemu-split4.log"; ko "split scheduling overload (exit $rc, late '${late}')"
    fi
    sh "$D/run-fw.sh" "$T/vpms-fw-bad.elf" "$T/qemu-bad.log"; rc=$?
    if [ "$rc" -eq 1 ] && grep -q '^vpms-fw: FAIL' "$T/qemu-bad.log"; then
        ok "negative control: a wrong expected digest fails with exit 1"
    else
        sed 's/^/    /' "$T/qemu-bad.log"; ko "negative control (exit $rc, expected 1)"
    fi
    # The instruction counter: 1000 NOPs counted as 1000 plus the few call
    # instructions around them, and one interval per tick and per epoch.
    sh "$D/run-fw.sh" "$T/vpms-fw.elf" "$T/qemu-plugin.log" "$T/insn_plugin.so" "$T/plugin.txt"; rc=$?
    pv() { awk -v k="$1" '$1 == k { print $2 }' "$T/plugin.txt" 2>/dev/null; }
    fv() { sed -n "s/.* $1 \([0-9]*\).*/\1/p" "$T/qemu-plugin.log" | head -n 1; }
    cal=$(pv calib); nt=$(pv ticks); ne=$(pv epochs)
    if [ "$rc" -eq 0 ] && [ -n "$cal" ] && [ "$cal" -ge 1000 ] && [ "$cal" -le 1016 ] &&
       [ "$nt" = "$(fv ticks)" ] && [ "$ne" = "$(fv epochs)" ]; then
        ok "insn plugin: calibration $cal for 1000 NOPs, $nt ticks, $ne epochs, mean $(pv tick_mean) instr/tick"
    else
        ko "insn plugin (exit $rc, calib '${cal}', ticks '${nt}', epochs '${ne}')"
    fi
    # The filter-cycle firmware (make bench's m7_*_cycle_* keys) runs and passes.
    sh "$D/run-fw.sh" "$T/m7-ud-bench.elf" "$T/qemu-ud.log"; rc=$?
    ncase=$(grep -c '^vpms-ud-bench: case' "$T/qemu-ud.log" || true)
    if [ "$rc" -eq 0 ] && grep -q '^vpms-ud-bench: PASS' "$T/qemu-ud.log" && [ "$ncase" -eq 8 ]; then
        ok "UD cycle firmware: $ncase cases (UD, conventional, Eigen block, dense; n = 51, 39)"
    else
        sed 's/^/    /' "$T/qemu-ud.log"; ko "UD cycle firmware (exit $rc)"
    fi
fi
if [ "$skip" -gt 0 ]; then
    echo "target-test: $pass passed, $fail failed, $skip skipped"
else
    echo "target-test: $pass passed, $fail failed"
fi
[ "$fail" -eq 0 ]
