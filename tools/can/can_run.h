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
    int publish_outputs;      /**< output frames on the bus (default 1) */
} can_run_opts_t;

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

/** One "RESULT key=value ..." line (the QEMU test parses it). */
void can_run_print(FILE *f, const char *tag, const can_run_result_t *res);

#endif /* VPMS_TOOLS_CAN_RUN_H */
