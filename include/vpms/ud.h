/**
 * @file ud.h
 * @brief UD-factorised Kalman filter: Thornton time update, Bierman measurement
 *        update, structure-aware, static memory.
 *
 * Covariance P = U D U^T, U unit upper triangular, D diagonal >= 0 (Bierman,
 * "Factorization Methods for Discrete Sequential Estimation", 1977). The filter
 * never forms P, so rounding cannot make it indefinite: every new D element is a
 * sum of non-negative terms (time update) or d * alpha_{j-1} / alpha_j with
 * alpha > 0 (measurement update).
 *
 * ## Storage layout
 * U and D share one packed array of VPMS_UD_PACKED_LEN(n) doubles, the upper
 * triangle stored column by column (column j = rows 0..j contiguous):
 *   U(i,j), i < j  at  ud[VPMS_UD_IDX(i, j)] = ud[j(j+1)/2 + i]
 *   D(j)           at  ud[VPMS_UD_IDX(j, j)]   (the unit diagonal of U is implicit)
 * The array is caller-allocated (static in firmware, size a compile-time
 * constant); vpms_ud_t only points at it. No heap, no VLAs.
 * IMU2 filter (n = 51): 1326 doubles = 10608 B; IMU1 filter (n = 39): 780
 * doubles = 6240 B.
 *
 * ## Scratch
 * Updates take a caller scratch array `work` of at least
 * VPMS_UD_WORK_LEN(n, nx, q) doubles (see the macro). Nothing lives in it between
 * calls, so the two filters may share one array if they never run concurrently
 * (same task / not pre-empting each other). vpms_ud_set_cov() needs
 * VPMS_UD_PACKED_LEN(n) doubles of scratch instead.
 *
 * ## State partition (structured model, vpms_ud_model_t)
 * Internal order x = [ a (nx dynamic, dense 9x9 navigation block),
 *                      m (nm first-order Markov states),
 *                      b (nb constants: biases, scales, misalignments) ]
 *   a' = A a + Bm m_c + Bb b_c + G w      (m_c, b_c: the coupling subsets)
 *   m_k' = e_k m_k + g_k v_k              (e_k = exp(-mu T), v_k white, var q_k)
 *   b' = b
 * Only A (nx x nx), Bm (nx x nmc), Bb (nx x nbc), G (nx x q) and the diagonals
 * e, g, q are stored; nothing multiplies the zero or identity blocks. The
 * coupling subsets are the LAST nmc Markov and the LAST nbc constant states
 * (order non-coupling states first: fewer products, see the cost model). A fully
 * dense Phi is the special case nx = n, nm = nb = 0.
 *
 * ## Time update algorithm (vpms_ud_time_update)
 * Phi = S T with T = [[A, Bm, Bb], [0, I, 0], [0, 0, I]] and S = diag(I, e, I).
 * 1. T-step (Thornton-Bierman bias partition). With U = [[Ua, Uay], [0, Uy]]
 *    (y = [m, b]): U'ay = A Uay + [Bm Bb] Uy; Uy, Dy unchanged; U'a, D'a by
 *    modified weighted Gram-Schmidt (Thornton, Bierman ch. VI) of the rows of
 *    [A Ua | G] with weights diag(Da, Q1).
 * 2. S-step, one Markov state k at a time (Bierman's coloured-noise treatment):
 *    with d = D(k), u = U(0..k-1, k):  D'(k) = e^2 d + g^2 q,
 *    U'(0..k-1, k) = (d e / D'(k)) u, row k right of the diagonal scaled by e,
 *    and the leading k x k factor takes the rank-one update + (d g^2 q / D'(k)) u u^T
 *    (Agee-Turner, positive weight: stable, D stays >= 0).
 * Markov states therefore best sit right after the dynamic block (rank-one cost ~k^2).
 *
 * ## Measurement update algorithm (vpms_ud_update_scalar)
 * Bierman's scalar update: f = U^T h^T, v = D f, alpha_j = alpha_{j-1} + v_j f_j
 * (alpha_{-1} = r), D'(j) = D(j) alpha_{j-1} / alpha_j, U' by the Agee-Turner
 * recursion; gain K = U (D f) / alpha, innovation variance alpha = h P h^T + r.
 * Vector measurements with a full covariance R: vpms_ud_decorrelate() whitens
 * them with R's UD factor into independent scalars; vpms_ud_update_seq()
 * processes such scalars in sequence and accumulates the state correction
 * dx += K (z - h dx) (the closed-loop K z of eq. 8.1).
 *
 * ## Cost model (multiply-adds; divisions and scalings of O(n) left out)
 * Let ny = nm + nb, L = nx + q, c(j) = number of coupling columns at or before
 * internal column j among the y block (c(j) <= nmc + nbc).
 *   T-step:  A Ua              nx * nx (nx - 1) / 2
 *            U'ay = A Uay      nx * nx * ny
 *                 + B Uy       nx * sum_{j in y} c(j)
 *            MWGS              nx * L * (nx + 1)          (~ nx^2 L)
 *   S-step:  sum over Markov states k (internal index) of  k (k - 1) + (n - k)
 *   Measurement update (scalar, dense h): n (n - 1) / 2 (f = U^T h)
 *                                       + n (n - 1)      (U update and gain)
 * IMU2 filter (n = 51; nx = 9, nm = 9 of which nmc = 6 couple, nb = 33 of which
 * nbc = 21 couple, q = 6): T-step 324 + 3402 + 4050 + 1350 = 9126, S-step 1806,
 * time update 10932; one scalar update 3825; filter cycle (1 time update +
 * 3 scalars) 22407 multiply-adds. A dense Thornton update at n = 51 is ~0.26 M.
 * IMU1 filter (n = 39; nx = 9, nm = 6 all coupling, nb = 24, nbc = 21, q = 6):
 * time update 8575, scalar 2223, cycle 15244.
 * Measured (make bench): x86-64, gcc -O2, callgrind: 94.5 k instructions per
 * cycle at n = 51 (4.2 per multiply-add; 169.4 k before issue 11), 65.7 k at
 * n = 39; 0.35x the efficient conventional filter, 0.012x the naive dense one
 * and 0.84x a block-sparse Eigen 3 filter doing the same work with SSE2
 * (tools/bench/peer_eigen). Cortex-M7 (tools/bench/m7cycle, QEMU -icount):
 * 101.1 k (142.8 k before), 0.56x the same Eigen filter built for the M7.
 *
 * ## How the inner loops are written (issue 11)
 * Plain C arithmetic only, in a fixed order, so that the host and the M7 give
 * bit-identical results (no FMA contraction, no reassociation):
 * - Bierman: one pass over the columns, two at a time: f_j, f_{j+1} = (U^T h)
 *   from the old columns in one sweep, then both columns' updates and the
 *   gain accumulation in one sweep; one division per column (1 / alpha_j,
 *   reused as 1 / alpha_{j-1} for the next); a column with f_j = 0 changes
 *   nothing.
 * - T-step: for nx = 9 the nine navigation rows of A Ua and of A Uay + B Uy in
 *   nine accumulators (one load of the column per nine multiply-adds), three
 *   rows at a time for other nx; the Markov row scalings first, column-wise;
 *   Agee-Turner with one division per column, zero a_j skipped.
 * - Dot products keep four partial sums, element-wise loops run in pairs or
 *   fours: gcc's SLP vectoriser packs them on the host (same operations, same
 *   order), the M7 runs them as scalars.
 * - Finiteness checks are branch-free: x - x is 0 for finite x, NaN otherwise.
 *
 * ## Failure modes
 * Every function checks all its arguments first and returns the first failure
 * without writing anything (U, D and outputs bit-for-bit untouched):
 * VPMS_E_NULL (pointer), VPMS_E_SIZE (dimension 0, above VPMS_UD_MAX_N /
 * VPMS_UD_MAX_Q / VPMS_UD_MAX_M, inconsistent with the filter, scratch too
 * short), VPMS_E_NONFINITE (NaN/Inf in any input), VPMS_E_RANGE (negative noise
 * variance, r <= 0). With valid inputs the updates cannot produce D < 0; a
 * non-finite or negative D can still come from memory corruption or inputs
 * large enough to overflow: vpms_ud_check() reports it (VPMS_E_NOT_POSDEF /
 * VPMS_E_NONFINITE and the index), it never repairs it.
 */
#ifndef VPMS_UD_H
#define VPMS_UD_H

#include <stddef.h>

#include "vpms/opt.h"
#include "vpms/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Doubles in the packed U-D array of an n-state filter. */
#define VPMS_UD_PACKED_LEN(n) ((size_t)(n) * ((size_t)(n) + 1u) / 2u)

/** Index of U(i, j) (i < j) or D(j) (i == j) in the packed array; requires i <= j. */
#define VPMS_UD_IDX(i, j) ((size_t)(j) * ((size_t)(j) + 1u) / 2u + (size_t)(i))

/**
 * Doubles of scratch the time and measurement updates need for an n-state
 * filter whose dynamic block has nx states driven by q white noises:
 * the MWGS rows (nx (nx + q)), two weight vectors (nx + q each), and 2 n.
 * IMU2 (51, 9, 6): 267 doubles; IMU1 (39, 9, 6): 243. For the dense API use nx = n.
 */
#define VPMS_UD_WORK_LEN(n, nx, q) \
    ((size_t)(nx) * ((size_t)(nx) + (size_t)(q)) + 2u * ((size_t)(nx) + (size_t)(q)) + 2u * (size_t)(n))

/** A UD filter: dimension and the caller's packed U-D array (see the file comment). */
typedef struct {
    size_t n;   /**< number of states, 1..VPMS_UD_MAX_N */
    double *ud; /**< VPMS_UD_PACKED_LEN(n) doubles, caller-owned */
} vpms_ud_t;

/**
 * Structured discrete model of one time step (Phi, Gamma, Q1 of eq. 7.4) in the
 * internal state order [a (nx), m (nm), b (nb)]. All matrices row-major; the
 * pointers are the caller's arrays (read only). A pointer may be NULL only when
 * its block is empty. n = nx + nm + nb must equal the filter's n.
 */
typedef struct {
    size_t nx;  /**< dynamic states (dense block), >= 1 */
    size_t nm;  /**< first-order Markov states */
    size_t nb;  /**< constant states */
    size_t q;   /**< white-noise inputs into the dynamic rows, 0..VPMS_UD_MAX_Q */
    size_t nmc; /**< Markov states coupling into the dynamic rows: the last nmc of m */
    size_t nbc; /**< constants coupling into the dynamic rows: the last nbc of b */
    const double *phi_aa; /**< nx x nx, A = d a' / d a */
    const double *phi_am; /**< nx x nmc, Bm, column c = Markov state nm - nmc + c */
    const double *phi_ab; /**< nx x nbc, Bb, column c = constant nb - nbc + c */
    const double *gamma_a;/**< nx x q, G (Gamma rows of the dynamic block) */
    const double *q1;     /**< q discrete noise variances Q1 = Q / T, >= 0 */
    const double *markov_phi;   /**< nm, e_k = exp(-mu_k T) (any finite value) */
    const double *markov_gamma; /**< nm, g_k: Gamma entry of Markov state k */
    const double *markov_q1;    /**< nm, q_k >= 0: Q1 entry of its driving noise */
} vpms_ud_model_t;

/** Result of a scalar measurement update. */
typedef struct {
    double alpha; /**< innovation variance h P h^T + r (prior P), > 0 */
    double nis;   /**< normalised innovation squared innov^2 / alpha (chi-square, 1 dof) */
} vpms_ud_scalar_t;

/**
 * @brief Bind a filter to its storage and set P = diag(p0_diag) (U = I).
 * @param f        filter to initialise
 * @param storage  VPMS_UD_PACKED_LEN(n) doubles (storage_len checks it)
 * @param n        states, 1..VPMS_UD_MAX_N
 * @param p0_diag  n initial variances >= 0 (state units squared)
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_SIZE (n, storage_len); VPMS_E_NONFINITE;
 *         VPMS_E_RANGE (a variance < 0). On error f and storage are untouched.
 */
vpms_status_t vpms_ud_init(vpms_ud_t *f, double *storage, size_t storage_len, size_t n,
                           const double *p0_diag);

/** @brief Set P = diag(p_diag). Statuses as vpms_ud_init (without storage). */
vpms_status_t vpms_ud_set_diag(vpms_ud_t *f, const double *p_diag);

/**
 * @brief Set P from a full symmetric n x n matrix (row-major; only the upper
 *        triangle is read) by UD factorisation.
 * @param work VPMS_UD_PACKED_LEN(n) doubles of scratch (work_len checks it)
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_SIZE; VPMS_E_NONFINITE;
 *         VPMS_E_NOT_POSDEF if P is not positive semidefinite (a pivot < 0);
 *         a zero pivot gives D = 0 and a zero U column. Untouched on error.
 */
vpms_status_t vpms_ud_set_cov(vpms_ud_t *f, const double *p, double *work, size_t work_len);

/**
 * @brief Time update P <- Phi P Phi^T + Gamma Q1 Gamma^T for the structured
 *        model (algorithm and cost in the file comment).
 * @param work VPMS_UD_WORK_LEN(f->n, m->nx, m->q) doubles
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_SIZE (nx = 0, nx+nm+nb != n, nmc > nm,
 *         nbc > nb, q > VPMS_UD_MAX_Q, work_len short); VPMS_E_NONFINITE (any
 *         model entry); VPMS_E_RANGE (q1 or markov_q1 < 0). Untouched on error.
 */
vpms_status_t vpms_ud_time_update(vpms_ud_t *f, const vpms_ud_model_t *m,
                                  double *work, size_t work_len);

/**
 * @brief Time update with an unstructured dense Phi (n x n) and Gamma (n x q),
 *        both row-major, q1 (q): the model nx = n, nm = nb = 0. Cost ~ n^2 (n + q) + n^3 / 2.
 * @param work VPMS_UD_WORK_LEN(n, n, q) doubles
 * @return as vpms_ud_time_update.
 */
vpms_status_t vpms_ud_time_update_dense(vpms_ud_t *f, const double *phi, const double *gamma,
                                        const double *q1, size_t q,
                                        double *work, size_t work_len);

/**
 * @brief Innovation variance alpha = h P h^T + r of a scalar measurement,
 *        without changing the filter (for gating before the update).
 * @param h  n measurement-row entries (internal order)
 * @param r  measurement noise variance, > 0
 * @param work n doubles
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_SIZE (work_len < n); VPMS_E_NONFINITE;
 *         VPMS_E_RANGE (r <= 0). *alpha untouched on error.
 */
vpms_status_t vpms_ud_innov_var(const vpms_ud_t *f, const double *h, double r, double *alpha,
                                double *work, size_t work_len);

/**
 * @brief Normalised innovation squared innov^2 / alpha, for chi-square gating
 *        (the threshold is the caller's policy).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE; VPMS_E_RANGE (alpha <= 0).
 */
vpms_status_t vpms_ud_nis(double innov, double alpha, double *nis);

/**
 * @brief Bierman scalar measurement update with row h, noise variance r and
 *        innovation innov = z - h x_prior.
 * @param k_out n gain entries K = P h^T / alpha (prior P); the state correction is K * innov
 * @param res   optional (may be NULL): alpha and NIS of this measurement
 * @param work  2 n doubles (VPMS_UD_WORK_LEN always suffices)
 * @return VPMS_OK; VPMS_E_NULL (f, h, k_out, work); VPMS_E_SIZE (work_len);
 *         VPMS_E_NONFINITE (h, r or innov); VPMS_E_RANGE (r <= 0).
 *         U, D, k_out and res untouched on error.
 */
vpms_status_t vpms_ud_update_scalar(vpms_ud_t *f, const double *h, double r, double innov,
                                    double *k_out, vpms_ud_scalar_t *res,
                                    double *work, size_t work_len);

/**
 * @brief Whiten a vector measurement z = H x + v, cov(v) = R (full, m x m,
 *        symmetric positive definite), into m independent scalar measurements.
 *        With R = Ur Dr Ur^T: H <- Ur^{-1} H, z <- Ur^{-1} z, r_out = diag(Dr).
 * @param m    measurement dimension, 1..VPMS_UD_MAX_M
 * @param n    row length of H
 * @param r_cov m x m row-major (upper triangle read)
 * @param h    m x n row-major, transformed in place
 * @param z    m values (measurements or innovations), transformed in place
 * @param r_out m variances of the whitened scalars
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_SIZE (m, n = 0 or above limits);
 *         VPMS_E_NONFINITE; VPMS_E_NOT_POSDEF (R not positive definite).
 *         h, z, r_out untouched on error.
 */
vpms_status_t vpms_ud_decorrelate(size_t m, size_t n, const double *r_cov, double *h,
                                  double *z, double *r_out);

/**
 * @brief The innovations and innovation variances m independent scalar
 *        measurements (e.g. after vpms_ud_decorrelate) will have when
 *        processed in sequence (vpms_ud_update_seq's order), from the prior
 *        alone, U-D only read: with S = H P H^T + diag(r) = L diag(alpha) L^T,
 *        alpha_i and e = L^-1 nu. Lets a caller gate the whole vector before
 *        any update (no restore copy). Cost: (nonzero columns of H) n m
 *        multiply-adds plus n m (m + 1) / 2: sparse rows are cheap.
 * @param h   m x n row-major; r: m variances > 0
 * @param nu  m prior innovations z - H dx
 * @param e_out, alpha_out  m values each (scalar i's NIS: e_i^2 / alpha_i)
 * @param work m n doubles
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_SIZE (m = 0 or > VPMS_UD_MAX_M,
 *         work_len); VPMS_E_NONFINITE (h, r, nu); VPMS_E_RANGE (r <= 0);
 *         VPMS_E_NOT_POSDEF (an alpha_i not > 0 by rounding). Outputs
 *         untouched on error.
 */
vpms_status_t vpms_ud_seq_innov(const vpms_ud_t *f, size_t m, const double *h, const double *r,
                                const double *nu, double *e_out, double *alpha_out,
                                double *work, size_t work_len);

/**
 * @brief Process m independent scalar measurements in sequence (e.g. after
 *        vpms_ud_decorrelate) and accumulate the state correction:
 *        for each i: innov_i = z_i - h_i dx; update; dx += K_i innov_i.
 *        With dx = 0 on entry (closed loop) dx returns K z of eq. 8.1.
 * @param h     m x n row-major; r: m variances > 0; z: m measurements
 * @param dx    n, in/out correction (internal order)
 * @param nis_sum optional: sum of the scalar NIS = z^T S^{-1} z of the whole vector
 * @param work  at least 3 n doubles (VPMS_UD_WORK_LEN(51, 9, 6) = 267 covers n = 51)
 * @return as vpms_ud_update_scalar, plus VPMS_E_SIZE for m = 0 or > VPMS_UD_MAX_M and
 *         VPMS_E_NONFINITE for z or dx. All rows are checked before the first update.
 */
vpms_status_t vpms_ud_update_seq(vpms_ud_t *f, size_t m, const double *h, const double *r,
                                 const double *z, double *dx, double *nis_sum,
                                 double *work, size_t work_len);

/**
 * @brief Consistency check: every D(j) finite and >= 0, every U(i,j) finite.
 *
 * Cost: one branch-free sweep of the packed array (~2.5 instructions per
 * element on x86-64: 1326 elements at n = 51) and an O(n) sign test of D; only
 * when that fails does a column-by-column search find the first bad column.
 * A full sweep is needed for the meaning (a corrupted U element is invisible to
 * D); a caller that wants it cheaper still runs it less often than every epoch.
 * @param bad_index optional: the first offending state index (n if none)
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NOT_POSDEF (a D negative or non-finite);
 *         VPMS_E_NONFINITE (a U element non-finite; index = its column).
 */
vpms_status_t vpms_ud_check(const vpms_ud_t *f, size_t *bad_index);

/**
 * @brief Diagonal of P (variances, telemetry), n (n - 1) / 2 multiply-adds.
 * @return VPMS_OK; VPMS_E_NULL.
 */
vpms_status_t vpms_ud_cov_diag(const vpms_ud_t *f, double *diag_out);

/**
 * @brief Full P = U D U^T, n x n row-major, symmetric (~n^3 / 6 multiply-adds).
 * @return VPMS_OK; VPMS_E_NULL.
 */
vpms_status_t vpms_ud_cov(const vpms_ud_t *f, double *p_out);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_UD_H */
