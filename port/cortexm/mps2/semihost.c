/* ARM semihosting (semihost.h). */
#include "semihost.h"

#define SYS_WRITE0 0x04u
#define SYS_EXIT_EXTENDED 0x20u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

static uint32_t sh_call(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void sh_puts(const char *s)
{
    (void)sh_call(SYS_WRITE0, s);
}

void sh_put_u64(uint64_t v)
{
    char buf[21];
    unsigned i = sizeof buf - 1u;
    buf[i] = '\0';
    do {
        buf[--i] = (char)('0' + (unsigned)(v % 10u));
        v /= 10u;
    } while (v != 0u && i > 0u);
    sh_puts(&buf[i]);
}

void sh_put_i64(int64_t v)
{
    if (v < 0) {
        sh_puts("-");
        sh_put_u64((uint64_t)0 - (uint64_t)v);
    } else {
        sh_put_u64((uint64_t)v);
    }
}

void sh_put_hex(uint64_t v, unsigned nibbles)
{
    static const char digits[] = "0123456789abcdef";
    char buf[17];
    if (nibbles > 16u) {
        nibbles = 16u;
    }
    for (unsigned i = 0; i < nibbles; ++i) {
        buf[i] = digits[(v >> (4u * (nibbles - 1u - i))) & 0xFu];
    }
    buf[nibbles] = '\0';
    sh_puts(buf);
}

void sh_exit(int code)
{
    const uint32_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, (uint32_t)code};
    for (;;) {
        (void)sh_call(SYS_EXIT_EXTENDED, block);
    }
}
