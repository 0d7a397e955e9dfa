/* Scenario set-up as sim_run does it, and the offline reference tick loop. */
#include "lcm/lcm_ref.h"

#include <math.h>
#include <string.h>

int64_t vlcm_n_ticks(const sim_preset_t *preset, double duration_s)
{
    return (int64_t)llround(duration_s * (double)preset->imu_rate_hz);
}

vpms_status_t vlcm_ref_init(vlcm_ref_t *r, const sim_preset_t *preset, uint64_t seed,
                            double duration_s, double hp_corner_hz, vpms_correction_t correction)
{
    if (r == NULL || preset == NULL) {
        return VPMS_E_NULL;
    }
    if (preset->imu_rate_hz == 0u || 1000000u % preset->imu_rate_hz != 0u || !(duration_s > 0.0)) {
        return VPMS_E_CONFIG;
    }
    memset(r, 0, sizeof *r);
    vpms_status_t st =
        sim_scenario_setup(&r->sc, preset, seed, hp_corner_hz, correction, &r->cfg, &r->sys);
    if (st != VPMS_OK) {
        return st;
    }
    r->period_us = (int64_t)(1000000u / preset->imu_rate_hz);
    r->n_ticks = vlcm_n_ticks(preset, duration_s);
    r->k = 0;
    return sim_port_init(&r->port, &r->sc, r->n_ticks * r->period_us, &r->hal);
}

vpms_status_t vlcm_ref_step(vlcm_ref_t *r, vpms_output_t *out)
{
    if (r == NULL || out == NULL) {
        return VPMS_E_NULL;
    }
    if (r->k > r->n_ticks) {
        return VPMS_E_EMPTY;
    }
    sim_port_set_time(&r->port, r->k * r->period_us);
    const vpms_status_t st = vpms_run_tick(&r->sys, &r->hal, out);
    /* as sim_run: the truth is evaluated on the same scenario after each tick */
    sim_truth_t tr;
    (void)sim_truth_tick(&r->sc, r->k * r->period_us, &tr);
    ++r->k;
    return st;
}
