/*
 * Example firmware for the mps2-an500 (Cortex-M7, QEMU): runs the recorded
 * stream compiled into the image through the library and reports over
 * semihosting. Two builds of this file:
 *   vpms-fw.elf        vpms_run_tick (vpms_step) per tick in one loop;
 *   vpms-fw-split.elf  (-DFW_SPLIT_SCHED=1) as flight firmware runs it: the
 *                      1 kHz tick (vpms_run_tick_split) in the SysTick
 *                      interrupt, vpms_epoch in the filter task (thread mode),
 *                      WFI when idle. Run under -icount for a fixed
 *                      instructions-per-second budget.
 * Output:
 *
 *   vpms-fw: vpms_step in one loop
 *   vpms-fw: ticks 2000 epochs 200 step_errors 0 late 0 skipped 0
 *   vpms-fw: digest 0123456789abcdef expected 0123456789abcdef
 *   vpms-fw: vpms_t 57344 stack_high_water 8548 of 65536
 *   vpms-fw: PASS            (exit code 0; 1 on a mismatch, 2 if vpms_init fails)
 *
 * The fw_mark_* functions (fw_marks.c) are where tools/target/insn_plugin.c
 * counts.
 */
#include <stdint.h>

#include "fw_app.h"
#include "semihost.h"

extern const fw_stream_t fw_stream;
uint32_t fw_stack_high_water(void);
uint32_t fw_stack_size(void);

#ifndef FW_SPLIT_SCHED
#define FW_SPLIT_SCHED 0  /* -DFW_SPLIT_SCHED=1: vpms-fw-split.elf */
#endif
#define FW_MODE (FW_SPLIT_SCHED ? FW_SPLIT : FW_STEP)

/* The system state and the output are static: no heap, no big stack frame. */
static vpms_t g_sys;
static vpms_output_t g_out;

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

#if FW_SPLIT_SCHED
/* Split scheduling as firmware does it: the 1 kHz tick in the SysTick
 * interrupt (QEMU's mps2 clocks SysTick from its 25 MHz SYSCLK), the filter
 * task in thread mode, sleeping in WFI when idle. */
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SYSCLK_HZ 25000000u

static fw_ctx_t g_ctx;
static volatile int g_done;

/* The plugin subtracts the interrupt body (tick + digest) from the task. */
void fw_mark_isr_begin(void);
void fw_mark_isr_end(void);
__attribute__((noinline)) void fw_mark_isr_begin(void)
{
    __asm__ volatile("" ::: "memory");
}

__attribute__((noinline)) void fw_mark_isr_end(void)
{
    __asm__ volatile("" ::: "memory");
}

void SysTick_Handler(void);
void SysTick_Handler(void)
{
    fw_mark_isr_begin();
    if (!fw_tick(&g_ctx)) {
        SYST_CSR = 0u;
        g_done = 1;
    }
    fw_mark_isr_end();
}

static vpms_status_t run(fw_result_t *res)
{
    const vpms_status_t st = fw_start(&g_ctx, &fw_stream, &g_sys, &g_out, FW_SPLIT);
    if (st == VPMS_OK) {
        SYST_RVR = SYSCLK_HZ / 1000u - 1u;
        SYST_CVR = 0u;
        SYST_CSR = 7u; /* processor clock, interrupt, enable */
        for (;;) {
            fw_task(&g_ctx);
            /* Sleep until the next tick; interrupts masked around the test so
             * the last tick cannot slip in between it and the WFI. */
            __asm__ volatile("cpsid i" ::: "memory");
            if (g_done) {
                __asm__ volatile("cpsie i" ::: "memory");
                break;
            }
            __asm__ volatile("wfi\n\tcpsie i" ::: "memory");
        }
    }
    fw_finish(&g_ctx, res);
    return st;
}
#else
static vpms_status_t run(fw_result_t *res)
{
    return fw_run(&fw_stream, FW_STEP, &g_sys, &g_out, res);
}
#endif

int main(void)
{
    fw_result_t res;
    fw_mark_calib_begin();
    fw_calib_block();
    fw_mark_calib_end();
    const vpms_status_t st = run(&res);
    if (st != VPMS_OK) {
        sh_puts("vpms-fw: vpms_init failed: ");
        sh_puts(vpms_status_str(st));
        sh_puts("\n");
        return 2;
    }
    sh_puts(FW_SPLIT_SCHED ? "vpms-fw: split scheduling (SysTick tick + filter task)\n"
                                : "vpms-fw: vpms_step in one loop\n");
    sh_puts("vpms-fw: ticks ");
    sh_put_u64(res.ticks);
    sh_puts(" epochs ");
    sh_put_u64(res.epochs);
    sh_puts(" step_errors ");
    sh_put_u64(res.step_errors);
    sh_puts(" late ");
    sh_put_u64(res.sched.epochs_late);
    sh_puts(" skipped ");
    sh_put_u64(res.sched.epochs_skipped);
    sh_puts("\nvpms-fw: digest ");
    sh_put_hex(res.digest, 16u);
    sh_puts(" expected ");
    sh_put_hex(fw_stream.digest[FW_MODE], 16u);
    sh_puts("\nvpms-fw: vpms_t ");
    sh_put_u64(sizeof g_sys);
    sh_puts(" stack_high_water ");
    sh_put_u64(fw_stack_high_water());
    sh_puts(" of ");
    sh_put_u64(fw_stack_size());
    sh_puts("\n");
    const int ok = res.digest == fw_stream.digest[FW_MODE] && res.first_mismatch < 0;
    if (!ok) {
        sh_puts("vpms-fw: first differing tick ");
        sh_put_i64(res.first_mismatch);
        sh_puts("\nvpms-fw: FAIL\n");
        return 1;
    }
    sh_puts("vpms-fw: PASS\n");
    return 0;
}
