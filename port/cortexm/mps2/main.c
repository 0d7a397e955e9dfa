/*
 * Example firmware for the mps2-an500 (Cortex-M7, QEMU): runs the recorded
 * stream compiled into the image through the library, one vpms_run_tick per
 * 1 kHz tick, and reports over semihosting:
 *
 *   vpms-fw: ticks 2000 epochs 200 step_errors 0
 *   vpms-fw: digest 0123456789abcdef expected 0123456789abcdef
 *   vpms-fw: vpms_t 60928 stack_high_water 8932 of 65536
 *   vpms-fw: PASS            (exit code 0; 1 on a mismatch, 2 if vpms_init fails)
 *
 * The fw_mark_* functions are where tools/target/insn_plugin.c counts:
 * noinline, each in its own section (-ffunction-sections), doing nothing.
 */
#include <stdint.h>

#include "fw_app.h"
#include "semihost.h"

extern const fw_stream_t fw_stream;
uint32_t fw_stack_high_water(void);
uint32_t fw_stack_size(void);

/* The system state and the output are static: no heap, no big stack frame. */
static vpms_t g_sys;
static vpms_output_t g_out;

void fw_mark_calib_begin(void);
void fw_mark_calib_end(void);

__attribute__((noinline)) void fw_mark_tick_begin(void)
{
    __asm__ volatile("" ::: "memory");
}

__attribute__((noinline)) void fw_mark_tick_end(void)
{
    __asm__ volatile("" ::: "memory");
}

__attribute__((noinline)) void fw_mark_epoch(void)
{
    __asm__ volatile("" ::: "memory");
}

/* Calibration of the instruction counter: exactly 1000 NOPs and a return,
 * between its own two markers (the plugin reports the count it saw). */
void fw_calib_block(void);
__asm__(".syntax unified\n"
        ".section .text.fw_calib_block,\"ax\",%progbits\n"
        ".global fw_calib_block\n"
        ".type fw_calib_block, %function\n"
        ".thumb_func\n"
        "fw_calib_block:\n"
        ".rept 1000\n"
        "nop\n"
        ".endr\n"
        "bx lr\n"
        ".size fw_calib_block, . - fw_calib_block\n"
        ".text\n");

__attribute__((noinline)) void fw_mark_calib_begin(void)
{
    __asm__ volatile("" ::: "memory");
}

__attribute__((noinline)) void fw_mark_calib_end(void)
{
    __asm__ volatile("" ::: "memory");
}

int main(void)
{
    fw_result_t res;
    fw_mark_calib_begin();
    fw_calib_block();
    fw_mark_calib_end();
    const vpms_status_t st = fw_run(&fw_stream, &g_sys, &g_out, &res);
    if (st != VPMS_OK) {
        sh_puts("vpms-fw: vpms_init failed: ");
        sh_puts(vpms_status_str(st));
        sh_puts("\n");
        return 2;
    }
    sh_puts("vpms-fw: ticks ");
    sh_put_u64(res.ticks);
    sh_puts(" epochs ");
    sh_put_u64(res.epochs);
    sh_puts(" step_errors ");
    sh_put_u64(res.step_errors);
    sh_puts("\nvpms-fw: digest ");
    sh_put_hex(res.digest, 16u);
    sh_puts(" expected ");
    sh_put_hex(fw_stream.digest, 16u);
    sh_puts("\nvpms-fw: vpms_t ");
    sh_put_u64(sizeof g_sys);
    sh_puts(" stack_high_water ");
    sh_put_u64(fw_stack_high_water());
    sh_puts(" of ");
    sh_put_u64(fw_stack_size());
    sh_puts("\n");
    const int ok = res.digest == fw_stream.digest && res.first_mismatch < 0;
    if (!ok) {
        sh_puts("vpms-fw: first differing tick ");
        sh_put_i64(res.first_mismatch);
        sh_puts("\nvpms-fw: FAIL\n");
        return 1;
    }
    sh_puts("vpms-fw: PASS\n");
    return 0;
}
