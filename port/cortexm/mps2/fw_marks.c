/*
 * The marker hooks tools/target/insn_plugin.c counts between (fw_app.h), for
 * every Cortex-M7 image: the firmware and the M7 benches. Noinline, each in
 * its own section (-ffunction-sections), doing nothing.
 */
#include "fw_app.h"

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

__attribute__((noinline)) void fw_mark_task_begin(void)
{
    __asm__ volatile("" ::: "memory");
}

__attribute__((noinline)) void fw_mark_task_end(void)
{
    __asm__ volatile("" ::: "memory");
}

__attribute__((noinline)) void fw_mark_calib_begin(void)
{
    __asm__ volatile("" ::: "memory");
}

__attribute__((noinline)) void fw_mark_calib_end(void)
{
    __asm__ volatile("" ::: "memory");
}
