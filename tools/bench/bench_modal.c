/*
 * Modal tracker cost (issue 14), protocol tools/bench/bench.h:
 *   modal_tick_instr   mean instructions per 1 kHz vpms_modal_push() over 20 s
 *                      of the three-mode case (after 15 s of warm-up), solves
 *                      (every 0.5 s) included
 *   modal_solve_instr  the one push that completes a solve (the worst tick)
 *   modal_push_instr   mean per push with solve_in_push 0 (the 1 kHz context's
 *                      share when vpms_modal_solve() runs in a lower-priority task)
 * Budget (issue 14): <= 10 % of the real-time issue's 24,000 instructions mean
 * per tick, i.e. 2,400.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench.h"
#include "modal_run.h"

#define FS 1000
#define WARM (15 * FS)
#define MEAS (20 * FS)

static vpms_modal_t trk;
static double data[WARM + MEAS][3];

__attribute__((noinline)) void bench_measured(int bench_case, long iters)
{
    (void)bench_case;
    const long start = WARM;     /* case 1 copies its one sample there */
    for (long i = 0; i < iters; ++i) {
        (void)vpms_modal_push(&trk, data[start + i]);
    }
}

static void setup(int deferred)
{
    modal_case_t c;
    modal_case_three(&c, 1000, (double)(WARM + MEAS) / FS);
    sim_modes_t s;
    if (sim_modes_init(&s, &c.sim) != 0) {
        exit(1);
    }
    for (long k = 0; k < WARM + MEAS; ++k) {
        sim_modes_step(&s);
        sim_modes_output(&s, data[k], NULL, NULL);
    }
    vpms_modal_config_t cfg;
    modal_accuracy_config(&cfg);
    cfg.solve_in_push = deferred ? 0u : 1u;
    if (vpms_modal_init(&trk, &cfg) != VPMS_OK) {
        exit(1);
    }
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--list") == 0) {
        printf("modal_tick_instr 0 %d\n", MEAS);
        printf("modal_solve_instr 1 1\n");
        printf("modal_push_instr 2 %d\n", MEAS);
        return 0;
    }
    if (argc > 1 && strcmp(argv[1], "--report") == 0) {
        printf("modal_state_bytes %zu\n", sizeof(vpms_modal_t));
        return 0;
    }
    const int bench_case = argc > 1 ? atoi(argv[1]) : 0;
    setup(bench_case == 2);
    long k = 0;
    for (; k < WARM; ++k) {
        (void)vpms_modal_push(&trk, data[k]);
    }
    if (bench_case == 0 || bench_case == 2) {
        bench_measured(bench_case, MEAS);
    } else {
        /* advance to the push that completes the next solve */
        const uint32_t before = trk.rep.n_solves;
        vpms_modal_t probe;
        for (;; ++k) {
            probe = trk;
            (void)vpms_modal_push(&probe, data[k]);
            if (probe.rep.n_solves != before) {
                break;
            }
            (void)vpms_modal_push(&trk, data[k]);
        }
        /* bench_measured pushes data[WARM .. WARM + iters): put this sample there */
        memcpy(data[WARM], data[k], sizeof data[WARM]);
        bench_measured(1, 1);
        if (trk.rep.n_solves == before) {
            fprintf(stderr, "bench_modal: no solve measured\n");
            return 1;
        }
    }
    return 0;
}
