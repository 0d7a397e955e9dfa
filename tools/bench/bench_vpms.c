/* Cost of the whole system per IMU tick (both mechanisations, and every 10th
 * tick both filters' time and measurement updates and the correction), in
 * instructions per tick under callgrind: key vpms_tick_instr. The paper
 * scenario runs 60 s outside the measured function (converged filters); the
 * next 1000 ticks of samples are generated beforehand and pushed and stepped
 * inside it.
 * Split scheduling (vpms_tick + vpms_epoch, warmed up the same way):
 *   vpms_fast_tick_instr     the 1 kHz context per tick (pushes + vpms_tick), mean
 *   vpms_capture_tick_instr  ... at the epoch ticks (the capture copies)
 *   vpms_apply_tick_instr    ... at the hand-off ticks (the corrections applied)
 *   vpms_epoch_instr         the filter task per epoch (vpms_epoch)
 * With a modal tracker attached (vpms_attach_modal, modal.h defaults,
 * solve_in_push 0, attached before the warm-up: it is solving every 0.5 s):
 *   vpms_tick_modal_instr       vpms_step per tick, the solves included (mean)
 *   vpms_fast_tick_modal_instr  the 1 kHz context per tick (push + out.modal)
 *   vpms_epoch_modal_instr      the filter task per epoch, the solves included (mean) */
#include <stdio.h>
#include <stdlib.h>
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
static vpms_modal_t trk;

enum { CASE_STEP, CASE_FAST, CASE_EPOCH, CASE_CAPTURE, CASE_APPLY,
       CASE_STEP_MODAL, CASE_FAST_MODAL, CASE_EPOCH_MODAL };

static int setup(int split, int modal)
{
    vpms_config_t cfg;
    vpms_hal_t hal;
    vpms_output_t out;
    if (sim_scenario_setup(&sc, &sim_preset_paper, 1, 0.1, VPMS_CLOSED_LOOP, &cfg, &sys) != VPMS_OK) {
        return -1;
    }
    if (modal) {
        vpms_modal_config_t mc;
        (void)vpms_modal_default_config(&mc);
        mc.solve_in_push = 0u;
        if (vpms_modal_init(&trk, &mc) != VPMS_OK || vpms_attach_modal(&sys, &trk) != VPMS_OK) {
            return -1;
        }
    }
    const int64_t warm_ticks = (int64_t)WARM_S * 1000;
    if (sim_port_init(&port, &sc, (warm_ticks + N_TICKS + 1) * 1000, &hal) != VPMS_OK) {
        return -1;
    }
    for (int64_t k = 0; k < warm_ticks; ++k) {
        sim_port_set_time(&port, k * 1000);
        if (split) {
            vpms_run_tick_split(&sys, &hal, &out);
            vpms_epoch(&sys);
        } else {
            vpms_run_tick(&sys, &hal, &out);
        }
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

static void push_tick(long k)
{
    vpms_push_imu(&sys, VPMS_IMU1, &imu[k][VPMS_IMU1]);
    vpms_push_imu(&sys, VPMS_IMU2, &imu[k][VPMS_IMU2]);
    if (has_ds[k]) {
        vpms_push_ds(&sys, &ds[k]);
    }
    if (has_ns[k]) {
        vpms_push_ns(&sys, &ns[k]);
    }
}

static void fast_tick(long k)
{
    vpms_output_t out;
    push_tick(k);
    vpms_tick(&sys, &out);
    sink += out.disp_body1_m[1];
}

/* CASE_STEP: iters ticks of vpms_step. The split cases measure one part of
 * tick `iters` (the tick index). */
__attribute__((noinline)) void bench_measured(int bench_case, long iters)
{
    if (bench_case == CASE_EPOCH) {
        vpms_epoch(&sys);
        return;
    }
    if (bench_case != CASE_STEP) {
        fast_tick(iters);
        return;
    }
    vpms_output_t out;
    for (long k = 0; k < iters && k < N_TICKS; ++k) {
        push_tick(k);
        vpms_step(&sys, &out);
        sink += out.disp_body1_m[1];
    }
}

/* Epochs at k % 10 == 0 (the warm-up is a whole number of periods), hand-off
 * at k % 10 == 5 (D = filter_divisor / 2). */
static void split_loop(int c)
{
    for (long k = 0; k < N_TICKS; ++k) {
        const int phase = (int)(k % 10);
        if (c == CASE_FAST || (c == CASE_CAPTURE && phase == 0) || (c == CASE_APPLY && phase == 5)) {
            bench_measured(c, k);
        } else {
            fast_tick(k);
        }
        if (c == CASE_EPOCH) {
            bench_measured(c, k);
        } else {
            vpms_epoch(&sys);
        }
    }
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--list") == 0) {
        printf("vpms_tick_instr %d %d\n", CASE_STEP, N_TICKS);
        printf("vpms_fast_tick_instr %d %d\n", CASE_FAST, N_TICKS);
        printf("vpms_capture_tick_instr %d %d\n", CASE_CAPTURE, N_TICKS / 10);
        printf("vpms_apply_tick_instr %d %d\n", CASE_APPLY, N_TICKS / 10);
        printf("vpms_epoch_instr %d %d\n", CASE_EPOCH, N_TICKS / 10);
        printf("vpms_tick_modal_instr %d %d\n", CASE_STEP_MODAL, N_TICKS);
        printf("vpms_fast_tick_modal_instr %d %d\n", CASE_FAST_MODAL, N_TICKS);
        printf("vpms_epoch_modal_instr %d %d\n", CASE_EPOCH_MODAL, N_TICKS / 10);
        return 0;
    }
    if (argc > 1 && strcmp(argv[1], "--report") == 0) {
        return 0;
    }
    int c = argc > 1 ? atoi(argv[1]) : CASE_STEP;
    const int modal = c >= CASE_STEP_MODAL;
    c = modal ? c - CASE_STEP_MODAL : c; /* the modal cases are the first three, attached */
    if (c < CASE_STEP || c > CASE_APPLY || setup(c != CASE_STEP, modal) != 0) {
        fprintf(stderr, "bench_vpms: bad case or set-up failed\n");
        return 1;
    }
    if (modal && trk.rep.n_solves == 0u) {
        fprintf(stderr, "bench_vpms: the tracker is not solving\n");
        return 1;
    }
    if (c == CASE_STEP) {
        bench_measured(c, N_TICKS);
    } else {
        split_loop(c);
    }
    return 0;
}
