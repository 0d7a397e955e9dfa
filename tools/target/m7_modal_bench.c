/*
 * M7 firmware: the modal tracker's cost on the emulated Cortex-M7 (issue 14),
 * the data of tools/bench/bench_modal.c (the three-mode case, seed 1000, the
 * accuracy configuration, 15 s of warm-up), solve_in_push 0 as in the system:
 *   case push N    N intervals, one vpms_modal_push each (the 1 kHz share;
 *                  a due solve runs outside the interval)
 *   case solve N   N intervals, one vpms_modal_solve each (the filter task)
 *   case output N  N intervals, one vpms_modal_get_output (the copy into
 *                  vpms_output_t.modal at every tick)
 * Each interval lies between fw_mark_tick_begin/end (tools/target/insn_plugin.c,
 * ticks=FILE); the plan is printed first for tools/target/bench-m7.sh.
 */
#include <stdint.h>
#include <string.h>

#include "modes.h"
#include "semihost.h"
#include "vpms/modal.h"

#define FS 1000
#define WARM (15 * FS)
#define N_PUSH 10000
#define N_SOLVE 8
#define N_OUT 100

static vpms_modal_t trk;
static vpms_modal_output_t mo;
static sim_modes_t sm;

/* the plugin's markers: port/cortexm/mps2/fw_marks.c */
void fw_mark_tick_begin(void);
void fw_mark_tick_end(void);

/* tools/sim/modal_run.c's three-mode case (that file needs stdio). */
static sim_mode_cfg_t mode(double f, double z, double rms, double dx, double dy, double dz)
{
    sim_mode_cfg_t m;
    memset(&m, 0, sizeof m);
    m.freq_hz = f;
    m.damping0 = m.damping1 = z;
    m.rms_m = rms;
    m.dir[0] = dx;
    m.dir[1] = dy;
    m.dir[2] = dz;
    return m;
}

static void next(double x[3])
{
    sim_modes_step(&sm);
    sim_modes_output(&sm, x, NULL, NULL);
}

static void plan(const char *kind, unsigned n)
{
    sh_puts("vpms-modal-bench: case ");
    sh_puts(kind);
    sh_puts(" ");
    sh_put_u64(n);
    sh_puts("\n");
}

int main(void)
{
    sim_modes_cfg_t c;
    memset(&c, 0, sizeof c);
    c.n = 3;
    c.rate_hz = (double)FS;
    c.seed = 1000u;
    c.mode[0] = mode(2.2, 0.015, 0.010, 0.0, 1.0, 0.2);
    c.mode[1] = mode(5.5, 0.03, 0.003, 0.3, 1.0, 0.0);
    c.mode[2] = mode(9.0, 0.02, 0.0015, 0.0, 0.3, 1.0);
    vpms_modal_config_t cfg;
    (void)vpms_modal_default_config(&cfg);   /* = modal_accuracy_config */
    cfg.solve_in_push = 0u;
    if (sim_modes_init(&sm, &c) != 0 || vpms_modal_init(&trk, &cfg) != VPMS_OK) {
        sh_puts("vpms-modal-bench: init failed\n");
        return 1;
    }
    double x[3];
    for (long k = 0; k < WARM; ++k) {
        next(x);
        (void)vpms_modal_push(&trk, x);
        (void)vpms_modal_solve(&trk);
    }
    plan("push", N_PUSH);
    for (long k = 0; k < N_PUSH; ++k) {
        next(x);
        fw_mark_tick_begin();
        (void)vpms_modal_push(&trk, x);
        fw_mark_tick_end();
        (void)vpms_modal_solve(&trk);
    }
    plan("solve", N_SOLVE);
    for (unsigned s = 0; s < N_SOLVE; ++s) {
        while (!vpms_modal_solve_due(&trk)) {
            next(x);
            (void)vpms_modal_push(&trk, x);
        }
        fw_mark_tick_begin();
        (void)vpms_modal_solve(&trk);
        fw_mark_tick_end();
    }
    plan("output", N_OUT);
    for (unsigned s = 0; s < N_OUT; ++s) {
        fw_mark_tick_begin();
        (void)vpms_modal_get_output(&trk, &mo);
        fw_mark_tick_end();
    }
    vpms_modal_report_t r;
    (void)vpms_modal_get(&trk, &r);
    sh_puts("vpms-modal-bench: modes ");
    sh_put_u64(r.n_valid);
    sh_puts(" solves ");
    sh_put_u64(r.n_solves);
    sh_puts("\n");
    if (r.n_valid != 3u) {
        sh_puts("vpms-modal-bench: FAIL (not the three modes)\n");
        return 1;
    }
    sh_puts("vpms-modal-bench: PASS\n");
    return 0;
}
