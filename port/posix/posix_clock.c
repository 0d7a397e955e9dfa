#include "posix/posix_clock.h"

#include <errno.h>
#include <time.h>

int64_t vpms_posix_now_us(void *ctx)
{
    struct timespec ts;
    (void)ctx;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + (int64_t)(ts.tv_nsec / 1000);
}

void vpms_posix_sleep_until_us(int64_t t_us)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(t_us / 1000000);
    ts.tv_nsec = (long)((t_us % 1000000) * 1000);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}
