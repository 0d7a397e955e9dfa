/*
 * vpms-modal-flight: the modal table for the "flight" preset (issue 14).
 * Usage: vpms-modal-flight [SEED [DURATION_S]]   (defaults 1, 300)
 * Runs the preset through the library (closed loop, vpms_run_tick on the
 * simulated HAL) and feeds the modal tracker (defaults, no forgetting) twice:
 * with the library's dynamic displacement output dyn_disp_body1_m (what the
 * flight computer would do) and with the truth's, from 20 s on (after the
 * alignment transient). Prints each tracker's modes next to the preset's
 * nominal wing modes.
 * Note: the preset realises each wing mode as a 12-component multisine of its
 * response spectrum, so a run's sample damping differs from the nominal zeta
 * (and a pure line in the band shows up as an undamped "mode"); the exact
 * modal truth is tools/sim/modes (make modal-mc).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim/scenario.h"
#include "sim/sim_port.h"
#include "vpms/modal.h"
#include "vpms/vpms.h"

static sim_scenario_t sc;
static vpms_t sys;
static sim_port_t port;
static vpms_modal_t trk_est, trk_true;

static void table(const char *name, const vpms_modal_t *t)
{
    vpms_modal_report_t r;
    (void)vpms_modal_get(t, &r);
    printf("%s: %u modes, %u solves, %u rejected samples\n", name, r.n_valid, r.n_solves,
           r.n_rejected);
    printf("  freq_hz    sigma   damping_%%  sigma   direction (IMU1 axes)    flags\n");
    for (int i = 0; i < VPMS_MODES; ++i) {
        const vpms_modal_mode_t *o = &r.mode[i];
        if (!(o->flags & VPMS_MODAL_F_VALID)) {
            continue;
        }
        printf("  %7.3f  %7.3f   %7.3f  %7.3f   (%+.2f, %+.2f, %+.2f)   %s%s%s%s\n",
               o->freq_hz, o->freq_sigma_hz, 100.0 * o->damping, 100.0 * o->damping_sigma,
               o->dir[0], o->dir[1], o->dir[2],
               (o->flags & VPMS_MODAL_F_CLOSE) ? "CLOSE " : "",
               (o->flags & VPMS_MODAL_F_WEAK) ? "WEAK " : "",
               (o->flags & VPMS_MODAL_F_WARN_LOW) ? "WARN_LOW " : "",
               (o->flags & VPMS_MODAL_F_WARN_TREND) ? "WARN_TREND" : "");
    }
}

int main(int argc, char **argv)
{
    const uint64_t seed = argc > 1 ? (uint64_t)strtoull(argv[1], NULL, 10) : 1u;
    const double duration = argc > 2 ? atof(argv[2]) : 300.0;
    const sim_preset_t *p = sim_preset_find("flight");
    if (p == NULL || !(duration >= 60.0 && duration <= 1e5)) {
        fprintf(stderr, "usage: vpms-modal-flight [SEED [DURATION_S >= 60]]\n");
        return 2;
    }
    vpms_config_t cfg;
    if (sim_scenario_setup(&sc, p, seed, 0.1, VPMS_CLOSED_LOOP, &cfg, &sys) != VPMS_OK) {
        fprintf(stderr, "vpms-modal-flight: scenario setup failed\n");
        return 1;
    }
    const int64_t period_us = (int64_t)(1000000u / p->imu_rate_hz);
    const int64_t n = (int64_t)(duration * (double)p->imu_rate_hz + 0.5);
    vpms_hal_t hal;
    vpms_modal_config_t mc;
    (void)vpms_modal_default_config(&mc);
    mc.rate_hz = (double)p->imu_rate_hz;
    if (sim_port_init(&port, &sc, n * period_us, &hal) != VPMS_OK
        || vpms_modal_init(&trk_est, &mc) != VPMS_OK || vpms_modal_init(&trk_true, &mc) != VPMS_OK) {
        fprintf(stderr, "vpms-modal-flight: init failed\n");
        return 1;
    }
    vpms_output_t out;
    memset(&out, 0, sizeof out);
    unsigned errors = 0;
    for (int64_t k = 0; k <= n; ++k) {
        const int64_t t_us = k * period_us;
        sim_port_set_time(&port, t_us);
        errors += vpms_run_tick(&sys, &hal, &out) != VPMS_OK;
        sim_truth_t tr;
        if (sim_truth_tick(&sc, t_us, &tr) != VPMS_OK) {
            ++errors;
        }
        if (t_us >= 20000000) {
            (void)vpms_modal_push(&trk_est, out.dyn_disp_body1_m);
            (void)vpms_modal_push(&trk_true, tr.dyn_disp_body1_m);
        }
    }
    printf("flight preset, seed %llu, %.0f s (tracker from 20 s), %u tick errors\n",
           (unsigned long long)seed, duration, errors);
    printf("nominal wing modes (IMU2):");
    for (unsigned i = 0; i < p->wing.n_modes; ++i) {
        printf("  %.2f Hz %.1f %%", p->wing.mode[i].freq_hz, 100.0 * p->wing.mode[i].zeta);
    }
    printf("\n");
    table("from vpms dyn_disp_body1_m", &trk_est);
    table("from the truth's dyn_disp_body1_m", &trk_true);
    return errors ? 1 : 0;
}
