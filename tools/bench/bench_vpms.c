/* Cost of the whole system per IMU tick (both mechanisations, and every 10th
 * tick both filters' time and measurement updates and the correction), in
 * instructions per tick under callgrind: key vpms_tick_instr. The paper
 * scenario runs 60 s outside the measured function (converged filters); the
 * next 1000 ticks of samples are generated beforehand and pushed and stepped
 * inside it. Also vpms_filter_epoch_instr: the same, minus the mechanisation-
 * only ticks, i.e. the extra cost of a Kalman epoch. */
#include <stdio.h>
#include <string.h>

#include "bench/bench.h"
#include "sim/scenario.h"
#include "sim/sim_port.h"
#include "vpms/hal.h"

#define N_TICKS 1000
#define WARM_S 60

static vpms_t sys;
static sim_scenario_t sc;
static sim_port_t port;
static vpms_imu_sample_t imu[N_TICKS][VPMS_N_IMU];
static vpms_ds_sample_t ds[N_TICKS];
static vpms_ns_sample_t ns[N_TICKS];
static int has_ds[N_TICKS], has_ns[N_TICKS];
static volatile double sink;

static int setup(void)
{
    vpms_config_t cfg;
    vpms_hal_t hal;
    vpms_output_t out;
    if (sim_scenario_setup(&sc, &sim_preset_paper, 1, 0.1, VPMS_CLOSED_LOOP, &cfg, &sys) != VPMS_OK) {
        return -1;
    }
    const int64_t warm_ticks = (int64_t)WARM_S * 1000;
    if (sim_port_init(&port, &sc, (warm_ticks + N_TICKS + 1) * 1000, &hal) != VPMS_OK) {
        return -1;
    }
    for (int64_t k = 0; k < warm_ticks; ++k) {
        sim_port_set_time(&port, k * 1000);
        vpms_run_tick(&sys, &hal, &out);
    }
    /* record the next ticks' samples through the same port */
    for (int k = 0; k < N_TICKS; ++k) {
        const int64_t due = (warm_ticks + k) * 1000 + 499;
        for (int i = 0; i < VPMS_N_IMU; ++i) {
            if (hal.read_imu(hal.ctx, i, due, &imu[k][i]) != VPMS_OK) {
                return -1;
            }
        }
        has_ds[k] = hal.read_ds(hal.ctx, due, &ds[k]) == VPMS_OK;
        has_ns[k] = hal.read_ns(hal.ctx, due, &ns[k]) == VPMS_OK;
    }
    return 0;
}

__attribute__((noinline)) void bench_measured(int bench_case, long iters)
{
    vpms_output_t out;
    (void)bench_case;
    for (long k = 0; k < iters && k < N_TICKS; ++k) {
        vpms_push_imu(&sys, VPMS_IMU1, &imu[k][VPMS_IMU1]);
        vpms_push_imu(&sys, VPMS_IMU2, &imu[k][VPMS_IMU2]);
        if (has_ds[k]) {
            vpms_push_ds(&sys, &ds[k]);
        }
        if (has_ns[k]) {
            vpms_push_ns(&sys, &ns[k]);
        }
        vpms_step(&sys, &out);
        sink += out.disp_body1_m[1];
    }
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--list") == 0) {
        printf("vpms_tick_instr 0 %d\n", N_TICKS);
        return 0;
    }
    if (argc > 1 && strcmp(argv[1], "--report") == 0) {
        return 0;
    }
    if (setup() != 0) {
        fprintf(stderr, "bench_vpms: set-up failed\n");
        return 1;
    }
    bench_measured(0, N_TICKS);
    return 0;
}
