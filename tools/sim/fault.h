/**
 * @file fault.h
 * @brief Fault injection (issue 10): a HAL wrapper that corrupts the sample
 *        stream between the sensor models (port/sim) and the library's pushes.
 *
 * A fault is written KIND:T0:DUR[:ARG] (seconds of simulated time; ARG as
 * documented per kind, sim_fault_help). It acts on the samples whose TRUE
 * time t lies in [T0, T0 + DUR); with DUR = 0 on the first sample at or after
 * T0 only (one sample). "Lasting" kinds act on every sample from T0 on (DUR is
 * ignored). Samples are still delivered when their true time is due (the
 * window vpms_run_tick asks for), whatever time stamp the fault writes into
 * them: a shifted stamp is data, not a scheduling change. The truth is never
 * touched: the fault is in the data, not in the aircraft.
 *
 * Deterministic: random choices (ds_outlier) come from an rng seeded with the
 * run's seed, one draw per DS sample in the window.
 */
#ifndef VPMS_SIM_FAULT_H
#define VPMS_SIM_FAULT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "vpms/hal.h"
#include "sim/rng.h"
#include "sim/scenario.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    SIM_FAULT_IMU2_GAP = 0,
    SIM_FAULT_IMU1_GAP,
    SIM_FAULT_IMU2_NAN,
    SIM_FAULT_IMU1_NAN,
    SIM_FAULT_IMU2_STUCK,
    SIM_FAULT_IMU1_STUCK,
    SIM_FAULT_NS_STEP,
    SIM_FAULT_CLOCK_STEP,
    SIM_FAULT_FUTURE_STAMP,
    SIM_FAULT_ALL_NAN,
    SIM_FAULT_DS_OUTLIER,
    SIM_FAULT_DS_DROPOUT,
    SIM_FAULT_NS_SPIKE,
    SIM_FAULT_NS_DROPOUT,
    SIM_FAULT_N_KINDS
} sim_fault_kind_t;

#define SIM_MAX_FAULTS 16

typedef struct {
    sim_fault_kind_t kind;
    double t0_s;
    double dur_s;
    double arg;          /**< the kind's argument (its default when not given) */
    double arg2;         /**< ds_outlier: size in DS white sigmas (ARG = FRACTION/SIZE) */
} sim_fault_t;

/** Kind name ("imu2_gap", ...) or "?" */
const char *sim_fault_name(sim_fault_kind_t k);

/** 1 for the kinds that last from T0 on (ns_step, clock_step). */
int sim_fault_lasting(sim_fault_kind_t k);

/** 1 for the kinds a single IMU sample stream is affected by (gap/nan/stuck). */
int sim_fault_is_imu(sim_fault_kind_t k);

/**
 * Parse KIND:T0:DUR[:ARG]. @return 1 on success, 0 (f untouched, a message in
 * err) on an unknown kind, a bad number, T0 < 0, DUR < 0 or a bad ARG.
 */
int sim_fault_parse(const char *spec, sim_fault_t *f, char *err, size_t errlen);

/** Write the spec back (round-trips through sim_fault_parse). */
void sim_fault_format(const sim_fault_t *f, char *buf, size_t len);

/** Print the list of kinds with their meaning and ARG (for --help). */
void sim_fault_help(FILE *out);

/** Time (s) from which a run should have recovered: T0 + DUR, or T0 for a
 *  lasting kind. */
double sim_fault_anchor_s(const sim_fault_t *f);

/** Wrapper state. Bound to one inner HAL (copied) for one run. */
typedef struct {
    vpms_hal_t inner;
    const sim_preset_t *preset;
    sim_fault_t f[SIM_MAX_FAULTS];
    unsigned n;
    unsigned done_once[SIM_MAX_FAULTS]; /**< DUR = 0 kinds: the sample was hit */
    uint64_t injected[SIM_MAX_FAULTS];  /**< samples affected, per fault */
    int have_last[VPMS_N_IMU];
    vpms_imu_sample_t last_imu[VPMS_N_IMU]; /**< last sample delivered unfaulted */
    int stuck_have[SIM_MAX_FAULTS];
    vpms_imu_sample_t stuck[SIM_MAX_FAULTS];
    rng_t rng;
} sim_fault_hal_t;

/**
 * Wrap inner: *hal reads through fh, which applies the faults. fh must outlive
 * hal. n = 0 is allowed (a pass-through).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (n > SIM_MAX_FAULTS).
 */
vpms_status_t sim_fault_hal_init(sim_fault_hal_t *fh, const vpms_hal_t *inner,
                                 const sim_preset_t *preset, const sim_fault_t *faults,
                                 unsigned n, uint64_t seed, vpms_hal_t *hal);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_SIM_FAULT_H */
