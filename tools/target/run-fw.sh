#!/bin/sh
# Usage: [FW_ICOUNT=shift=N,sleep=off] run-fw.sh ELF LOG [PLUGIN_SO PLUGIN_OUT [KEY=VALUE]]
#   KEY=VALUE: one more plugin argument (profile=FILE, ticks=FILE)
#   FW_ICOUNT: QEMU -icount (virtual time = instructions x 2^N ns: a fixed
#   instruction rate, deterministic interrupts; the split firmware needs it)
# Runs the example firmware under qemu-system-arm -M mps2-an500 with
# semihosting (its text and exit code), a 60 s timeout; with a plugin, the
# marker addresses come from the ELF's symbols. Exit: the firmware's code
# (124 on timeout, 127 when qemu-system-arm is missing).
set -u
elf=$1; log=$2
command -v qemu-system-arm >/dev/null 2>&1 || exit 127
plug=""
if [ $# -ge 4 ]; then
    addr() { ${CROSS_COMPILE:-arm-none-eabi-}nm "$elf" | awk -v s="$1" '$3 == s { print "0x" $1 }'; }
    plug="-plugin $3,begin=$(addr fw_mark_tick_begin),end=$(addr fw_mark_tick_end),epoch=$(addr fw_mark_epoch)"
    plug="$plug,calib_begin=$(addr fw_mark_calib_begin),calib_end=$(addr fw_mark_calib_end)"
    plug="$plug,task_begin=$(addr fw_mark_task_begin),task_end=$(addr fw_mark_task_end)"
    plug="$plug,isr_begin=$(addr fw_mark_isr_begin),isr_end=$(addr fw_mark_isr_end),out=$4"
    [ $# -ge 5 ] && plug="$plug,$5"
fi
# shellcheck disable=SC2086
timeout 60 qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native ${FW_ICOUNT:+-icount "$FW_ICOUNT"} \
    -kernel "$elf" $plug > "$log" 2>&1
