/*
 * SocketCAN port throughput (issue 7): frames the port decodes (E2E checks,
 * reassembly, sample assembly) and hands to the core through the HAL, with the
 * socket replaced by an in-memory bus holding a pre-encoded 20 s scenario
 * (CAN FD; the classic variant as a second case).
 * Protocol: tools/bench/bench.h.
 *   --list    can_decode_insn_per_frame (FD) and can_decode_classic_insn_per_frame
 *   --report  can_decode_frames_per_s (FD, wall clock, best of 3)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench/bench.h"
#include "can/can_sim.h"
#include "socketcan/can_runner.h"

#define MAX_FRAMES 2400000

static vpms_can_frame_t *frames;
static size_t n_frames, pos;
static int64_t fake_ns;
static can_sim_t prod;
static can_runner_t runner;
static vpms_hal_t hal;
static long n_ticks;
static int64_t period_us;
static volatile uint64_t sink;

static int mem_recv(void *ctx, vpms_can_frame_t *f, int64_t *rx_ns, int timeout_ms)
{
    (void)ctx;
    if (pos >= n_frames) {
        fake_ns += (int64_t)timeout_ms * 1000000;
        return CAN_BUS_TIMEOUT;
    }
    *f = frames[pos++];
    *rx_ns = 0;
    return CAN_BUS_FRAME;
}

static int64_t mem_wall(void *ctx)
{
    (void)ctx;
    return fake_ns;
}

static void setup(int classic, double duration)
{
    can_sim_opts_t o;
    can_sim_opts_default(&o);
    o.duration_s = duration;
    o.classic = classic;
    if (can_sim_init(&prod, &o) != VPMS_OK) {
        fprintf(stderr, "bench_can: scenario failed\n");
        exit(1);
    }
    frames = malloc(sizeof *frames * MAX_FRAMES);
    if (frames == NULL) {
        exit(1);
    }
    n_frames = 0;
    int64_t t;
    while (prod.k <= prod.n_ticks && n_frames + 600 < MAX_FRAMES) {
        n_frames += can_sim_next(&prod, frames + n_frames, 600, &t);
    }
    n_ticks = (long)prod.n_ticks;
    period_us = prod.period_us;
}

/* The port's work for the whole stream: lockstep waits decode every frame into
 * the queues, the HAL read callbacks hand the samples out (as vpms_run_tick does,
 * without the filter). */
static void run_port(void)
{
    can_runner_config_t rc;
    vpms_config_t cfg;
    vpms_config_default(&cfg);
    can_runner_config_default(&rc, &cfg);
    rc.flow_every = 0;
    rc.publish_outputs = 0;
    can_bus_t bus = { NULL, mem_recv, NULL, NULL, mem_wall };
    pos = 0;
    fake_ns = 0;
    if (can_runner_init(&runner, &rc, &bus, &hal) != VPMS_OK) {
        exit(1);
    }
    uint64_t acc = 0;
    for (long k = 0; k <= n_ticks; ++k) {
        const int64_t due = (int64_t)k * period_us + (period_us - period_us / 2) - 1;
        (void)can_runner_wait(&runner, due);
        vpms_imu_sample_t imu;
        vpms_ds_sample_t ds;
        vpms_ns_sample_t ns;
        for (int w = 0; w < 2; ++w) {
            while (hal.read_imu(hal.ctx, w, due, &imu) == VPMS_OK) {
                acc += (uint64_t)imu.t_us;
            }
        }
        while (hal.read_ds(hal.ctx, due, &ds) == VPMS_OK) {
            acc += (uint64_t)ds.t_us;
        }
        while (hal.read_ns(hal.ctx, due, &ns) == VPMS_OK) {
            acc += (uint64_t)ns.t_us;
        }
    }
    sink = acc;
}

__attribute__((noinline)) void bench_measured(int bench_case, long iters)
{
    (void)bench_case;
    (void)iters;
    run_port();
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    if (argc == 2 && strcmp(argv[1], "--list") == 0) {
        setup(0, 2.0);
        printf("can_decode_insn_per_frame 0 %zu\n", n_frames);
        free(frames);
        setup(1, 2.0);
        printf("can_decode_classic_insn_per_frame 1 %zu\n", n_frames);
        free(frames);
        return 0;
    }
    if (argc == 2 && strcmp(argv[1], "--report") == 0) {
        setup(0, 20.0);
        double best = 1e30;
        for (int rep = 0; rep < 3; ++rep) {
            const double t0 = now_s();
            run_port();
            const double dt = now_s() - t0;
            best = dt < best ? dt : best;
        }
        uint32_t ph[VPMS_CAN_N_PH];
        can_runner_health(&runner, ph);
        if (ph[VPMS_CAN_PH_FRAMES] != n_frames) {
            fprintf(stderr, "bench_can: decoded %u of %zu frames\n", ph[VPMS_CAN_PH_FRAMES], n_frames);
            return 1;
        }
        printf("can_decode_frames_per_s %.0f\n", (double)n_frames / best);
        free(frames);
        return 0;
    }
    if (argc == 2) {
        const int c = atoi(argv[1]);
        setup(c, 2.0);
        bench_measured(c, (long)n_frames);
        free(frames);
        return 0;
    }
    fprintf(stderr, "usage: bench_can --list | --report | CASE\n");
    return 2;
}
