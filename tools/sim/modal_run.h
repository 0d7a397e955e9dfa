/**
 * @file modal_run.h
 * @brief One modal-tracker run on the modal wing model (tests, Monte Carlo,
 *        bench; host only): tools/sim/modes at 1 kHz -> vpms_modal, the
 *        estimates matched to the truth.
 */
#ifndef VPMS_SIM_MODAL_RUN_H
#define VPMS_SIM_MODAL_RUN_H

#include <stdio.h>

#include "modes.h"
#include "vpms/modal.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    sim_modes_cfg_t sim;      /**< modes, rate (the tracker's rate_hz must match), seed */
    double duration_s;        /**< run length (s) */
    double noise_m;           /**< white measurement noise per axis (m, 1 sigma; 0: none) */
    int watch;                /**< truth mode whose warning is timed (-1: none) */
    FILE *csv;                /**< every 0.5 s one row per truth mode (header first), or NULL:
                                   t_s,mode,freq_true_hz,damping_true,freq_hz,freq_sigma_hz,
                                   damping,damping_sigma,trend_per_s,projected_damping,flags */
} modal_case_t;

typedef struct {
    vpms_modal_report_t rep;          /**< final report */
    int match[SIM_MODES_MAX];         /**< report slot nearest each truth mode within 5 %, or -1 */
    double f_err_rel[SIM_MODES_MAX];  /**< (f - f_true) / f_true */
    double z_err[SIM_MODES_MAX];      /**< zeta - zeta_true (at the end) */
    double f_norm[SIM_MODES_MAX];     /**< frequency error / sigma */
    double z_norm[SIM_MODES_MAX];     /**< damping error / sigma */
    double dir_dot[SIM_MODES_MAX];    /**< |estimated . true direction| */
    double t_warn_watch;              /**< first warning on the watched mode (s), -1: none */
    double zeta_at_warn;              /**< its true damping then */
    double t_warn_other;              /**< first warning on any other mode (s), -1: none */
    unsigned n_close;                 /**< modes flagged CLOSE at the end */
} modal_result_t;

/** Run; the report is polled every 0.1 s for warnings. Returns 0, or -1 on a
 *  bad case or tracker configuration. */
int modal_run(const modal_case_t *c, const vpms_modal_config_t *cfg, vpms_modal_t *work,
              modal_result_t *res);

/** Tracker configuration of the accuracy runs: defaults (no forgetting). */
void modal_accuracy_config(vpms_modal_config_t *cfg);

/** Tracker configuration of the flutter runs: defaults with correlation
 *  memory 30 s, no differencing (diff_order 0), trend memory 60 s, trend warning after 40 s of slot history,
 *  horizon 30 s, 1.5 sigma, threshold 1 %. */
void modal_flutter_config(vpms_modal_config_t *cfg);

/** The three-mode accuracy case (2.2 Hz 1.5 %, 5.5 Hz 3 %, 9.0 Hz 2 %) at 1 kHz. */
void modal_case_three(modal_case_t *c, uint64_t seed, double duration_s);

/** The flutter case: 2.5 Hz 2 %, 8 Hz watched mode with damping z0 -> z1 over
 *  0..120 s, 4.5 Hz 3 %. */
void modal_case_flutter(modal_case_t *c, uint64_t seed, double z0, double z1);

/** Two close modes: 5.0 and 5.25 Hz (5 % apart), 1 %, 3 mm each, different
 *  directions, 120 s. */
void modal_case_close(modal_case_t *c, uint64_t seed);

/** 1 if both close modes were found, distinct, within 1 % of their frequencies. */
int modal_close_apart(const modal_result_t *res);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_SIM_MODAL_RUN_H */
