#!/bin/sh
# Bench protocol (tools/bench/bench.h) for the Cortex-M7 image: m7cycle.sh ELF --list | --report
# Runs ELF under qemu-system-arm -M mps2-an500 -icount shift=0 (one guest
# instruction per virtual ns); the image reads SysTick around each case and a
# calibration loop of 2 M instructions turns ticks into instructions.
set -eu
elf=$1
case "${2:-}" in
--list) exit 0 ;;
--report) ;;
*) echo "usage: $0 ELF --list | --report" >&2; exit 1 ;;
esac
command -v qemu-system-arm >/dev/null || { echo "m7cycle: qemu-system-arm missing, M7 figures skipped" >&2; exit 0; }
out=$(timeout 300 qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \
      -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf" 2>&1 | tr -d '\r')
echo "$out" | awk '
    $1 == "m7cal_ticks_per_2M_instr" { ipt = 2000000 / $2 }
    $1 ~ /_ticks_x50_/ { key = $1; sub(/_ticks_x50/, "_instr", key); sub(/^m7_/, "m7icount_", key); v[key] = $2 * ipt / 50; order[++n] = key }
    $1 ~ /relerr_e15/ { key = $1; sub(/_e15/, "", key); sub(/^m7_/, "m7icount_", key); r[key] = $2 * 1e-15; rorder[++m] = key }
    END {
        if (ipt == 0) { print "m7cycle: no calibration line" > "/dev/stderr"; exit 1 }
        for (i = 1; i <= n; ++i) printf "%s %.0f\n", order[i], v[order[i]]
        for (i = 1; i <= m; ++i) printf "%s %.1e\n", rorder[i], r[rorder[i]]
        split("n51 n39", s, " ")
        for (i = 1; i <= 2; ++i) {
            u = v["m7icount_ud_cycle_instr_" s[i]]; e = v["m7icount_eigen_block_cycle_instr_" s[i]]
            if (u > 0 && e > 0) printf "m7icount_ud_over_eigen_block_%s %.4f\n", s[i], u / e
        }
    }'
