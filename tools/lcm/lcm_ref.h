/**
 * @file lcm_ref.h
 * @brief The scenario set-up shared by the LCM tools and the offline
 *        reference run they are compared with (no LCM here).
 *
 * The set-up is sim_scenario_setup (tools/sim/scenario.h). vlcm_ref_* is
 * sim_run's tick loop without the statistics: ticks k = 0 .. n_ticks with
 * n_ticks = llround(duration_s * imu_rate_hz), sensors up to n_ticks * P.
 */
#ifndef VPMS_PORT_LCM_REF_H
#define VPMS_PORT_LCM_REF_H

#include <stdint.h>

#include "vpms/hal.h"
#include "sim/scenario.h"
#include "sim/sim_port.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Number of the last tick of a run of duration_s (ticks 0..n run). */
int64_t vlcm_n_ticks(const sim_preset_t *preset, double duration_s);

typedef struct {
    sim_scenario_t sc;
    sim_port_t port;
    vpms_hal_t hal;
    vpms_t sys;
    vpms_config_t cfg;
    int64_t period_us, n_ticks, k;
} vlcm_ref_t;

/** Start an offline run (the reference). @return as sim_scenario_setup. */
vpms_status_t vlcm_ref_init(vlcm_ref_t *r, const sim_preset_t *preset, uint64_t seed,
                            double duration_s, double hp_corner_hz, vpms_correction_t correction);

/**
 * Run the next tick into out.
 * @return VPMS_E_EMPTY after the last tick; else the status of vpms_run_tick.
 */
vpms_status_t vlcm_ref_step(vlcm_ref_t *r, vpms_output_t *out);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_PORT_LCM_REF_H */
