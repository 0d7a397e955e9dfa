/**
 * @file lcm_stream.h
 * @brief Stream a simulated scenario's sensor samples (and its truth) over
 *        LCM: what `vpms-sim --lcm URL [--speed X]` runs.
 *
 * The samples are exactly those the offline simulator's port (tools/sim/sim_port)
 * generates for the same (preset, seed, duration): every sensor on its own
 * grid from t = 0 to n_ticks * P. Messages go out tick by tick: at tick k
 * (t_k = k P) first IMU1 and IMU2 at t_k, then every DS and NS sample with
 * t <= t_k, then the truth of tick k. Each channel carries its own sequence
 * number, consecutive from 0. Pacing: tick k is published at wall time
 * start + t_k / speed (CLOCK_MONOTONIC, absolute sleeps, so no drift);
 * speed 0 = unpaced (bursts lose UDP datagrams: for memq:// and tests).
 */
#ifndef VPMS_PORT_LCM_STREAM_H
#define VPMS_PORT_LCM_STREAM_H

#include <stdint.h>

#include <lcm/lcm.h>

#include "lcm/lcm_port.h"
#include "sim/scenario.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    const sim_preset_t *preset;  /**< default paper */
    uint64_t seed;               /**< default 1 */
    double duration_s;           /**< default 30 */
    double hp_corner_hz;         /**< default 0.1 (only affects the truth's dynamic displacement) */
    double speed;                /**< x real time; default 1; 0 = unpaced */
    int truth;                   /**< publish the truth (default 1) */
    const char *prefix;          /**< channel prefix, default "VPMS_" */
    int progress;                /**< 1: a line on stderr every 10 simulated s */
} vlcm_stream_config_t;

enum { VLCM_STREAM_TRUTH = 4, VLCM_STREAM_N = 5 };

typedef struct {
    uint64_t sent[VLCM_STREAM_N];  /**< messages published: IMU1, IMU2, DS, NS, truth */
    uint64_t publish_errors;       /**< lcm_publish calls that failed */
    int64_t ticks;                 /**< ticks streamed */
    double wall_s;                 /**< wall time of the stream */
    int64_t max_lag_us;            /**< worst lateness of a tick against its pace */
} vlcm_stream_result_t;

typedef struct {
    vlcm_stream_config_t cfg;
    sim_scenario_t sc;
    vlcm_channels_t ch;
    char truth_ch[64];
    int64_t tick_us, n_ticks, end_us, k;
    int64_t period_us[VLCM_N_SENSORS];
    int64_t next_i[VLCM_N_SENSORS];     /**< index of the next sample per sensor */
    vlcm_stream_result_t res;
} vlcm_stream_t;

void vlcm_stream_config_default(vlcm_stream_config_t *c);

/** @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (rates, duration, speed < 0);
 *          the scenario's status. */
vpms_status_t vlcm_stream_init(vlcm_stream_t *s, const vlcm_stream_config_t *c);

/**
 * Publish the messages of the next tick (no pacing).
 * @return VPMS_OK; VPMS_E_EMPTY after the last tick; a scenario status.
 */
vpms_status_t vlcm_stream_tick(vlcm_stream_t *s, lcm_t *lcm);

/** The whole stream, paced. @return as vlcm_stream_init / vlcm_stream_tick. */
vpms_status_t vlcm_stream_run(lcm_t *lcm, const vlcm_stream_config_t *c, vlcm_stream_result_t *r);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_PORT_LCM_STREAM_H */
