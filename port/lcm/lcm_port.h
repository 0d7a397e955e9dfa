/**
 * @file lcm_port.h
 * @brief The HAL (vpms/hal.h) over LCM: subscribes to the four sensor
 *        channels, queues the decoded samples, publishes outputs and health.
 *
 * Receive path (inside lcm_handle): every message on a sensor channel is
 * counted, decoded (a failure -- truncated, wrong fingerprint -- is counted and
 * dropped), checked (NaN/Inf field, nonzero status word, wrong sensor id:
 * counted and dropped before the library sees it), sequence-checked (per
 * sensor, consecutive from 0: missing numbers are counted as gaps and the
 * sample is kept; a duplicate or older number is counted and dropped), then
 * queued. The library's own checks (range, time order, lateness) still run on
 * what is delivered and are counted in its health: nothing is hidden.
 *
 * Lockstep: vlcm_port_wait_tick() blocks until every sensor's samples due for
 * the next tick have arrived. A sensor is "ready" for a due time D when its
 * newest queued sample time t satisfies t + period > D (its next sample is
 * after D), so the tick runs as soon as its last sample arrives. The library
 * is therefore fed exactly the samples the offline simulator's port feeds it
 * (every sample with t <= t_k + P - P/2 - 1 us, see vpms_run_tick), whatever
 * the network timing, and a replay is deterministic. When a sensor is not
 * ready within the timeout the tick runs without it: counted in timeouts
 * (and by the library as missing; a sample that comes later is counted late).
 *
 * Channels: defaults VPMS_IMU1, VPMS_IMU2, VPMS_DS, VPMS_NS, VPMS_OUTPUT,
 * VPMS_HEALTH, VPMS_MODES (the attached modal tracker's figures at each new
 * solve; nothing when none is attached) (a prefix replaces "VPMS_"). A NULL sensor channel = absent.
 */
#ifndef VPMS_PORT_LCM_PORT_H
#define VPMS_PORT_LCM_PORT_H

#include <stdint.h>

#include <lcm/lcm.h>

#include "vpms/hal.h"
#include "lcm/lcm_msgs.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Port queue per sensor (samples waiting for their tick). */
#define VLCM_RING 8192
/** LCM subscription queue per channel (LCM's default of 30 drops at 1 kHz). */
#define VLCM_LCM_QUEUE 10000
/** Arrival times kept per tick for the latency figures. */
#define VLCM_MAX_TICK_ARRIVALS 64

typedef struct {
    char name[7][64];   /**< IMU1, IMU2, DS, NS, OUTPUT, HEALTH, MODES; "" = not used */
} vlcm_channels_t;

/** Channel names PREFIX + {IMU1, IMU2, DS, NS, OUTPUT, HEALTH, MODES}; prefix NULL = "VPMS_". */
void vlcm_channels_default(vlcm_channels_t *ch, const char *prefix);

typedef struct {
    union {
        vpms_imu_sample_t imu;
        vpms_ds_sample_t ds;
        vpms_ns_sample_t ns;
    } s;                     /**< the member of the ring's sensor type */
    int64_t recv_utime;      /**< LCM receive time, us (CLOCK_REALTIME) */
} vlcm_slot_t;

typedef struct vlcm_port vlcm_port_t;

typedef struct {
    vlcm_port_t *port;
    int sensor;
} vlcm_sub_ctx_t;

struct vlcm_port {
    lcm_t *lcm;
    vlcm_channels_t ch;
    lcm_subscription_t *sub[VLCM_N_SENSORS];
    vlcm_sub_ctx_t sub_ctx[VLCM_N_SENSORS];
    int64_t period_us[VLCM_N_SENSORS];
    /* rings */
    vlcm_slot_t ring[VLCM_N_SENSORS][VLCM_RING];
    uint32_t head[VLCM_N_SENSORS], count[VLCM_N_SENSORS];
    /* sequence and readiness */
    int64_t next_seq[VLCM_N_SENSORS];   /**< expected next sequence number */
    int seen[VLCM_N_SENSORS];
    int64_t newest_t_us[VLCM_N_SENSORS];
    vlcm_counters_t cnt[VLCM_N_SENSORS];
    /* publication */
    uint32_t output_every;              /**< publish every N-th tick's output (>= 1) */
    uint32_t health_every;              /**< health every N-th tick (0 = never) */
    int64_t out_seq, health_seq, modes_seq;
    uint64_t ticks_published;
    int64_t last_publish_utime;         /**< CLOCK_REALTIME us after the last publish */
    /* arrivals of the samples delivered since vlcm_port_tick_begin (latency) */
    int64_t tick_arrival_us[VLCM_MAX_TICK_ARRIVALS];
    uint32_t n_tick_arrivals;
    int64_t last_rx_mono_us;            /**< CLOCK_MONOTONIC us of the last message */
    uint64_t messages;                  /**< every message handled on a sensor channel */
};

/**
 * Subscribe to the sensor channels and fill hal. Sensor periods come from
 * cfg (IMUs at imu_rate_hz, DS ds_rate_hz, NS ns_rate_hz).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (a rate does not divide 1 s in
 *         us); VPMS_E_STATE (LCM refused a subscription).
 */
vpms_status_t vlcm_port_init(vlcm_port_t *p, lcm_t *lcm, const vlcm_channels_t *ch,
                             const vpms_config_t *cfg, vpms_hal_t *hal);

/** Unsubscribe (the lcm_t stays the caller's). */
void vlcm_port_close(vlcm_port_t *p);

/** 1 when every present sensor's samples due by due_us have arrived. */
int vlcm_port_ready(const vlcm_port_t *p, int64_t due_us);

/** Due time of the tick vpms_step processes next (as vpms_run_tick computes it). */
int64_t vlcm_port_due_us(const vpms_t *sys, const vpms_config_t *cfg);

/**
 * Handle LCM messages until the port is ready for due_us.
 * @param timeout_ms  wall-clock wait before the tick runs without the
 *                    missing sensors (counted in timeouts); < 0 = forever.
 * @return VPMS_OK (ready); VPMS_E_TIME (timed out: counted);
 *         VPMS_E_EMPTY (LCM reported end of stream / error: nothing counted).
 */
vpms_status_t vlcm_port_wait_tick(vlcm_port_t *p, int64_t due_us, int timeout_ms);

/** Forget the arrival times of the previous tick (call before vpms_run_tick). */
void vlcm_port_tick_begin(vlcm_port_t *p);

/** Publish a health message (every health_every-th call's tick). */
void vlcm_port_publish_health(vlcm_port_t *p, const vpms_output_t *out, vpms_status_t step);

/** CLOCK_REALTIME / CLOCK_MONOTONIC in microseconds. */
int64_t vlcm_realtime_us(void);
int64_t vlcm_monotonic_us(void);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_PORT_LCM_PORT_H */
