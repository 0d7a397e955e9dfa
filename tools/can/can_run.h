/**
 * @file can_run.h
 * @brief The consumer side of issue 7: the scenario's configuration and initial
 *        alignment (same preset and seed as the producer), the library ticked in
 *        lockstep with the CAN data (port/socketcan/can_runner.h), a digest of
 *        every output, and the same digest from the offline run for comparison.
 */
#ifndef VPMS_TOOLS_CAN_RUN_H
#define VPMS_TOOLS_CAN_RUN_H

#include <stdint.h>
#include <stdio.h>

#include "sim/scenario.h"
#include "socketcan/can_runner.h"

typedef struct {
    const sim_preset_t *preset;
    uint64_t seed;
    double duration_s;
    int stall_timeout_ms;     /**< strict lockstep timeout (default 5000) */
    int64_t rt_budget_us;     /**< > 0: real-time deadlines instead */
    uint32_t rt_slow;         /**< real time slowed down this many times (can_runner_config_t) */
    int publish_outputs;      /**< output frames on the bus (default 1) */
    double judge_from_s, judge_to_s; /**< accuracy window of can_judge_t (data time, s);
                                          both 0: the last 2 s of the run */
    FILE *csv;                /**< monitor: every decoded output as a CSV row (NULL: none) */
} can_run_opts_t;

/**
 * The outputs judged against the scenario's truth at each filter update, by what
 * they say of themselves (issue 10): a real-time run under load coasts on late
 * samples now and then, and those outputs are flagged, so accuracy is judged on
 * the outputs flagged valid. valid_beyond counts valid outputs whose
 * displacement error exceeds 5 sigma on an axis (the core's rule: must stay 0);
 * recovered_us is the first valid output once the bus came back
 * (can_judge_back); the window RMS is over the valid outputs in [from, to].
 */
typedef struct {
    int64_t from_us, to_us;
    uint64_t judged, valid, valid_beyond;
    double worst_ratio;       /**< largest |error| / sigma of a valid output, any axis */
    int back_pending;
    int64_t back_us;          /**< first output after the bus came back (INT64_MIN: never) */
    int64_t recovered_us;     /**< first valid output at or after back_us (INT64_MIN: none) */
    uint64_t win_n, win_valid;
    double win_err2[3];
    double win_rms_max;       /**< worst-axis RMS over the window's valid outputs (m; NaN: none) */
} can_judge_t;

void can_judge_init(can_judge_t *j, const can_run_opts_t *o);
/** The bus came back: the next output judged marks back_us. */
void can_judge_back(can_judge_t *j);
/** Judge one output against the truth (the scenario of the same preset and seed). */
void can_judge_add(can_judge_t *j, const vpms_output_t *out, const sim_truth_t *tr);
/** Close the window RMS. */
void can_judge_finish(can_judge_t *j);

typedef struct {
    uint64_t ticks;
    uint64_t digest;          /**< FNV-1a over every tick's output (see can_run_digest) */
    uint32_t step_errors;
    uint32_t ph[VPMS_CAN_N_PH];
    uint32_t sensor_fault, tx_failed, queue_full;
    uint64_t samples;
    int64_t gap_max_us[CAN_N_S];
    vpms_sensor_health_t health[VPMS_N_SENSORS];
    vpms_output_t last;
    /** Total displacement error against the scenario's truth (the consumer knows the
     *  preset and seed): RMS per axis over the last second of the run, and its
     *  largest axis; m, IMU1 axes. Accuracy after a fault, not only counters. */
    double disp_err_rms_last1s_m[3];
    double disp_err_max_m;
    can_judge_t judge;        /**< every filter update's output (the consumer's own view) */
    uint64_t monitor_sets;    /**< monitor: complete output sets decoded from the bus */
    uint64_t monitor_status_mismatch; /**< monitor: frames whose FAULT bit disagrees with valid */
    uint64_t monitor_lost;    /**< monitor: output frames lost (E2E counter jumps) */
} can_run_result_t;

void can_run_opts_default(can_run_opts_t *o);

/** Fold one output into a digest: t_us, tick, filter_updated and every field from
 *  disp_body1_m to the end (all doubles and health counters, no padding). */
uint64_t can_run_digest(uint64_t h, const vpms_output_t *out);

/** The offline run of the scenario (simulator HAL). @return VPMS_OK or a setup status. */
vpms_status_t can_run_offline(const can_run_opts_t *o, can_run_result_t *res);

/** The same scenario with the sensors from bus (lockstep). chain/chain_ctx: an extra
 *  publisher (e.g. LCM) or NULL. @return VPMS_OK or a setup status. */
vpms_status_t can_run_bus(const can_run_opts_t *o, const can_bus_t *bus,
                          void (*chain)(void *ctx, const vpms_output_t *out), void *chain_ctx,
                          can_run_result_t *res);

/** can_run_bus on SocketCAN interface iface. @return 0 ok, 1 error (message on log). */
int can_run_socket(const char *iface, const can_run_opts_t *o, can_run_result_t *res, FILE *log);

/** A monitor on interface iface: decodes the output frames of the vpms computer
 *  (vpms_can_decode_output) and judges them against the truth of the same preset and
 *  seed, as a recorder or ground station on the bus would (res->judge, monitor_*).
 *  Ends after the output of the run's last filter update or 3 s without one.
 *  @return 0 ok, 1 error (message on log). */
int can_run_monitor(const char *iface, const can_run_opts_t *o, can_run_result_t *res, FILE *log);

/** CSV of outputs decoded from the bus: vpms-log2csv's outputs.csv columns up to
 *  vel_sigma (same names, %.9g; acc_sigma is not on the bus), then vel_rel, acc_rel
 *  and their sigmas, valid, integrity (hex VPMS_INV_* bits), ds_age_s. */
void can_run_csv_header(FILE *f);
void can_run_csv_row(FILE *f, const vpms_output_t *o);

/** One "RESULT key=value ..." line (the QEMU test parses it). */
void can_run_print(FILE *f, const char *tag, const can_run_result_t *res);

/** The monitor's "RESULT monitor ..." line. */
void can_run_print_monitor(FILE *f, const can_run_result_t *res);

#endif /* VPMS_TOOLS_CAN_RUN_H */
