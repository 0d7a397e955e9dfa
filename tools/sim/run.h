/**
 * @file run.h
 * @brief Monte Carlo driver of the scenario: the library fed through the
 *        simulated HAL (tools/sim/sim_port), errors against the truth, statistics.
 *
 * Run i uses seed sim_run_seed(seed, i) = seed + i. Statistics:
 *  - "last window" = the last `stat_window_s` (default 50 s) of each run,
 *    sampled at every filter update (100 Hz by default);
 *  - per-axis RMS per run, then the MEAN over runs (disp, dyn_disp, vel, acc);
 *  - bias errors: estimate - truth at the end of each run, RMS over runs
 *    (|error| for one run);
 *  - NEES: e^T P^-1 e of the 6-vector (disp, vel) error with the output's
 *    dispvel_cov, averaged over runs and the last window;
 *  - growth table: per-axis RMS over (T - 10 s, T] for T = 60, 120, ... s
 *    (every multiple of 60 s up to the duration), mean over runs.
 * The DS floor per axis is the mean over runs of |DS systematic error| in
 * IMU1 axes: what the total displacement error cannot beat.
 */
#ifndef VPMS_SIM_RUN_H
#define VPMS_SIM_RUN_H

#include <stdio.h>
#include <stdint.h>

#include "vpms/vpms.h"
#include "sim/scenario.h"
#include "sim/fault.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SIM_MAX_GROWTH 32

typedef struct {
    const sim_preset_t *preset;
    uint64_t seed;
    unsigned runs;
    double duration_s;
    vpms_correction_t correction;
    int split;                   /**< split scheduling: vpms_run_tick_split, then
                                      vpms_epoch right after (the filter task
                                      finishing within the tick) */
    double hp_corner_hz;         /**< dynamic-displacement corner (core and truth) */
    double stat_window_s;        /**< default 50 */
    FILE *errors_csv;            /**< run 0 errors at every filter update, or NULL */
    FILE *estimates_csv;         /**< run 0 bias estimates at 10 Hz, or NULL */
    int progress;                /**< 0 none; 1 "\\r" line on stderr each simulated
                                      second (a terminal); 2 a line every 30 s (a log) */
    const sim_fault_t *faults;   /**< injected between the sensor models and the pushes
                                      (sim/fault.h), every run; NULL/0: none */
    unsigned n_faults;
    /** Called at every filter update of every run (NULL: not called): the output
     *  and the truth of that tick, and the tick's vpms_run_tick status. */
    void (*update_hook)(void *ctx, unsigned run, const vpms_output_t *out,
                        const sim_truth_t *truth, vpms_status_t step_status);
    void *hook_ctx;
    /** Attach a modal tracker (vpms_attach_modal, modal.h defaults at the
     *  preset's rate) in every run; its final figures of run 0 go into
     *  summary.json's "modes". 0: none ("modes": []). */
    int modal;
    FILE *modes_csv;             /**< run 0: one row per held mode at each new solve, or NULL */
} sim_run_config_t;

typedef struct {
    double disp_rms_m[3], dyn_disp_rms_m[3], vel_rms_mps[3], acc_rms_mps2[3];
    double vel_rel_rms_mps[3], acc_rel_rms_mps2[3]; /**< airframe-relative outputs' errors */
    double vel_rel_gap_rms_mps[3]; /**< truth: RMS of eq. 8.2's velocity minus the
                                        airframe-relative one (how much they differ) */
    double acc_rel_gap_rms_mps2[3]; /**< the same for the acceleration */
    double disp_sigma_m[3];      /**< mean filter 1-sigma of disp over the window */
    double vel_sigma_mps[3];
    double ds_floor_m[3];        /**< mean |DS systematic| in IMU1 axes */
    double acc_bias_err_mps2[VPMS_N_IMU][3];
    double gyro_bias_err_degph[VPMS_N_IMU][3];
    double acc_bias_sigma_mps2[VPMS_N_IMU][3];   /**< filter sigma at the end, mean */
    double gyro_bias_sigma_degph[VPMS_N_IMU][3];
    double nees_mean;
    unsigned n_growth;
    double growth_t_s[SIM_MAX_GROWTH];
    double growth_disp_m[SIM_MAX_GROWTH][3];
    double growth_dyn_m[SIM_MAX_GROWTH][3];
    double growth_vel_mps[SIM_MAX_GROWTH][3];
    uint64_t ticks;              /**< ticks simulated (all runs) */
    uint32_t step_errors;        /**< vpms_run_tick calls that did not return OK */
    vpms_status_t first_error;   /**< first non-OK status (VPMS_OK if none) */
    vpms_sensor_health_t health[VPMS_N_SENSORS]; /**< run 0, at the end */
    vpms_config_t config0;       /**< the configuration of run 0 (echoed in summary.json) */
    uint64_t fault_injected[SIM_MAX_FAULTS];     /**< run 0: samples each fault hit */
    vpms_modal_output_t modal0;  /**< run 0: the output's modal block at the end */
} sim_run_result_t;

/** The preset's wing mode nearest f_hz within 10 % (the modal truth), or -1
 *  (also for p NULL). */
int sim_modal_truth(const sim_preset_t *p, double f_hz);

/** modes.csv (vpms-sim, vpms-log2csv): the header; then at each new solve one
 *  row per valid mode of mo at tick time t_us, with the truth of preset p
 *  (NaN when p is NULL or no wing mode is within 10 %). */
void sim_modes_csv_header(FILE *f);
void sim_modes_csv_rows(FILE *f, const sim_preset_t *p, int64_t t_us, const vpms_modal_output_t *mo);

/** NEES e^T P^-1 e of a 6-vector with a 6x6 symmetric positive definite P
 *  (Cholesky). @return 1, or 0 (out untouched) if P is not positive definite. */
int sim_nees6(const double e[6], const double p[6][6], double *out);

/** Fill the defaults: paper, seed 1, 1 run, 300 s, closed, 0.1 Hz, 50 s. */
void sim_run_config_default(sim_run_config_t *rc);

/**
 * Run the Monte Carlo.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (bad duration/runs/window or a
 *         configuration the library rejects); the status of a failing
 *         scenario or vpms_init call.
 */
vpms_status_t sim_run(const sim_run_config_t *rc, sim_run_result_t *res);

/**
 * Write summary.json: fixed key order and "%.9g" numbers, no timing, so the
 * same configuration gives byte-identical output. Bias keys without prefix are
 * IMU2's (the wing-tip unit of the paper's Figs. 4-5); imu1_* are IMU1's.
 * @return 1 on success, 0 on a NULL argument or a write error.
 */
int sim_write_summary(FILE *f, const sim_run_config_t *rc, const sim_run_result_t *res);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_SIM_RUN_H */
