/**
 * @file can_runner.h
 * @brief Lockstep HAL port over a CAN bus (issue 7): sensor frames in, the
 *        library ticked in step with the DATA, outputs and flow control out.
 *
 * The bus is abstract (can_bus_t: SocketCAN in can_socket.h, an in-memory
 * loopback in tests and the benchmark), so this file has no Linux dependency.
 *
 * Lockstep: before tick k (time t_k) the runner reads the bus until, for every
 * sensor with period P, the next sample it expects (last received + P) is after
 * due = t_k + P_imu - P_imu/2 - 1 (exactly the window vpms_run_tick hands out),
 * or a deadline passes; a sensor still short then has its due samples declared
 * missing (counted as VPMS_CAN_PH_TIMEOUT; the core counts the tick's missing
 * sample too). The library sees the sensors' own time stamps, never the
 * receive time, so a CAN replay gives the offline run bit for bit.
 * Deadline: strict (stall_timeout_ms after the last received frame or the
 * last deadline; after 10 deadlines in a row without a frame the source is
 * taken as gone and ticks no longer wait; for replays and tests) or real time (rt_budget_us after the tick's wall time,
 * the wall clock locked to the data by the first IMU1 sample; at the deadline the
 * frames the socket already holds are taken first: they came in time).
 * Kernel receive time stamps feed the latency health (max inter-arrival gap).
 */
#ifndef VPMS_PORT_CAN_RUNNER_H
#define VPMS_PORT_CAN_RUNNER_H

#include <stdint.h>

#include "vpms/cancodec.h"
#include "vpms/hal.h"
#include "vpms/vpms.h"

#ifdef __cplusplus
extern "C" {
#endif

/** recv() results */
enum { CAN_BUS_TIMEOUT = 0, CAN_BUS_FRAME = 1, CAN_BUS_RESYNC = 2, CAN_BUS_ERROR = -1 };

typedef struct {
    void *ctx;
    /** Wait at most timeout_ms (0: poll) for one of our frames. Returns CAN_BUS_FRAME
     *  (*f, *rx_ns = kernel receive time in ns or 0), CAN_BUS_TIMEOUT, CAN_BUS_RESYNC
     *  (the link came back: counters must re-synchronise), CAN_BUS_ERROR. */
    int (*recv)(void *ctx, vpms_can_frame_t *f, int64_t *rx_ns, int timeout_ms);
    /** Send one frame; 0 ok, -1 failed (dropped). May be NULL (receive only). */
    int (*send)(void *ctx, const vpms_can_frame_t *f);
    /** Add the bus-level counters (VPMS_CAN_PH_BUS_OFF..RECONNECT) into ph. May be NULL. */
    void (*counters)(void *ctx, uint32_t ph[VPMS_CAN_N_PH]);
    /** Monotonic wall clock in ns. */
    int64_t (*wall_ns)(void *ctx);
} can_bus_t;

#ifndef CAN_RUNNER_QLEN
#define CAN_RUNNER_QLEN 256
#endif

enum { CAN_S_IMU1 = 0, CAN_S_IMU2, CAN_S_DS, CAN_S_NS, CAN_N_S };

typedef struct {
    int64_t period_us[CAN_N_S];  /**< sensor sample periods; 0 = absent */
    int64_t t_first_us;          /**< first sample time of every sensor (cfg.t0_us) */
    int stall_timeout_ms;        /**< strict lockstep: give up this long after the last frame */
    int64_t rt_budget_us;        /**< > 0: real-time deadline = tick wall time + this */
    uint32_t rt_slow;            /**< real time slowed down: 1 s of data per rt_slow s of wall
                                      time (a producer paced alike); 0 or 1: true real time */
    uint32_t flow_every;         /**< send a FLOW frame every N ticks (0: never) */
    int publish_outputs;         /**< 1: output frames on the bus at each filter update */
    uint32_t health_every;       /**< health PDUs every N filter updates (0: never) */
    int classic_out;             /**< outputs as classic frames */
} can_runner_config_t;

typedef struct {
    vpms_imu_sample_t imu[CAN_RUNNER_QLEN];
    vpms_ds_sample_t ds[CAN_RUNNER_QLEN];
    vpms_ns_sample_t ns[CAN_RUNNER_QLEN];
    unsigned head, count;
} can_queue_t;

typedef struct {
    can_runner_config_t cfg;
    can_bus_t bus;
    vpms_can_rx_t rx;
    vpms_can_tx_t tx;
    can_queue_t q[CAN_N_S];
    int64_t t_next_us[CAN_N_S];   /**< next sample time expected per sensor */
    int64_t rx_last_ns[CAN_N_S];  /**< kernel receive time of the last sample */
    int64_t gap_max_ns[CAN_N_S];  /**< largest receive gap seen (latency health) */
    int64_t wall0_ns;             /**< real-time mode: wall time of t = 0 (0: not locked) */
    int64_t last_frame_wall_ns;   /**< last frame or last deadline (strict mode's reference) */
    uint32_t deadlines_in_row;    /**< >= 10: the source is gone, stop waiting */
    int64_t last_done_t_us;       /**< time of the last tick processed (FLOW re-sent on idle) */
    uint32_t timeout_missing;     /**< samples declared missing after the deadline */
    uint32_t queue_full;          /**< samples dropped: runner queue full */
    uint32_t sensor_fault;        /**< samples with VPMS_CAN_STATUS_FAULT, not used */
    uint32_t tx_failed;           /**< our frames the bus refused */
    uint32_t updates;             /**< filter updates published */
    uint64_t ticks;
    uint64_t samples_in;
    vpms_output_t last_out;
    /* chained publisher (another port, e.g. LCM): called after ours */
    void (*next_publish)(void *ctx, const vpms_output_t *out);
    void *next_ctx;
} can_runner_t;

/** Defaults: periods from cfg (IMU, DS, NS rates), t0 from cfg, strict lockstep
 *  with a 5 s stall timeout, FLOW every 10 ticks, outputs on, health every 10. */
void can_runner_config_default(can_runner_config_t *rc, const vpms_config_t *cfg);

/**
 * Bind a runner to a bus and fill hal (read_* from the runner's queues, publish
 * = output frames on the bus then the chained publisher, now_us = wall clock).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (a negative period, no IMU1).
 */
vpms_status_t can_runner_init(can_runner_t *r, const can_runner_config_t *rc, const can_bus_t *bus,
                              vpms_hal_t *hal);

/** Chain a second publisher (e.g. the LCM port's) after the CAN one. */
void can_runner_chain(can_runner_t *r, void (*publish)(void *ctx, const vpms_output_t *out),
                      void *ctx);

/**
 * Receive until every sensor's samples due by due_us are in (see file comment)
 * or the deadline passes.
 * @return VPMS_OK (all in); VPMS_E_EMPTY (deadline: the short sensors'
 *         samples declared missing and counted); VPMS_E_NULL.
 */
vpms_status_t can_runner_wait(can_runner_t *r, int64_t due_us);

/** Drain whatever the bus holds now without waiting (frames decoded and queued). */
void can_runner_poll(can_runner_t *r);

/**
 * One lockstep tick: can_runner_wait for the next tick's window, vpms_run_tick
 * through hal, a FLOW frame every flow_every ticks.
 * @return the status of vpms_run_tick; VPMS_E_NULL.
 */
vpms_status_t can_runner_tick(can_runner_t *r, vpms_t *sys, const vpms_hal_t *hal,
                              vpms_output_t *out);

/** Port health (VPMS_CAN_PH_*): the codec's E2E totals, the runner's timeouts,
 *  the bus counters. */
void can_runner_health(const can_runner_t *r, uint32_t ph[VPMS_CAN_N_PH]);

/** Send the FLOW frame for the tick at t_us (the producer's flow control; also
 *  re-sent with the last processed tick whenever a wait idles 100 ms, so a
 *  producer started late or a FLOW lost on the bus does not stall the pair). */
void can_runner_send_flow(can_runner_t *r, int64_t t_us);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_PORT_CAN_RUNNER_H */
