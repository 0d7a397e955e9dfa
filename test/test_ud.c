/* UD filter: against the dense long-double textbook filter (test/support/ref_filter). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "vpms/ud.h"
#include "ref_filter.h"
#include "rng.h"
#include "ud_problem.h"

#define N VPMS_UD_MAX_N
#define WORK_LEN (VPMS_UD_WORK_LEN(N, N, VPMS_UD_MAX_Q) + VPMS_UD_PACKED_LEN(N))

static double g_store[VPMS_UD_PACKED_LEN(N)];
static double g_work[WORK_LEN];
static ud_problem_t g_prob;
static double g_phi[N * N];
static double g_gam[N * UDP_QF];
static double g_q1[UDP_QF];
static long double g_P[N * N];
static double g_Pd[N * N];

/* max |a - b| / max |b| over n x n */
static double rel_err_P(size_t n, const double *a, const long double *b)
{
    long double num = 0.0L, den = 0.0L;
    for (size_t i = 0; i < n * n; ++i) {
        const long double d = fabsl((long double)a[i] - b[i]);
        num = d > num ? d : num;
        den = fabsl(b[i]) > den ? fabsl(b[i]) : den;
    }
    return (double)(num / den);
}

static double rel_err_vec(size_t n, const double *a, const long double *b)
{
    long double num = 0.0L, den = 0.0L;
    for (size_t i = 0; i < n; ++i) {
        const long double d = fabsl((long double)a[i] - b[i]);
        num = d > num ? d : num;
        den = fabsl(b[i]) > den ? fabsl(b[i]) : den;
    }
    return (double)(num / den);
}

/* Random symmetric positive definite P0 = B B^T / n + diag(0.5..1.5). */
static void random_spd(rng_t *r, size_t n, double *p)
{
    static double b[N * N];
    for (size_t i = 0; i < n * n; ++i) {
        b[i] = rng_normal(r);
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            double s = 0.0;
            for (size_t k = 0; k < n; ++k) {
                s += b[i * n + k] * b[j * n + k];
            }
            p[i * n + j] = s / (double)n;
        }
        p[i * n + i] += rng_range(r, 0.5, 1.5);
    }
}

typedef struct {
    double p_err;  /* worst relative error of U D U^T vs reference P */
    double k_err;  /* worst relative error of the gains */
    double a_err;  /* worst relative error of the innovation variances */
    double d_min;  /* smallest D seen at the end */
} run_result_t;

/* 200 steps of time update + 3 scalar updates, UD against the reference. */
static run_result_t run_problem(uint64_t seed, int dense, size_t n, size_t nx, size_t nm,
                                size_t nmc, size_t nb, size_t nbc, size_t q)
{
    rng_t r;
    rng_seed(&r, seed);
    if (dense) {
        udp_dense(&g_prob, &r, n, q);
    } else {
        udp_structured(&g_prob, &r, nx, nm, nmc, nb, nbc, q);
    }
    const vpms_ud_model_t *m = &g_prob.m;
    assert_int_equal(udp_n(m), n);
    const size_t qf = udp_qfull(m);
    udp_expand(m, g_phi, g_gam, g_q1);

    vpms_ud_t f;
    double ones[N];
    for (size_t i = 0; i < n; ++i) {
        ones[i] = 1.0;
    }
    assert_int_equal(vpms_ud_init(&f, g_store, sizeof g_store / sizeof g_store[0], n, ones),
                     VPMS_OK);
    random_spd(&r, n, g_Pd);
    assert_int_equal(vpms_ud_set_cov(&f, g_Pd, g_work, WORK_LEN), VPMS_OK);
    for (size_t i = 0; i < n * n; ++i) {
        g_P[i] = (long double)g_Pd[i];
    }

    run_result_t res = { 0.0, 0.0, 0.0, 0.0 };
    double h[N], k[N];
    long double kref[N], aref;
    for (int step = 0; step < 200; ++step) {
        if (dense) {
            assert_int_equal(vpms_ud_time_update_dense(&f, g_prob.phi_aa, g_prob.gamma_a,
                                                       g_prob.q1, q, g_work, WORK_LEN),
                             VPMS_OK);
        } else {
            assert_int_equal(vpms_ud_time_update(&f, m, g_work, WORK_LEN), VPMS_OK);
        }
        refl_time_update(n, qf, g_phi, g_gam, g_q1, g_P);
        for (int s = 0; s < 3; ++s) {
            for (size_t i = 0; i < n; ++i) {
                h[i] = rng_normal(&r);
            }
            const double rv = rng_range(&r, 0.5, 2.0);
            const double innov = rng_normal(&r);
            vpms_ud_scalar_t out;
            assert_int_equal(vpms_ud_update_scalar(&f, h, rv, innov, k, &out, g_work, WORK_LEN),
                             VPMS_OK);
            refl_joseph_update(n, h, rv, g_P, kref, &aref);
            const double ke = rel_err_vec(n, k, kref);
            const double ae = (double)(fabsl((long double)out.alpha - aref) / aref);
            res.k_err = ke > res.k_err ? ke : res.k_err;
            res.a_err = ae > res.a_err ? ae : res.a_err;
            assert_true(fabs(out.nis - innov * innov / out.alpha) <= 1e-15 * out.nis + 1e-300);
        }
        if (step % 50 == 49) {
            assert_int_equal(vpms_ud_cov(&f, g_Pd), VPMS_OK);
            const double pe = rel_err_P(n, g_Pd, g_P);
            res.p_err = pe > res.p_err ? pe : res.p_err;
        }
    }
    res.d_min = INFINITY;
    for (size_t j = 0; j < n; ++j) {
        const double d = f.ud[VPMS_UD_IDX(j, j)];
        res.d_min = d < res.d_min ? d : res.d_min;
    }
    size_t bad = 0;
    assert_int_equal(vpms_ud_check(&f, &bad), VPMS_OK);
    assert_int_equal(bad, n);
    return res;
}

static void report(const char *name, run_result_t r)
{
    print_message("  %-28s P rel err %.2e, K rel err %.2e, alpha rel err %.2e, min D %.3e\n",
                  name, r.p_err, r.k_err, r.a_err, r.d_min);
    assert_true(r.p_err <= 1e-9);
    assert_true(r.k_err <= 1e-9);
    assert_true(r.a_err <= 1e-9);
    assert_true(r.d_min > 0.0);
}

static void test_random_dense(void **state)
{
    (void)state;
    report("dense n=1 q=1", run_problem(101, 1, 1, 1, 0, 0, 0, 0, 1));
    report("dense n=2 q=1", run_problem(102, 1, 2, 2, 0, 0, 0, 0, 1));
    report("dense n=9 q=4", run_problem(103, 1, 9, 9, 0, 0, 0, 0, 4));
    report("dense n=39 q=12", run_problem(104, 1, 39, 39, 0, 0, 0, 0, 12));
    report("dense n=51 q=15", run_problem(105, 1, 51, 51, 0, 0, 0, 0, 15));
}

static void test_random_structured(void **state)
{
    (void)state;
    report("struct n=1 (nx 1)", run_problem(201, 0, 1, 1, 0, 0, 0, 0, 1));
    report("struct n=2 (1 nav, 1 Markov)", run_problem(202, 0, 2, 1, 1, 1, 0, 0, 1));
    report("struct n=2 (1 nav, 1 const)", run_problem(203, 0, 2, 1, 0, 0, 1, 1, 1));
    report("struct n=9 (3/3/3, q 2)", run_problem(204, 0, 9, 3, 3, 2, 3, 2, 2));
    report("struct n=9 (no coupling)", run_problem(205, 0, 9, 3, 3, 0, 3, 0, 0));
    report("struct n=39 (IMU1 shape)", run_problem(206, 0, 39, 9, 6, 6, 24, 21, 6));
    report("struct n=51 (IMU2 shape)", run_problem(207, 0, 51, 9, 9, 6, 33, 21, 6));
}

/*
 * Classic ill-conditioning (Bierman 1977 ch. II; Grewal & Andrews): a huge prior
 * variance sigma^2 = 2^53 (sigma ~ 9.5e7) and three unit-variance measurements,
 * i.e. nearly perfect relative to the prior. The exact posterior is
 * P = (I / sigma^2 + H^T H)^{-1} ~ 1/4 [[3,-1,-1],[-1,3,-1],[-1,-1,3]], eigenvalues
 * 0.25, 1, 1. The conventional P = (I - K h) P in double loses positive
 * definiteness; UD keeps every D > 0 and matches the long-double Joseph
 * reference (itself good only to ~eps_ld sigma^2 / r ~ 1e-3 here) and, tightly,
 * the exact information-form answer.
 */
static void test_ill_conditioned(void **state)
{
    (void)state;
    const size_t n = 3;
    const double s2 = 9007199254740992.0; /* 2^53 */
    const double H[3][3] = { { 1, 1, 0 }, { 1, 0, 1 }, { 0, 1, 1 } };
    double Pc[9] = { s2, 0, 0, 0, s2, 0, 0, 0, s2 };
    long double PL[9];
    for (int i = 0; i < 9; ++i) {
        PL[i] = Pc[i];
    }
    double st[6], k[3];
    const double p0[3] = { s2, s2, s2 };
    vpms_ud_t f;
    assert_int_equal(vpms_ud_init(&f, st, 6, n, p0), VPMS_OK);
    for (int s = 0; s < 3; ++s) {
        refd_conventional_update(n, H[s], 1.0, Pc, k);
        refl_joseph_update(n, H[s], 1.0, PL, NULL, NULL);
        assert_int_equal(vpms_ud_update_scalar(&f, H[s], 1.0, 0.0, k, NULL, g_work, WORK_LEN),
                         VPMS_OK);
    }
    /* Conventional: a non-positive variance or a negative 2x2 principal minor. */
    int lost = 0;
    for (size_t i = 0; i < n; ++i) {
        lost |= !(Pc[i * n + i] > 0.0);
        for (size_t j = i + 1; j < n; ++j) {
            lost |= (Pc[i * n + i] * Pc[j * n + j] - Pc[i * n + j] * Pc[j * n + i] < 0.0);
        }
    }
    print_message("  conventional P diag %.3g %.3g %.3g, P01 %.3g: positive definite lost = %d\n",
                  Pc[0], Pc[4], Pc[8], Pc[1], lost);
    assert_true(lost);
    /* UD: every D > 0, check passes. */
    size_t bad = 99;
    assert_int_equal(vpms_ud_check(&f, &bad), VPMS_OK);
    for (size_t j = 0; j < n; ++j) {
        assert_true(st[VPMS_UD_IDX(j, j)] > 0.0);
    }
    double Pu[9];
    assert_int_equal(vpms_ud_cov(&f, Pu), VPMS_OK);
    const double e_jos = rel_err_P(n, Pu, PL);
    /* Exact: invert the information matrix I/s2 + H^T H (well conditioned) in long double. */
    long double Y[9], Pex[9];
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            long double s = (i == j) ? 1.0L / (long double)s2 : 0.0L;
            for (int m = 0; m < 3; ++m) {
                s += (long double)H[m][i] * (long double)H[m][j];
            }
            Y[i * n + j] = s;
        }
    }
    const long double det = Y[0] * (Y[4] * Y[8] - Y[5] * Y[7]) - Y[1] * (Y[3] * Y[8] - Y[5] * Y[6])
                          + Y[2] * (Y[3] * Y[7] - Y[4] * Y[6]);
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            const size_t a = (j + 1) % 3, b = (j + 2) % 3, c = (i + 1) % 3, d = (i + 2) % 3;
            Pex[i * n + j] = (Y[a * n + c] * Y[b * n + d] - Y[a * n + d] * Y[b * n + c]) / det;
        }
    }
    const double e_ex = rel_err_P(n, Pu, Pex);
    print_message("  UD D %.4g %.4g %.4g; rel err vs long-double Joseph %.2e, vs exact %.2e\n",
                  st[0], st[2], st[5], e_jos, e_ex);
    assert_true(e_jos <= 1e-3);
    assert_true(e_ex <= 1e-12);
}

/* Bad inputs: the right status and U, D bit-for-bit untouched. */
static void test_bad_inputs(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 301);
    udp_imu1(&g_prob, &r);
    const size_t n = 39;
    vpms_ud_t f;
    double d0[N];
    for (size_t i = 0; i < n; ++i) {
        d0[i] = 1.0 + (double)i;
    }
    assert_int_equal(vpms_ud_init(&f, g_store, VPMS_UD_PACKED_LEN(n), n, d0), VPMS_OK);
    /* make U non-trivial */
    for (int s = 0; s < 3; ++s) {
        assert_int_equal(vpms_ud_time_update(&f, &g_prob.m, g_work, WORK_LEN), VPMS_OK);
    }
    static double snap[VPMS_UD_PACKED_LEN(N)];
    const size_t bytes = VPMS_UD_PACKED_LEN(n) * sizeof(double);
    memcpy(snap, g_store, bytes);
    const double nan = NAN;

    /* time update */
    vpms_ud_model_t m = g_prob.m;
    g_prob.phi_aa[40] = nan;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, WORK_LEN), VPMS_E_NONFINITE);
    g_prob.phi_aa[40] = 0.0;
    g_prob.phi_ab[7] = INFINITY;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, WORK_LEN), VPMS_E_NONFINITE);
    g_prob.phi_ab[7] = 0.0;
    g_prob.gamma_a[3] = nan;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, WORK_LEN), VPMS_E_NONFINITE);
    g_prob.gamma_a[3] = 0.0;
    g_prob.markov_phi[2] = nan;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, WORK_LEN), VPMS_E_NONFINITE);
    g_prob.markov_phi[2] = 0.9;
    g_prob.q1[1] = -1e-9;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, WORK_LEN), VPMS_E_RANGE);
    g_prob.q1[1] = 0.5;
    g_prob.markov_q1[0] = -1.0;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, WORK_LEN), VPMS_E_RANGE);
    g_prob.markov_q1[0] = 0.05;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, VPMS_UD_WORK_LEN(n, 9, 6) - 1u),
                     VPMS_E_SIZE);
    m.nb = 23;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, WORK_LEN), VPMS_E_SIZE);
    m = g_prob.m;
    m.nbc = 25;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, WORK_LEN), VPMS_E_SIZE);
    m = g_prob.m;
    m.q = VPMS_UD_MAX_Q + 1;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, WORK_LEN), VPMS_E_SIZE);
    m = g_prob.m;
    m.phi_am = NULL;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, WORK_LEN), VPMS_E_NULL);
    m = g_prob.m;
    assert_int_equal(vpms_ud_time_update(NULL, &m, g_work, WORK_LEN), VPMS_E_NULL);
    assert_int_equal(vpms_ud_time_update(&f, NULL, g_work, WORK_LEN), VPMS_E_NULL);
    assert_int_equal(vpms_ud_time_update(&f, &m, NULL, WORK_LEN), VPMS_E_NULL);
    static double phid[N * N], gamd[N * 4];
    for (size_t i = 0; i < n; ++i) {
        phid[i * n + i] = 1.0;
    }
    const double q1d[4] = { 1, 1, 1, 1 };
    phid[5] = nan;
    assert_int_equal(vpms_ud_time_update_dense(&f, phid, gamd, q1d, 4, g_work, WORK_LEN),
                     VPMS_E_NONFINITE);
    assert_memory_equal(snap, g_store, bytes);

    /* measurement update */
    double h[N], k[N];
    for (size_t i = 0; i < n; ++i) {
        h[i] = 0.1 * (double)i;
        k[i] = 42.0;
    }
    vpms_ud_scalar_t res = { 7.0, 7.0 };
    h[6] = nan;
    assert_int_equal(vpms_ud_update_scalar(&f, h, 1.0, 0.1, k, &res, g_work, WORK_LEN),
                     VPMS_E_NONFINITE);
    h[6] = 0.6;
    assert_int_equal(vpms_ud_update_scalar(&f, h, 0.0, 0.1, k, &res, g_work, WORK_LEN),
                     VPMS_E_RANGE);
    assert_int_equal(vpms_ud_update_scalar(&f, h, -1.0, 0.1, k, &res, g_work, WORK_LEN),
                     VPMS_E_RANGE);
    assert_int_equal(vpms_ud_update_scalar(&f, h, nan, 0.1, k, &res, g_work, WORK_LEN),
                     VPMS_E_NONFINITE);
    assert_int_equal(vpms_ud_update_scalar(&f, h, 1.0, INFINITY, k, &res, g_work, WORK_LEN),
                     VPMS_E_NONFINITE);
    assert_int_equal(vpms_ud_update_scalar(&f, h, 1.0, 0.1, NULL, &res, g_work, WORK_LEN),
                     VPMS_E_NULL);
    assert_int_equal(vpms_ud_update_scalar(&f, h, 1.0, 0.1, k, &res, g_work, 2 * n - 1),
                     VPMS_E_SIZE);
    double hm[3 * N], rm[3] = { 1.0, 1.0, 1.0 }, zm[3] = { 0.1, 0.2, 0.3 }, dx[N];
    memset(dx, 0, sizeof dx);
    for (size_t i = 0; i < 3 * n; ++i) {
        hm[i] = 0.01 * (double)i;
    }
    rm[2] = 0.0; /* the last row is bad: nothing may have been applied */
    assert_int_equal(vpms_ud_update_seq(&f, 3, hm, rm, zm, dx, NULL, g_work, WORK_LEN),
                     VPMS_E_RANGE);
    rm[2] = 1.0;
    zm[1] = nan;
    assert_int_equal(vpms_ud_update_seq(&f, 3, hm, rm, zm, dx, NULL, g_work, WORK_LEN),
                     VPMS_E_NONFINITE);
    double alpha = 5.0;
    assert_int_equal(vpms_ud_innov_var(&f, h, -1.0, &alpha, g_work, WORK_LEN), VPMS_E_RANGE);
    assert_memory_equal(snap, g_store, bytes);
    for (size_t i = 0; i < n; ++i) {
        assert_true(k[i] == 42.0);
        assert_true(dx[i] == 0.0);
    }
    assert_true(res.alpha == 7.0 && res.nis == 7.0 && alpha == 5.0);

    /* set-up functions */
    static double P[N * N];
    memset(P, 0, sizeof P);
    for (size_t i = 0; i < n; ++i) {
        P[i * n + i] = 1.0;
    }
    P[1] = P[n] = 2.0; /* |corr| > 1: indefinite */
    assert_int_equal(vpms_ud_set_cov(&f, P, g_work, WORK_LEN), VPMS_E_NOT_POSDEF);
    P[1] = nan;
    assert_int_equal(vpms_ud_set_cov(&f, P, g_work, WORK_LEN), VPMS_E_NONFINITE);
    d0[3] = -1.0;
    assert_int_equal(vpms_ud_set_diag(&f, d0), VPMS_E_RANGE);
    assert_memory_equal(snap, g_store, bytes);
    vpms_ud_t g = { 0, NULL };
    assert_int_equal(vpms_ud_init(&g, g_store, VPMS_UD_PACKED_LEN(n) - 1u, n, d0), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_init(&g, g_store, VPMS_UD_PACKED_LEN(N + 1), N + 1, d0), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_init(&g, g_store, VPMS_UD_PACKED_LEN(n), n, d0), VPMS_E_RANGE);
    assert_true(g.ud == NULL && g.n == 0);
    assert_memory_equal(snap, g_store, bytes);
    double nis = 3.0;
    assert_int_equal(vpms_ud_nis(1.0, 0.0, &nis), VPMS_E_RANGE);
    assert_int_equal(vpms_ud_nis(nan, 1.0, &nis), VPMS_E_NONFINITE);
    assert_true(nis == 3.0);
    assert_int_equal(vpms_ud_nis(2.0, 4.0, &nis), VPMS_OK);
    assert_true(nis == 1.0);
}

/* The consistency check reports (and does not repair) a bad D or U. */
static void test_check_reports(void **state)
{
    (void)state;
    const double d0[5] = { 1, 2, 3, 4, 5 };
    double st[15];
    vpms_ud_t f;
    assert_int_equal(vpms_ud_init(&f, st, 15, 5, d0), VPMS_OK);
    size_t bad = 99;
    assert_int_equal(vpms_ud_check(&f, &bad), VPMS_OK);
    assert_int_equal(bad, 5);
    st[VPMS_UD_IDX(3, 3)] = -1e-30;
    assert_int_equal(vpms_ud_check(&f, &bad), VPMS_E_NOT_POSDEF);
    assert_int_equal(bad, 3);
    assert_true(st[VPMS_UD_IDX(3, 3)] == -1e-30);
    st[VPMS_UD_IDX(3, 3)] = 4.0;
    st[VPMS_UD_IDX(1, 1)] = NAN;
    assert_int_equal(vpms_ud_check(&f, &bad), VPMS_E_NOT_POSDEF);
    assert_int_equal(bad, 1);
    st[VPMS_UD_IDX(1, 1)] = 2.0;
    st[VPMS_UD_IDX(0, 2)] = INFINITY;
    assert_int_equal(vpms_ud_check(&f, &bad), VPMS_E_NONFINITE);
    assert_int_equal(bad, 2);
    st[VPMS_UD_IDX(0, 2)] = 0.0;
    st[VPMS_UD_IDX(4, 4)] = 0.0; /* semidefinite is allowed */
    assert_int_equal(vpms_ud_check(&f, &bad), VPMS_OK);
    /* huge but finite entries (their sum overflows): still accepted */
    st[VPMS_UD_IDX(0, 3)] = DBL_MAX;
    st[VPMS_UD_IDX(1, 4)] = DBL_MAX;
    bad = 99;
    assert_int_equal(vpms_ud_check(&f, &bad), VPMS_OK);
    assert_int_equal(bad, 5);
    st[VPMS_UD_IDX(2, 4)] = -INFINITY; /* with them, an infinity is still found */
    assert_int_equal(vpms_ud_check(&f, &bad), VPMS_E_NONFINITE);
    assert_int_equal(bad, 4);
    assert_int_equal(vpms_ud_check(NULL, &bad), VPMS_E_NULL);
}

/* Vector measurement with full R: decorrelate + sequential scalars equals the
 * batch Joseph update, the closed-loop correction K z and the vector NIS. */
static void test_decorrelated_vector(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 401);
    const size_t n = 9, m = 3;
    vpms_ud_t f;
    double ones[9] = { 1, 1, 1, 1, 1, 1, 1, 1, 1 };
    assert_int_equal(vpms_ud_init(&f, g_store, VPMS_UD_PACKED_LEN(n), n, ones), VPMS_OK);
    random_spd(&r, n, g_Pd);
    assert_int_equal(vpms_ud_set_cov(&f, g_Pd, g_work, WORK_LEN), VPMS_OK);
    for (size_t i = 0; i < n * n; ++i) {
        g_P[i] = (long double)g_Pd[i];
    }
    double H[3 * 9], z[3], R[9], Hw[3 * 9], zw[3], rw[3];
    for (size_t i = 0; i < m * n; ++i) {
        H[i] = rng_normal(&r);
    }
    for (size_t i = 0; i < m; ++i) {
        z[i] = rng_normal(&r);
    }
    const double Rf[9] = { 2.0, 0.8, -0.5, 0.8, 1.5, 0.3, -0.5, 0.3, 1.0 };
    memcpy(R, Rf, sizeof R);
    memcpy(Hw, H, sizeof H);
    memcpy(zw, z, sizeof z);
    assert_int_equal(vpms_ud_decorrelate(m, n, R, Hw, zw, rw), VPMS_OK);
    double dx[9] = { 0 }, nis = 0.0;
    assert_int_equal(vpms_ud_update_seq(&f, m, Hw, rw, zw, dx, &nis, g_work, WORK_LEN), VPMS_OK);
    long double dxr[9];
    const long double nisr = refl_vector_update(n, m, H, R, z, g_P, dxr);
    assert_int_equal(vpms_ud_cov(&f, g_Pd), VPMS_OK);
    const double pe = rel_err_P(n, g_Pd, g_P), de = rel_err_vec(n, dx, dxr);
    const double ne = (double)(fabsl((long double)nis - nisr) / nisr);
    print_message("  m=3 full R: P rel err %.2e, K z rel err %.2e, NIS %.6f (ref %.6Lf, rel %.2e)\n",
                  pe, de, nis, nisr, ne);
    assert_true(pe <= 1e-12);
    assert_true(de <= 1e-12);
    assert_true(ne <= 1e-12);
    /* R not positive definite: rejected, h and z untouched. */
    double Rbad[9] = { 1, 2, 0, 2, 1, 0, 0, 0, 1 };
    memcpy(Hw, H, sizeof H);
    memcpy(zw, z, sizeof z);
    assert_int_equal(vpms_ud_decorrelate(m, n, Rbad, Hw, zw, rw), VPMS_E_NOT_POSDEF);
    assert_memory_equal(Hw, H, sizeof H);
    assert_memory_equal(zw, z, sizeof z);
}

/* The innovations and variances of a decorrelated vector in sequence, from
 * the prior alone, against the sequential Bierman updates themselves (on a
 * copy); U-D untouched; bad inputs refused with the outputs untouched. */
static void test_seq_innov(void **state)
{
    (void)state;
    static double copy[VPMS_UD_PACKED_LEN(N)], before[VPMS_UD_PACKED_LEN(N)];
    rng_t r;
    rng_seed(&r, 977);
    const size_t n = 20, m = 3;
    vpms_ud_t f, c;
    double ones[20];
    for (size_t i = 0; i < n; ++i) {
        ones[i] = 1.0;
    }
    assert_int_equal(vpms_ud_init(&f, g_store, VPMS_UD_PACKED_LEN(n), n, ones), VPMS_OK);
    random_spd(&r, n, g_Pd);
    assert_int_equal(vpms_ud_set_cov(&f, g_Pd, g_work, WORK_LEN), VPMS_OK);
    /* sparse rows, as a position fix: a few shared columns and one of its own */
    double h[3 * 20] = { 0 }, rv[3], nu[3], e[3], alpha[3], wk[3 * 20];
    const size_t cols[4] = { 4, 5, 11, 17 };
    for (size_t a = 0; a < m; ++a) {
        for (size_t t = 0; t < 4; ++t) {
            h[a * n + cols[t]] = rng_normal(&r);
        }
        h[a * n + 7 + 3 * a] = 1.0;
        rv[a] = 0.2 + 0.1 * (double)a;
        nu[a] = 2.0 * rng_normal(&r);
    }
    memcpy(before, g_store, VPMS_UD_PACKED_LEN(n) * sizeof(double));
    assert_int_equal(vpms_ud_seq_innov(&f, m, h, rv, nu, e, alpha, wk, m * n), VPMS_OK);
    assert_memory_equal(g_store, before, VPMS_UD_PACKED_LEN(n) * sizeof(double));
    assert_int_equal(vpms_ud_init(&c, copy, VPMS_UD_PACKED_LEN(n), n, ones), VPMS_OK);
    memcpy(copy, g_store, VPMS_UD_PACKED_LEN(n) * sizeof(double));
    double dx[20] = { 0 }, k[20];
    for (size_t a = 0; a < m; ++a) {
        double innov = nu[a]; /* z = nu with the prior dx = 0 */
        for (size_t j = 0; j < n; ++j) {
            innov -= h[a * n + j] * dx[j];
        }
        vpms_ud_scalar_t res;
        assert_int_equal(vpms_ud_update_scalar(&c, &h[a * n], rv[a], innov, k, &res, g_work, WORK_LEN),
                         VPMS_OK);
        const double ee = fabs(e[a] - innov) / fabs(innov), ea = fabs(alpha[a] - res.alpha) / res.alpha;
        print_message("  scalar %zu: e %.9f (seq %.9f, rel %.1e), alpha %.9f (seq %.9f, rel %.1e)\n", a,
                      e[a], innov, ee, alpha[a], res.alpha, ea);
        assert_true(ee <= 1e-12);
        assert_true(ea <= 1e-12);
        assert_true(alpha[a] > rv[a]); /* h P h^T > 0 added */
        for (size_t j = 0; j < n; ++j) {
            dx[j] += k[j] * innov;
        }
    }
    /* refusals leave e and alpha as they were */
    double e0[3], a0[3];
    memcpy(e0, e, sizeof e);
    memcpy(a0, alpha, sizeof alpha);
    rv[1] = 0.0;
    assert_int_equal(vpms_ud_seq_innov(&f, m, h, rv, nu, e, alpha, wk, m * n), VPMS_E_RANGE);
    rv[1] = 0.3;
    nu[2] = NAN;
    assert_int_equal(vpms_ud_seq_innov(&f, m, h, rv, nu, e, alpha, wk, m * n), VPMS_E_NONFINITE);
    nu[2] = 1.0;
    assert_int_equal(vpms_ud_seq_innov(&f, 0, h, rv, nu, e, alpha, wk, m * n), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_seq_innov(&f, m, h, rv, nu, e, alpha, wk, m * n - 1u), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_seq_innov(&f, m, h, rv, NULL, e, alpha, wk, m * n), VPMS_E_NULL);
    assert_int_equal(vpms_ud_seq_innov(NULL, m, h, rv, nu, e, alpha, wk, m * n), VPMS_E_NULL);
    assert_int_equal(vpms_ud_seq_innov(&f, m, NULL, rv, nu, e, alpha, wk, m * n), VPMS_E_NULL);
    assert_int_equal(vpms_ud_seq_innov(&f, m, h, NULL, nu, e, alpha, wk, m * n), VPMS_E_NULL);
    assert_int_equal(vpms_ud_seq_innov(&f, m, h, rv, nu, NULL, alpha, wk, m * n), VPMS_E_NULL);
    assert_int_equal(vpms_ud_seq_innov(&f, m, h, rv, nu, e, NULL, wk, m * n), VPMS_E_NULL);
    assert_int_equal(vpms_ud_seq_innov(&f, m, h, rv, nu, e, alpha, NULL, m * n), VPMS_E_NULL);
    assert_int_equal(vpms_ud_seq_innov(&f, (size_t)VPMS_UD_MAX_M + 1u, h, rv, nu, e, alpha, wk, m * n),
                     VPMS_E_SIZE);
    const double h5 = h[5];
    h[5] = INFINITY;
    assert_int_equal(vpms_ud_seq_innov(&f, m, h, rv, nu, e, alpha, wk, m * n), VPMS_E_NONFINITE);
    h[5] = h5;
    rv[0] = NAN;
    assert_int_equal(vpms_ud_seq_innov(&f, m, h, rv, nu, e, alpha, wk, m * n), VPMS_E_NONFINITE);
    rv[0] = 0.2;
    assert_memory_equal(e, e0, sizeof e);
    assert_memory_equal(alpha, a0, sizeof alpha);
    /* m = 2 (the general accumulation, not the m = 3 one): the first two
     * scalars of a sequence do not depend on the rows after them */
    double e2[2], al2[2];
    assert_int_equal(vpms_ud_seq_innov(&f, 2u, h, rv, nu, e2, al2, wk, m * n), VPMS_OK);
    for (size_t a = 0; a < 2u; ++a) {
        assert_true(fabs(e2[a] - e0[a]) <= 1e-12 * fabs(e0[a]));
        assert_true(fabs(al2[a] - a0[a]) <= 1e-12 * a0[a]);
    }
}

/* Read-out helpers and the innovation variance against the expanded P. */
static void test_helpers(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 501);
    const size_t n = 51;
    vpms_ud_t f;
    double d[N], h[N];
    for (size_t i = 0; i < n; ++i) {
        d[i] = 1.0;
    }
    assert_int_equal(vpms_ud_init(&f, g_store, VPMS_UD_PACKED_LEN(n), n, d), VPMS_OK);
    static double P0[N * N], P1[N * N];
    random_spd(&r, n, P0);
    assert_int_equal(vpms_ud_set_cov(&f, P0, g_work, WORK_LEN), VPMS_OK);
    assert_int_equal(vpms_ud_cov(&f, P1), VPMS_OK);
    assert_int_equal(vpms_ud_cov_diag(&f, d), VPMS_OK);
    double e = 0.0, ed = 0.0, mx = 0.0;
    for (size_t i = 0; i < n * n; ++i) {
        e = fmax(e, fabs(P1[i] - P0[i]));
        mx = fmax(mx, fabs(P0[i]));
    }
    for (size_t i = 0; i < n; ++i) {
        ed = fmax(ed, fabs(d[i] - P0[i * n + i]) / P0[i * n + i]);
        h[i] = rng_normal(&r);
    }
    double alpha = 0.0;
    assert_int_equal(vpms_ud_innov_var(&f, h, 0.3, &alpha, g_work, WORK_LEN), VPMS_OK);
    long double a = 0.3L;
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            a += (long double)h[i] * P0[i * n + j] * h[j];
        }
    }
    const double ea = (double)(fabsl(alpha - a) / a);
    print_message("  set_cov/cov round trip rel %.2e, cov_diag rel %.2e, innov var rel %.2e\n",
                  e / mx, ed, ea);
    assert_true(e / mx <= 1e-13);
    assert_true(ed <= 1e-13);
    assert_true(ea <= 1e-13);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_dense),
        cmocka_unit_test(test_random_structured),
        cmocka_unit_test(test_ill_conditioned),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_check_reports),
        cmocka_unit_test(test_decorrelated_vector),
        cmocka_unit_test(test_seq_innov),
        cmocka_unit_test(test_helpers),
    };
    return cmocka_run_group_tests_name("ud", tests, NULL, NULL);
}
