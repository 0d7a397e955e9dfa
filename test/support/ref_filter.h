/**
 * @file ref_filter.h
 * @brief Test/bench only: textbook Kalman filters on the full covariance, as
 *        independent references for the UD filter (never used by the core).
 *
 * refl_*  long double, dense products: the accuracy references of the tests.
 * refd_*  double, the naive dense filter of the bench (case b): plain matrix
 *         products for Phi P Phi^T + Gamma Q1 Gamma^T and the Joseph form
 *         (I - K h) P (I - K h)^T + K r K^T per scalar.
 * conv_*  double, an efficient conventional filter (bench case c): symmetric
 *         Phi P Phi^T that skips the zero blocks of the structured model, and
 *         the O(n^2) scalar update P <- P - K (P h^T)^T.
 * All matrices are row-major n x n; n <= REF_N.
 */
#ifndef VPMS_TEST_REF_FILTER_H
#define VPMS_TEST_REF_FILTER_H

#include <stddef.h>

#include "vpms/ud.h"

#define REF_N VPMS_UD_MAX_N

/** P <- Phi P Phi^T + Gamma diag(q1) Gamma^T (Gamma n x q), long double. */
void refl_time_update(size_t n, size_t q, const double *phi, const double *gamma,
                      const double *q1, long double *P);

/**
 * Joseph-form scalar update: K = P h^T / alpha, alpha = h P h^T + r,
 * P <- (I - K h) P (I - K h)^T + K r K^T. k_out (n) and alpha_out may be NULL.
 */
void refl_joseph_update(size_t n, const double *h, double r, long double *P,
                        long double *k_out, long double *alpha_out);

/**
 * Batch vector update with full R (m x m, m <= 8), Joseph form, and the state
 * correction dx = K z (dx n). Returns z^T S^{-1} z (the vector NIS).
 */
long double refl_vector_update(size_t n, size_t m, const double *H, const double *R,
                               const double *z, long double *P, long double *dx);

/** Conventional (non-Joseph) update in double: P <- P - K (h P), the textbook (I - K h) P. */
void refd_conventional_update(size_t n, const double *h, double r, double *P, double *k_out);

/** Naive dense time update in double; work: 2 n^2 doubles. */
void refd_time_update(size_t n, size_t q, const double *phi, const double *gamma,
                      const double *q1, double *P, double *work);

/** Naive dense Joseph update in double; k_out n; work: 3 n^2 + n doubles. */
void refd_joseph_update(size_t n, const double *h, double r, double *P, double *k_out,
                        double *work);

/** Conventional structured time update on the full P (n x n); work: nx * n doubles. */
void conv_time_update(const vpms_ud_model_t *m, double *P, double *work);

/** Conventional O(n^2) scalar update; k_out n; work n doubles. Returns alpha. */
double conv_scalar_update(size_t n, const double *h, double r, double *P, double *k_out,
                          double *work);

#endif /* VPMS_TEST_REF_FILTER_H */
