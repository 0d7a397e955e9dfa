#!/bin/sh
# Bench-protocol wrapper (tools/bench/bench.h): the modal tracker on the
# emulated Cortex-M7 (tools/target/m7_modal_bench.c, QEMU TCG plugin counts).
#   bench-m7-modal.sh BUILD --list     nothing
#   bench-m7-modal.sh BUILD --report   KEY VALUE lines:
#     m7_modal_push_instr    mean per vpms_modal_push (solve_in_push 0)
#     m7_modal_solve_instr   mean per vpms_modal_solve
#     m7_modal_output_instr  vpms_modal_get_output (the copy into out.modal)
#     m7_modal_tick_instr    per 1 kHz tick, amortised: push + output + solve / 500
#                            (a solve every 25 decimated samples of 20 ticks)
# Prints nothing and fails if QEMU is missing.
set -eu
B=$1; shift
[ "${1:-}" = "--report" ] || exit 0
T=$B/target; D=$(dirname "$0")
sh "$D/run-fw.sh" "$T/m7-modal-bench.elf" "$T/bench-modal-qemu.log" "$T/insn_plugin.so" \
    "$T/bench-modal-plugin.txt" "ticks=$T/bench-modal-ticks.txt" || {
    echo "bench-m7-modal: qemu run failed, see $T/bench-modal-qemu.log" >&2; exit 1; }
grep -q '^vpms-modal-bench: PASS' "$T/bench-modal-qemu.log" || {
    echo "bench-m7-modal: firmware did not pass" >&2; exit 1; }
sed -n 's/^vpms-modal-bench: case //p' "$T/bench-modal-qemu.log" | awk -v ticks="$T/bench-modal-ticks.txt" '
    { kind[NR] = $1; it[NR] = $2 }
    END {
        for (c = 1; c <= NR; c++) {
            si = 0
            for (i = 0; i < it[c]; i++) {
                if ((getline line < ticks) <= 0) { print "bench-m7-modal: short ticks file" > "/dev/stderr"; exit 1 }
                split(line, f, " "); si += f[1]
            }
            m[kind[c]] = si / it[c]
            printf "m7_modal_%s_instr %.0f\n", kind[c], si / it[c]
        }
        printf "m7_modal_tick_instr %.0f\n", m["push"] + m["output"] + m["solve"] / 500
    }'
