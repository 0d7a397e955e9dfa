#!/bin/sh
# Bench-protocol wrapper (tools/bench/bench.h) for the emulated Cortex-M7:
#   bench-m7.sh BUILD --list     nothing (no callgrind cases)
#   bench-m7.sh BUILD --report   KEY VALUE lines:
#     m7_tick_instr_mean      mean guest instructions per 1 kHz tick (vpms_run_tick:
#                             intake + mechanisation + the filter epoch when due)
#     m7_tick_instr_max       the worst tick (1 kHz context)
#     m7_plain_tick_instr_mean  mean of the ticks without a filter epoch
#     m7_filter_epoch_instr   mean epoch tick minus mean plain tick: one epoch
#     m7_vdiv_f64_per_tick / m7_vsqrt_f64_per_tick   plain ticks (mechanisation)
#     m7_vdiv_f64_per_epoch / m7_vsqrt_f64_per_epoch  extra in an epoch tick
#     m7_stack_bytes_max      painted-stack high-water of the whole firmware run
#     m7_stack_static_bytes   static worst chain from vpms_run_tick (-fcallgraph-info=su);
#     m7_stack_static_run_tick_split_bytes / m7_stack_static_epoch_bytes: the split
#                             contexts (worst case split: their sum, the tick preempting)
#     m7_vpms_t_bytes         sizeof(vpms_t) on the target
#     m7_text_bytes           the library's code + constants linked into the firmware
#     m7_cpu_load_480mhz      percent of a 480 MHz M7 at the mean tick, cycle model
#                             1 instruction = 1 cycle (dual-issue M7, code and data in
#                             TCM, no wait states: an estimate, not a measurement)
#     m7_tick_max_us_480mhz   the worst tick in microseconds under the same model
#     m7_split_tick_instr_mean / _max   split scheduling (vpms-fw-split.elf: SysTick
#                             interrupt runs vpms_run_tick_split, the filter task
#                             vpms_epoch): the 1 kHz context alone
#     m7_split_epoch_task_instr the filter task per epoch (preempting interrupts
#                             subtracted); m7_split_task_call_max its longest call
#     m7_split_stack_bytes_max  painted high-water, the tick preempting the epoch
#     m7_split_cpu_load_480mhz  tick + task, same cycle model
#     m7_{ud,conv,dense}_cycle_instr_n{51,39}  one filter cycle (1 time update + 3
#                             scalar updates, tools/bench/bench_ud.c's problems) on the
#                             M7: UD, the efficient conventional filter, the dense one
#     m7_{ud,conv,dense}_cycle_vdiv_n{51,39}   VDIV.F64 in that cycle
#     m7_ud_over_conv_n{51,39} / m7_ud_over_dense_n{51,39}   instruction ratios
# Instruction counts: tools/target/insn_plugin.c on QEMU's TCG, the recorded
# paper-preset stream (2 s, seed 1). Prints nothing and fails if QEMU is missing.
set -eu
B=$1; shift
[ "${1:-}" = "--report" ] || exit 0
T=$B/target; D=$(dirname "$0")
sh "$D/run-fw.sh" "$T/vpms-fw.elf" "$T/bench-qemu.log" "$T/insn_plugin.so" "$T/bench-plugin.txt" || {
    echo "bench-m7: qemu run failed, see $T/bench-qemu.log" >&2; exit 1; }
grep -q '^vpms-fw: PASS' "$T/bench-qemu.log" || { echo "bench-m7: firmware did not pass" >&2; exit 1; }
p() { awk -v k="$1" '$1 == k { print $2 }' "$T/bench-plugin.txt"; }
fw() { sed -n "s/.* $1 \([0-9]*\).*/\1/p" "$T/bench-qemu.log" | head -n 1; }
mean=$(p tick_mean); max=$(p tick_max); ep=$(p epoch_tick_mean); pl=$(p plain_tick_mean)
awk -v m="$mean" -v x="$max" -v e="$ep" -v q="$pl" 'BEGIN {
    printf "m7_tick_instr_mean %.0f\nm7_tick_instr_max %d\nm7_plain_tick_instr_mean %.0f\n", m, x, q
    printf "m7_filter_epoch_instr %.0f\n", e - q
    printf "m7_cpu_load_480mhz %.2f\nm7_tick_max_us_480mhz %.1f\n", m / 480000 * 100, x / 480 }'
awk -v a="$(p vdiv_plain_mean)" -v b="$(p vdiv_epoch_mean)" -v c="$(p vsqrt_plain_mean)" \
    -v d="$(p vsqrt_epoch_mean)" 'BEGIN {
    printf "m7_vdiv_f64_per_tick %.1f\nm7_vdiv_f64_per_epoch %.1f\n", a, b - a
    printf "m7_vsqrt_f64_per_tick %.1f\nm7_vsqrt_f64_per_epoch %.1f\n", c, d - c }'
echo "m7_stack_bytes_max $(fw stack_high_water)"
chain=$(sed -n 's/^stack-chain: vpms_run_tick: worst case \([0-9]*\) B.*/\1/p' "$B/cortex-m7/stack-chain.txt" 2>/dev/null || true)
[ -n "$chain" ] && echo "m7_stack_static_bytes $chain"
for root in vpms_run_tick_split vpms_epoch; do
    c=$(sed -n "s/^stack-chain: $root: worst case \([0-9]*\) B.*/\1/p" "$B/cortex-m7/stack-chain.txt" 2>/dev/null || true)
    [ -n "$c" ] && echo "m7_stack_static_${root#vpms_}_bytes $c"
done
echo "m7_vpms_t_bytes $(fw vpms_t)"
# Sections the linker kept from libvpms.a (--gc-sections), code and constants.
awk 'function hex(s,  i, c, v) { v = 0; s = tolower(substr(s, 3));
         for (i = 1; i <= length(s); i++) { c = index("0123456789abcdef", substr(s, i, 1)) - 1; v = v * 16 + c }
         return v }
     /^Linker script and memory map/ { on = 1 }
     on && /^ \./ { sec = $1 }
     on && /libvpms\.a\(/ && $(NF-1) ~ /^0x/ && sec ~ /^\.(text|rodata)/ { s += hex($(NF-1)) }
     END { printf "m7_text_bytes %d\n", s }' "$T/vpms-fw.map"
# Split scheduling (SysTick tick + filter task) at ~500 MIPS (-icount shift=1)
# and ~125 MIPS (shift=3: the epoch preempted by several ticks, the deeper stack).
for shift in 1 3; do
    FW_ICOUNT=shift=$shift,sleep=off sh "$D/run-fw.sh" "$T/vpms-fw-split.elf" "$T/bench-split$shift-qemu.log" \
        "$T/insn_plugin.so" "$T/bench-split$shift-plugin.txt" || {
        echo "bench-m7: split run failed, see $T/bench-split$shift-qemu.log" >&2; exit 1; }
    grep -q '^vpms-fw: PASS' "$T/bench-split$shift-qemu.log" || { echo "bench-m7: split firmware did not pass" >&2; exit 1; }
done
sp() { awk -v k="$1" '$1 == k { print $2 }' "$T/bench-split1-plugin.txt"; }
s1=$(sed -n 's/.* stack_high_water \([0-9]*\).*/\1/p' "$T/bench-split1-qemu.log")
s3=$(sed -n 's/.* stack_high_water \([0-9]*\).*/\1/p' "$T/bench-split3-qemu.log")
awk -v m="$(sp tick_mean)" -v x="$(sp tick_max)" -v tt="$(sp task_instr_total)" -v tm="$(sp task_call_max)" \
    -v n="$(sp ticks)" -v e="$(sp epochs)" -v s1="$s1" -v s3="$s3" 'BEGIN {
    printf "m7_split_tick_instr_mean %.0f\nm7_split_tick_instr_max %d\n", m, x
    printf "m7_split_epoch_task_instr %.0f\nm7_split_task_call_max %d\n", tt / e, tm
    printf "m7_split_stack_bytes_max %d\n", (s1 > s3 ? s1 : s3)
    printf "m7_split_cpu_load_480mhz %.2f\n", (m * n + tt) / n / 480000 * 100 }'

# The filter cycle firmware: intervals in the order of its printed plan.
sh "$D/run-fw.sh" "$T/m7-ud-bench.elf" "$T/bench-ud-qemu.log" "$T/insn_plugin.so" \
    "$T/bench-ud-plugin.txt" "ticks=$T/bench-ud-ticks.txt" || {
    echo "bench-m7: UD cycle run failed, see $T/bench-ud-qemu.log" >&2; exit 1; }
grep -q '^vpms-ud-bench: PASS' "$T/bench-ud-qemu.log" || { echo "bench-m7: UD bench did not pass" >&2; exit 1; }
sed -n 's/^vpms-ud-bench: case //p' "$T/bench-ud-qemu.log" | awk -v ticks="$T/bench-ud-ticks.txt" '
    { kind[NR] = $1; n[NR] = $2; it[NR] = $3 }
    END {
        for (c = 1; c <= NR; c++) {
            si = 0; sv = 0
            for (i = 0; i < it[c]; i++) {
                if ((getline line < ticks) <= 0) { print "bench-m7: short ticks file" > "/dev/stderr"; exit 1 }
                split(line, f, " "); si += f[1]; sv += f[2]
            }
            m[kind[c], n[c]] = si / it[c]
            printf "m7_%s_cycle_instr_n%d %.0f\n", kind[c], n[c], si / it[c]
            printf "m7_%s_cycle_vdiv_n%d %.0f\n", kind[c], n[c], sv / it[c]
        }
        for (c = 1; c <= NR; c++) if (kind[c] == "ud") {
            if (m["conv", n[c]] > 0) printf "m7_ud_over_conv_n%d %.4f\n", n[c], m["ud", n[c]] / m["conv", n[c]]
            if (m["dense", n[c]] > 0) printf "m7_ud_over_dense_n%d %.4f\n", n[c], m["ud", n[c]] / m["dense", n[c]]
        }
    }'
