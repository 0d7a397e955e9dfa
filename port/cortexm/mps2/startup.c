/*
 * Start-up for the mps2-an500 (Cortex-M7, QEMU): vector table, reset handler
 * (FPU on, .data copied, .bss zeroed, stack painted), fault handlers.
 *
 * Porting to a board: keep Reset_Handler's order (the FPU must be enabled
 * before the first floating-point instruction: with -mfloat-abi=hard any C
 * function may use d0-d15), add the board's clock and memory set-up (e.g. the
 * caches and TCM of an STM32H7) before main, and its interrupt vectors after
 * the 16 system entries.
 */
#include <stdint.h>

#include "semihost.h"

/* Linker symbols (mps2-an500.ld). */
extern uint32_t __data_load__, __data_start__, __data_end__;
extern uint32_t __bss_start__, __bss_end__;
extern uint32_t __stack_bottom__, __stack_top__;

int main(void);
void Reset_Handler(void);
void Fault_Handler(void);
/* The tick interrupt: the application defines it; unexpected until then. */
void SysTick_Handler(void) __attribute__((weak, alias("Fault_Handler")));

/** Word the stack is painted with; fw_stack_high_water() finds the first one
 *  overwritten. */
#define STACK_PAINT 0xC0FFEE55u

#define CPACR (*(volatile uint32_t *)0xE000ED88u)

/* 16 system entries: initial SP, reset, NMI, HardFault, MemManage, BusFault,
 * UsageFault, 4 reserved, SVCall, DebugMonitor, reserved, PendSV, SysTick. */
__attribute__((section(".vectors"), used))
const uintptr_t vpms_vectors[16] = {
    (uintptr_t)&__stack_top__,
    (uintptr_t)Reset_Handler,
    (uintptr_t)Fault_Handler, (uintptr_t)Fault_Handler, (uintptr_t)Fault_Handler,
    (uintptr_t)Fault_Handler, (uintptr_t)Fault_Handler, 0u, 0u, 0u, 0u,
    (uintptr_t)Fault_Handler, (uintptr_t)Fault_Handler, 0u,
    (uintptr_t)Fault_Handler, (uintptr_t)SysTick_Handler,
};

void Reset_Handler(void)
{
    /* CP10 and CP11 (the FPU) full access, then barriers so it takes effect. */
    CPACR |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");

    const uint32_t *src = &__data_load__;
    for (uint32_t *dst = &__data_start__; dst < &__data_end__; ++dst) {
        *dst = *src++;
    }
    for (uint32_t *dst = &__bss_start__; dst < &__bss_end__; ++dst) {
        *dst = 0u;
    }
    /* Paint the stack below this frame (64 B margin). */
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (volatile uint32_t *p = &__stack_bottom__; p < sp - 16; ++p) {
        *p = STACK_PAINT;
    }
    sh_exit(main());
}

uint32_t fw_stack_high_water(void);
uint32_t fw_stack_high_water(void)
{
    const uint32_t *p = &__stack_bottom__;
    while (p < &__stack_top__ && *p == STACK_PAINT) {
        ++p;
    }
    return (uint32_t)((uintptr_t)&__stack_top__ - (uintptr_t)p);
}

uint32_t fw_stack_size(void);
uint32_t fw_stack_size(void)
{
    return (uint32_t)((uintptr_t)&__stack_top__ - (uintptr_t)&__stack_bottom__);
}

void Fault_Handler(void)
{
    uint32_t ipsr;
    __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
    sh_puts("vpms-fw: FAULT, exception ");
    sh_put_u64(ipsr & 0x1FFu);
    sh_puts("\n");
    sh_exit(3);
}
