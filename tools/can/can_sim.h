/**
 * @file can_sim.h
 * @brief The scenario's sensor frames on a CAN bus (issue 7): the producer
 *        behind `vpms-sim --can IFACE` / vpms-can-sim, with fault injection.
 *
 * Samples come from the simulator's own HAL port (tools/sim/sim_port) with exactly the
 * per-tick windows vpms_run_tick uses, so a consumer ticking in lockstep
 * (port/socketcan/can_runner.h) reproduces the offline run bit for bit.
 */
#ifndef VPMS_TOOLS_CAN_SIM_H
#define VPMS_TOOLS_CAN_SIM_H

#include <stdint.h>
#include <stdio.h>

#include "sim/fault.h"
#include "sim/scenario.h"
#include "sim/sim_port.h"
#include "socketcan/can_runner.h"
#include "vpms/cancodec.h"

typedef struct {
    const sim_preset_t *preset;
    uint64_t seed;
    double duration_s;
    int classic;              /**< classic CAN frames instead of CAN FD */
    int window_ticks;         /**< flow control: stay at most this many ticks ahead of the
                                   consumer's FLOW frames (0: none) */
    int realtime;             /**< pace the frames on the wall clock */
    uint32_t slow;            /**< realtime: 1 s of data per `slow` s of wall time (0, 1: real time) */
    unsigned fault_crc;       /**< corrupt the CRC of this many IMU1 frames */
    unsigned fault_repeat;    /**< send this many IMU2 frames twice (stale repetition) */
    int fault_errframes;      /**< inject bus-off, error-passive and overflow error frames */
    const sim_fault_t *faults;/**< sample faults (sim/fault.h) applied before encoding; the
                                   frames then carry them (NaN and stamps are sent bit-exact) */
    unsigned n_faults;
} can_sim_opts_t;

typedef struct {
    can_sim_opts_t o;
    sim_scenario_t sc;
    sim_port_t port;
    vpms_hal_t hal;
    sim_fault_hal_t fh;
    vpms_can_tx_t tx;
    int64_t k, n_ticks, period_us;
    uint64_t frames;
    unsigned crc_done, repeat_done;
} can_sim_t;

void can_sim_opts_default(can_sim_opts_t *o);

/** Build the scenario. @return VPMS_OK or the scenario's / port's status. */
vpms_status_t can_sim_init(can_sim_t *p, const can_sim_opts_t *o);

/** Frames of the next tick (every sample due by its window, faults applied) into buf.
 *  *t_us = the tick's time. @return frames written (0: none due or the scenario is
 *  over: p->k > p->n_ticks). */
size_t can_sim_next(can_sim_t *p, vpms_can_frame_t *buf, size_t max, int64_t *t_us);

/** Stream the whole scenario onto interface iface (SocketCAN). Progress and a
 *  closing "vpms-can-sim: ..." line on log. @return 0 ok, 1 error. */
int can_sim_stream(const char *iface, const can_sim_opts_t *o, FILE *log);

#endif /* VPMS_TOOLS_CAN_SIM_H */
