/**
 * @file ud_problem.h
 * @brief Test/bench only: random structured and dense time-update models for the
 *        UD filter, and their expansion into full Phi, Gamma, Q1.
 */
#ifndef VPMS_TEST_UD_PROBLEM_H
#define VPMS_TEST_UD_PROBLEM_H

#include <stddef.h>

#include "rng.h"
#include "vpms/ud.h"

#define UDP_N VPMS_UD_MAX_N
#define UDP_QF (VPMS_UD_MAX_Q + VPMS_UD_MAX_N) /* columns of the expanded Gamma */

/** A model with its own storage (vpms_ud_model_t points into it). */
typedef struct {
    vpms_ud_model_t m;
    double phi_aa[UDP_N * UDP_N];
    double phi_am[UDP_N * UDP_N];
    double phi_ab[UDP_N * UDP_N];
    double gamma_a[UDP_N * VPMS_UD_MAX_Q];
    double q1[VPMS_UD_MAX_Q];
    double markov_phi[UDP_N];
    double markov_gamma[UDP_N];
    double markov_q1[UDP_N];
} ud_problem_t;

/**
 * Random structured model: A = 0.97 I + 0.03 N(0,1)/sqrt(nx), couplings
 * 0.01 N(0,1), G 0.1 N(0,1), Q1 in [0.1, 1), e in [0.9, 0.999),
 * Markov gamma in [0.5, 1.5), Markov q1 in [0.01, 0.1).
 */
void udp_structured(ud_problem_t *p, rng_t *r, size_t nx, size_t nm, size_t nmc,
                    size_t nb, size_t nbc, size_t q);

/** IMU2 shape (n = 51): nx 9, nm 9 (6 couple), nb 33 (21 couple), q 6. */
void udp_imu2(ud_problem_t *p, rng_t *r);
/** IMU1 shape (n = 39): nx 9, nm 6 (all couple), nb 24 (21 couple), q 6. */
void udp_imu1(ud_problem_t *p, rng_t *r);

/**
 * The bench problems (bench_ud, the Eigen peer, the M7 image): seeds r with
 * 2024 + shape and draws the IMU2 (shape 0) or IMU1 (shape 1) model; the
 * caller then draws H, R and the innovations from r in that order.
 */
void udp_bench_shape(ud_problem_t *p, rng_t *r, int shape);

/** Random fully dense model: nx = n, Phi = 0.97 I + 0.03 N(0,1)/sqrt(n), q inputs. */
void udp_dense(ud_problem_t *p, rng_t *r, size_t n, size_t q);

/** n of the model. */
size_t udp_n(const vpms_ud_model_t *m);
/** Columns of the expanded Gamma: q + nm. */
size_t udp_qfull(const vpms_ud_model_t *m);

/**
 * Expand into full row-major Phi (n x n), Gamma (n x qf) and Q1 (qf), qf = q + nm:
 * the textbook matrices of eq. 7.4 with all the zeros written out.
 */
void udp_expand(const vpms_ud_model_t *m, double *phi, double *gamma, double *q1);

#endif /* VPMS_TEST_UD_PROBLEM_H */
