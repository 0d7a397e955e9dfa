/**
 * @file judge.h
 * @brief How a fault run is judged against its fault-free reference (issue 10):
 *        the one definition of "wrong while valid", "valid again", the error
 *        bound and the recovery time, shared by both fault harnesses
 *        (tools/faults/vpms-faults.c, make faults; test/test_faults.c,
 *        make check and make integrity-campaign).
 *
 * A trace is the output at every filter update of one run: the total
 * displacement error e = disp_body1 - truth (IMU1 axes), its sigma and the
 * integrity bits. The fault run and its reference (same preset and seed, no
 * fault) have the same update grid: update k of one is update k of the other.
 *
 *  - wrong:      some value non-finite, or |e| > 5 sigma on an axis.
 *  - valid:      integrity == 0 (what firmware uses; a valid update must not
 *                be wrong).
 *  - available:  integrity has no bit but VPMS_INV_SUSPECT. SUSPECT is a
 *                per-epoch 3-sigma innovation test: it fires on about 1 % of
 *                the fault-free epochs, so "valid again" after a fault means
 *                available (a SUSPECT epoch still counts as not valid for the
 *                "wrong while valid" rule).
 *  - bound(t):   2 x max(RMS of the reference's e over [T0, end], RMS of the
 *                reference's e over the 1 s ending at t), per axis. The second
 *                term keeps the reference within its own bound where its error
 *                drifts (a slow DS-bias error of a few mm).
 *  - recovery:   the time from the anchor (the fault's end, or the start of a
 *                lasting step) to the first update from which every update up
 *                to the end of the trace is available and has the 1 s RMS of e
 *                within bound(t) on every axis; -1 when the last update is not.
 */
#ifndef VPMS_SIM_JUDGE_H
#define VPMS_SIM_JUDGE_H

#include <stddef.h>
#include <stdint.h>

#include "vpms/vpms.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double t_s;
    double e_m[3];        /**< disp_body1 - truth, m (IMU1 axes); INFINITY if not finite */
    double sigma_m[3];    /**< disp_sigma */
    uint32_t integrity;   /**< VPMS_INV_* of the output */
    int finite;           /**< every output value finite */
} sim_judge_upd_t;

/** Fill one update from an output and the truth's displacement at its tick. */
void sim_judge_record(const vpms_output_t *out, const double truth_disp_body1_m[3],
                      sim_judge_upd_t *u);

/** 1 when the update is non-finite or |e| > 5 sigma on some axis. */
int sim_judge_wrong(const sim_judge_upd_t *u);

/** 1 when the update is valid (integrity == 0). */
int sim_judge_valid(const sim_judge_upd_t *u);

/** 1 when the update is valid but for the per-epoch SUSPECT bit. */
int sim_judge_available(const sim_judge_upd_t *u);

/** RMS of axis i of e over the updates in (t_k - 1 s, t_k]. */
double sim_judge_rms1s(const sim_judge_upd_t *u, size_t k, int i);

/** The global part of the bound: 2 x RMS of the reference's e over t >= t0_s. */
void sim_judge_global_bound(const sim_judge_upd_t *ref, size_t n_ref, double t0_s, double g[3]);

/** bound(t_k) on axis i (g from sim_judge_global_bound; k beyond the reference: g). */
double sim_judge_bound(const sim_judge_upd_t *ref, size_t n_ref, const double g[3], size_t k,
                       int i);

/** Recovery time after anchor_s, s (-1: not recovered at the end of the trace). */
double sim_judge_recovery_s(const sim_judge_upd_t *run, size_t n, const sim_judge_upd_t *ref,
                            size_t n_ref, const double g[3], double anchor_s);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_SIM_JUDGE_H */
