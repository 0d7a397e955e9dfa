/**
 * @file posix_clock.h
 * @brief Host monotonic clock for the HAL's now_us (CLOCK_MONOTONIC).
 */
#ifndef VPMS_PORT_POSIX_CLOCK_H
#define VPMS_PORT_POSIX_CLOCK_H

#include <stdint.h>

/** Microseconds of CLOCK_MONOTONIC; ctx is unused (HAL signature). */
int64_t vpms_posix_now_us(void *ctx);

/** Sleep until the monotonic clock reaches t_us (no-op if already past). */
void vpms_posix_sleep_until_us(int64_t t_us);

#endif
