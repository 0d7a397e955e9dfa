/* Minimal Cortex-M7 start-up for the bench image (QEMU mps2-an500):
 * vector table, .bss, FPU on, C++ constructors, main, semihosting exit. */
#include <stdint.h>

#include "m7cycle.h"

extern uint32_t __bss_start, __bss_end, __stack_top;
extern void (*__init_array_start[])(void);
extern void (*__init_array_end[])(void);
int main(void);
void m7_reset(void);
void m7_fault(void);

__attribute__((section(".vectors"), used)) static void *const vectors[16] = {
    &__stack_top, (void *)m7_reset, (void *)m7_fault, (void *)m7_fault, (void *)m7_fault,
    (void *)m7_fault, (void *)m7_fault, 0, 0, 0, 0, (void *)m7_fault, (void *)m7_fault, 0,
    (void *)m7_fault, (void *)m7_fault,
};

static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void m7_puts(const char *s)
{
    (void)semihost(0x04, s); /* SYS_WRITE0 */
}

void m7_exit(int code)
{
    /* SYS_EXIT with ADP_Stopped_ApplicationExit (0x20026) or RunTimeErrorUnknown */
    (void)semihost(0x18, (const void *)(uintptr_t)(code == 0 ? 0x20026u : 0x20023u));
    for (;;) {
    }
}

void m7_fault(void)
{
    m7_puts("m7cycle: fault\n");
    m7_exit(1);
}

void m7_reset(void)
{
    for (uint32_t *p = &__bss_start; p < &__bss_end; ++p) {
        *p = 0u;
    }
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20; /* CPACR: CP10, CP11 full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    for (void (**f)(void) = __init_array_start; f < __init_array_end; ++f) {
        (*f)();
    }
    m7_exit(main());
}

/* newlib-nano wants these when a libm function sets errno or at exit paths */
void _exit(int code);
void _exit(int code)
{
    m7_exit(code);
}
