/* Simulator speed: the 300 s paper scenario (one run, closed loop) through the
 * HAL, wall-clock on this host. --report prints realtime_factor (simulated
 * seconds per wall second); no callgrind cases. */
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "bench/bench.h"
#include "sim/run.h"

__attribute__((noinline)) void bench_measured(int bench_case, long iters)
{
    (void)bench_case;
    (void)iters;
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--list") == 0) {
        return 0;
    }
    if (argc > 1 && strcmp(argv[1], "--report") == 0) {
        sim_run_config_t rc;
        static sim_run_result_t res;
        sim_run_config_default(&rc);
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        if (sim_run(&rc, &res) != VPMS_OK) {
            fprintf(stderr, "bench_sim: simulation failed\n");
            return 1;
        }
        clock_gettime(CLOCK_MONOTONIC, &t1);
        const double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
        printf("realtime_factor %.1f\n", rc.duration_s / wall);
        return 0;
    }
    return 0;
}
