/**
 * @file semihost.h
 * @brief ARM semihosting for the example firmware (BKPT 0xAB, Thumb): text
 *        out through the debugger or QEMU's -semihosting, and the exit code.
 *        A board without a debugger replaces these with its UART and reset.
 */
#ifndef VPMS_SEMIHOST_H
#define VPMS_SEMIHOST_H

#include <stdint.h>

/** Write a NUL-terminated string (SYS_WRITE0). */
void sh_puts(const char *s);
/** Write an unsigned decimal number. */
void sh_put_u64(uint64_t v);
/** Write a signed decimal number. */
void sh_put_i64(int64_t v);
/** Write v as 2 * nibbles hexadecimal digits, no prefix. */
void sh_put_hex(uint64_t v, unsigned nibbles);
/** Stop the program with an exit code (SYS_EXIT_EXTENDED, ApplicationExit). */
void sh_exit(int code) __attribute__((noreturn));

#endif /* VPMS_SEMIHOST_H */
