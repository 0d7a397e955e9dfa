/* Error models (errmodel.h): F and G against numerical Jacobians of the
 * nonlinear error dynamics, Phi and Gamma against a dense matrix exponential,
 * H against the measurement function, permutation, Q, P0, estimates, bad input. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "vpms/errmodel.h"
#include "vpms/geodesy.h"
#include "vpms/ud.h"
#include "rng.h"

#define NN VPMS_EM_N_MAX
#define QQ VPMS_EM_Q_MAX
#define DMAX (NN + QQ)
#define PI 3.14159265358979323846

/* ---- specs used throughout -------------------------------------------------- */

static vpms_imu_spec_t g_imu;
static vpms_ds_spec_t g_ds;
static vpms_ns_spec_t g_ns;
static vpms_init_sigma_t g_init;

static void specs(void)
{
    g_imu.gyro_bias_sigma_rad_s = 1.5e-6;
    g_imu.gyro_arw_rad_s_rthz = 4.6e-8;
    g_imu.gyro_markov_sigma_rad_s = 2.0e-6;
    g_imu.gyro_markov_tau_s = 0.5;  /* short: mu T visible in the series tests */
    g_imu.gyro_scale_sigma = 1e-4;
    g_imu.gyro_mis_sigma_rad = 2e-4;
    g_imu.acc_bias_sigma_mps2 = 1e-3;
    g_imu.acc_vrw_mps2_rthz = 3.2e-5;
    g_imu.acc_markov_sigma_mps2 = 5e-4;
    g_imu.acc_markov_tau_s = 2.0;
    g_imu.acc_scale_sigma = 3e-4;
    g_imu.acc_mis_sigma_rad = 4e-4;
    g_imu.max_rate_rad_s = 35.0;
    g_imu.max_specific_force_mps2 = 160.0;
    g_ds.bias_sigma_m = 0.02;
    g_ds.white_sigma_m = 0.015;
    g_ds.markov_sigma_m = 0.002;
    g_ds.markov_tau_s = 0.25;
    g_ds.scale_sigma = 1e-3;
    g_ds.mis_sigma_rad = 5e-4;
    g_ds.max_range_m = 50.0;
    g_ns.position_sigma_m = 0.01;
    g_ns.lever_sigma_m = 0.03;
    g_ns.virtual_sigma_m = 0.005;
    g_ns.max_age_s = 0.5;
    g_init.theta_sigma_rad = 1e-2;
    g_init.du_sigma_mps = 0.05;
    g_init.dr_sigma_m = 10.0;
}

static void model(vpms_em_kind_t kind, vpms_em_model_t *m)
{
    specs();
    assert_int_equal(vpms_em_model_init(m, kind, &g_imu, &g_ds, &g_ns, &g_init), VPMS_OK);
}

/* ---- small 3x3 helpers (independent of vmath) ------------------------------- */

static void skew(const double a[3], double k[3][3])
{
    k[0][0] = 0.0;   k[0][1] = -a[2]; k[0][2] = a[1];
    k[1][0] = a[2];  k[1][1] = 0.0;   k[1][2] = -a[0];
    k[2][0] = -a[1]; k[2][1] = a[0];  k[2][2] = 0.0;
}

static void mul33(const double a[3][3], const double b[3][3], double c[3][3])
{
    double t[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            t[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
    memcpy(c, t, sizeof t);
}

static void mul33t(const double a[3][3], const double b[3][3], double c[3][3]) /* a b^T */
{
    double t[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            t[i][j] = a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2];
    memcpy(c, t, sizeof t);
}

static void mulv(const double a[3][3], const double v[3], double o[3])
{
    double t[3];
    for (int i = 0; i < 3; ++i)
        t[i] = a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2];
    memcpy(o, t, sizeof t);
}

static void cross(const double a[3], const double b[3], double c[3])
{
    double t[3] = { a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                    a[0] * b[1] - a[1] * b[0] };
    memcpy(c, t, sizeof t);
}

/* Rodrigues: exp([phi x]) */
static void rot(const double phi[3], double r[3][3])
{
    const double a = sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]);
    double k[3][3], k2[3][3], s1, s2;
    if (a < 1e-4) {
        s1 = 1.0 - a * a / 6.0 + a * a * a * a / 120.0;
        s2 = 0.5 - a * a / 24.0 + a * a * a * a / 720.0;
    } else {
        s1 = sin(a) / a;
        s2 = (1.0 - cos(a)) / (a * a);
    }
    skew(phi, k);
    mul33(k, k, k2);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            r[i][j] = (i == j ? 1.0 : 0.0) + s1 * k[i][j] + s2 * k2[i][j];
}

static void solve33(const double a[3][3], const double b[3], double x[3])
{
    const double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
                       - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                       + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    for (int c = 0; c < 3; ++c) {
        double m[3][3];
        memcpy(m, a, sizeof m);
        for (int r = 0; r < 3; ++r)
            m[r][c] = b[r];
        x[c] = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])) / det;
    }
}

/* ---- the nonlinear error dynamics (paper order) ----------------------------- */

typedef struct {
    double a[3][3]; /* true A_O/E */
    double u[3];    /* true U, ECS */
    double r[3];    /* true R, ECS */
    double w[3];    /* true absolute body rate */
    double n[3];    /* true specific force, body */
} truth_t;

static const int k_gmis[6][2] = { { 0, 1 }, { 0, 2 }, { 1, 0 }, { 1, 2 }, { 2, 0 }, { 2, 1 } };
static const int k_amis[3][2] = { { 0, 1 }, { 2, 0 }, { 2, 1 } };

/* d/dt (computed - true) in error coordinates for error state dx and noise wn
 * (dense-G column order). theta by A_C = exp(-K_theta) A (first-order equal to
 * the (E - K_theta) A of the conventions), theta' from the exact SO(3) Jacobian. */
static void err_dyn(int n, const truth_t *t, const double *dx, const double *wn, double *out)
{
    const double uvec[3] = { 0.0, 0.0, VPMS_EARTH_RATE_RAD_S };
    double dkg[3][3] = { { 0 } }, dka[3][3] = { { 0 } };
    double wm[3], nm[3], mth[3], ac[3][3], ad[3][3], acd[3][3], kw[3][3], ku[3][3];
    double tmp[3][3], mdot[3][3], mm[3][3], s[3][3], v[3], jl[3][3], phid[3];
    for (int k = 0; k < 3; ++k) {
        dkg[k][k] = dx[VPMS_X_GYRO_SCALE + k];
        dka[k][k] = dx[VPMS_X_ACC_SCALE + k];
        dka[k_amis[k][0]][k_amis[k][1]] = dx[VPMS_X_ACC_MIS + k];
    }
    for (int k = 0; k < 6; ++k)
        dkg[k_gmis[k][0]][k_gmis[k][1]] = dx[VPMS_X_GYRO_MIS + k];
    mulv(dkg, t->w, wm);
    mulv(dka, t->n, nm);
    for (int k = 0; k < 3; ++k) {
        wm[k] += t->w[k] + dx[VPMS_X_GYRO_SYS + k] + dx[VPMS_X_GYRO_STOC + k] + wn[VPMS_EM_W_GYRO + k];
        nm[k] += t->n[k] + dx[VPMS_X_ACC_SYS + k] + dx[VPMS_X_ACC_STOC + k] + wn[VPMS_EM_W_ACC + k];
        mth[k] = -dx[VPMS_X_THETA + k];
    }
    {
        double rm[3][3];
        rot(mth, rm);
        mul33(rm, t->a, ac);
    }
    /* A' = -[u x] A + A [w x] for truth and computed */
    skew(uvec, ku);
    skew(t->w, kw);
    mul33(ku, t->a, tmp);
    mul33(t->a, kw, ad);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            ad[i][j] -= tmp[i][j];
    skew(wm, kw);
    mul33(ku, ac, tmp);
    mul33(ac, kw, acd);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            acd[i][j] -= tmp[i][j];
    /* M = A_C A^T = exp(K_phi), phi = -theta; M' M^T = K_{J_l(phi) phi'} */
    mul33t(acd, t->a, mdot);
    mul33t(ac, ad, tmp);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            mdot[i][j] += tmp[i][j];
    mul33t(ac, t->a, mm);
    mul33t(mdot, mm, s);
    v[0] = 0.5 * (s[2][1] - s[1][2]);
    v[1] = 0.5 * (s[0][2] - s[2][0]);
    v[2] = 0.5 * (s[1][0] - s[0][1]);
    {
        const double a = sqrt(mth[0] * mth[0] + mth[1] * mth[1] + mth[2] * mth[2]);
        double k[3][3], k2[3][3], c1, c2;
        if (a < 1e-3) {
            c1 = 0.5 - a * a / 24.0;
            c2 = 1.0 / 6.0 - a * a / 120.0;
        } else {
            c1 = (1.0 - cos(a)) / (a * a);
            c2 = (a - sin(a)) / (a * a * a);
        }
        skew(mth, k);
        mul33(k, k, k2);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                jl[i][j] = (i == j ? 1.0 : 0.0) + c1 * k[i][j] + c2 * k2[i][j];
        solve33(jl, v, phid);
    }
    for (int i = 0; i < n; ++i)
        out[i] = 0.0;
    {
        double uc[3], rc[3], cu[3], ct[3], fc[3], ft[3], gc[3], gt[3];
        for (int k = 0; k < 3; ++k) {
            uc[k] = t->u[k] + dx[VPMS_X_DU + k];
            rc[k] = t->r[k] + dx[VPMS_X_DR + k];
        }
        assert_int_equal(vpms_geo_gravity_ecef(rc, gc), VPMS_OK);
        assert_int_equal(vpms_geo_gravity_ecef(t->r, gt), VPMS_OK);
        cross(uvec, uc, cu);
        cross(uvec, t->u, ct);
        mulv(ac, nm, fc);
        mulv(t->a, t->n, ft);
        for (int k = 0; k < 3; ++k) {
            out[VPMS_X_THETA + k] = -phid[k];
            out[VPMS_X_DU + k] = (-2.0 * cu[k] + fc[k] + gc[k]) - (-2.0 * ct[k] + ft[k] + gt[k]);
            out[VPMS_X_DR + k] = dx[VPMS_X_DU + k];
        }
    }
    {
        const double mug = 1.0 / g_imu.gyro_markov_tau_s, mua = 1.0 / g_imu.acc_markov_tau_s;
        const double mud = 1.0 / g_ds.markov_tau_s;
        for (int k = 0; k < 3; ++k) {
            out[VPMS_X_GYRO_STOC + k] = -mug * dx[VPMS_X_GYRO_STOC + k]
                + g_imu.gyro_markov_sigma_rad_s * sqrt(2.0 * mug) * wn[VPMS_EM_W_GYRO_MARKOV + k];
            out[VPMS_X_ACC_STOC + k] = -mua * dx[VPMS_X_ACC_STOC + k]
                + g_imu.acc_markov_sigma_mps2 * sqrt(2.0 * mua) * wn[VPMS_EM_W_ACC_MARKOV + k];
            if (n == VPMS_X2_N)
                out[VPMS_X_DS_STOC + k] = -mud * dx[VPMS_X_DS_STOC + k]
                    + g_ds.markov_sigma_m * sqrt(2.0 * mud) * wn[VPMS_EM_W_DS_MARKOV + k];
        }
    }
}

/* Step of the central difference for paper state j. */
static double fd_step(int j)
{
    if (j < VPMS_X_DU) return 1e-4;             /* theta: the only nonlinear input ... */
    if (j < VPMS_X_DR) return 1e-2;
    if (j < VPMS_X_GYRO_SYS) return 10.0;       /* ... besides gravity */
    return 1e-3;                                /* the rest enters linearly */
}

static void random_rotation(rng_t *r, double a[3][3])
{
    double phi[3];
    for (int k = 0; k < 3; ++k)
        phi[k] = rng_range(r, -PI / 2.0, PI / 2.0);
    rot(phi, a);
}

/* Truth states: stationary on the ground, cruise, vibrating wing tip. */
static void make_truth(int which, truth_t *t)
{
    rng_t r;
    double llh[3];
    rng_seed(&r, 1000u + (uint64_t)which);
    random_rotation(&r, t->a);
    if (which == 0) {
        llh[0] = 0.9; llh[1] = 0.4; llh[2] = 120.0;
    } else if (which == 1) {
        llh[0] = -0.3; llh[1] = 2.5; llh[2] = 9000.0;
    } else {
        llh[0] = 0.7; llh[1] = -1.2; llh[2] = 3000.0;
    }
    assert_int_equal(vpms_geo_to_ecef(llh, t->r), VPMS_OK);
    if (which == 0) {
        /* at rest: w = A^T u, n = -A^T g */
        const double uvec[3] = { 0.0, 0.0, VPMS_EARTH_RATE_RAD_S };
        double g[3];
        assert_int_equal(vpms_geo_gravity_ecef(t->r, g), VPMS_OK);
        for (int k = 0; k < 3; ++k) {
            t->u[k] = 0.0;
            t->w[k] = t->a[0][k] * uvec[0] + t->a[1][k] * uvec[1] + t->a[2][k] * uvec[2];
            t->n[k] = -(t->a[0][k] * g[0] + t->a[1][k] * g[1] + t->a[2][k] * g[2]);
        }
    } else if (which == 1) {
        const double u[3] = { 120.0, -180.0, 35.0 }, w[3] = { 0.02, -0.01, 0.015 };
        const double n[3] = { 0.4, 9.9, -0.3 };
        memcpy(t->u, u, sizeof u); memcpy(t->w, w, sizeof w); memcpy(t->n, n, sizeof n);
    } else {
        /* wing tip at a vibration peak: |w| ~ 1 rad/s, |n| ~ 15 m/s^2 */
        const double u[3] = { -150.0, 90.0, 160.0 }, w[3] = { 0.6, -0.5, 0.7 };
        const double n[3] = { 3.0, 12.0, -8.0 };
        memcpy(t->u, u, sizeof u); memcpy(t->w, w, sizeof w); memcpy(t->n, n, sizeof n);
    }
}

static void lin_of_truth(const truth_t *t, vpms_em_lin_t *lin)
{
    vpms_em_accum_t acc;
    vpms_em_accum_reset(&acc);
    assert_int_equal(vpms_em_accum_add(&acc, t->a, t->w, t->n, t->r), VPMS_OK);
    assert_int_equal(vpms_em_accum_mean(&acc, lin), VPMS_OK);
}

static double g_f[NN][NN], g_g[NN][QQ], g_fn[NN][NN], g_gn[NN][QQ];

static int is_gravity_entry(int i, int j)
{
    return i >= VPMS_X_DU && i < VPMS_X_DR && j >= VPMS_X_DR && j < VPMS_X_GYRO_SYS;
}

/* Magnitude of the terms summed in row i (sets the rounding floor). */
static double row_scale(const truth_t *t, int i)
{
    if (i >= VPMS_X_DU && i < VPMS_X_DR)
        return 30.0 + 2.0 * VPMS_EARTH_RATE_RAD_S * sqrt(t->u[0] * t->u[0] + t->u[1] * t->u[1] + t->u[2] * t->u[2]);
    return 2.0;
}

static void check_fg(vpms_em_kind_t kind, int which)
{
    vpms_em_model_t m;
    vpms_em_lin_t lin;
    truth_t t;
    double dx[NN], wn[QQ], fp[NN], fm[NN];
    double worst = 0.0, worst_g = 0.0, grav = 0.0;
    int n;
    model(kind, &m);
    n = m.n;
    make_truth(which, &t);
    lin_of_truth(&t, &lin);
    assert_int_equal(vpms_em_continuous(&m, &lin, g_f, g_g), VPMS_OK);
    memset(dx, 0, sizeof dx);
    memset(wn, 0, sizeof wn);
    for (int j = 0; j < n; ++j) {
        const double h = fd_step(j);
        dx[j] = h;
        err_dyn(n, &t, dx, wn, fp);
        dx[j] = -h;
        err_dyn(n, &t, dx, wn, fm);
        dx[j] = 0.0;
        for (int i = 0; i < n; ++i)
            g_fn[i][j] = (fp[i] - fm[i]) / (2.0 * h);
    }
    for (int j = 0; j < m.q; ++j) {
        const double h = 1e-3;
        wn[j] = h;
        err_dyn(n, &t, dx, wn, fp);
        wn[j] = -h;
        err_dyn(n, &t, dx, wn, fm);
        wn[j] = 0.0;
        for (int i = 0; i < n; ++i)
            g_gn[i][j] = (fp[i] - fm[i]) / (2.0 * h);
    }
    {
        const double r2 = t.r[0] * t.r[0] + t.r[1] * t.r[1] + t.r[2] * t.r[2];
        const double w02 = VPMS_WGS84_GM / (r2 * sqrt(r2));
        for (int i = 0; i < n; ++i) {
            for (int j = 0; j < n; ++j) {
                const double d = fabs(g_f[i][j] - g_fn[i][j]);
                if (is_gravity_entry(i, j)) {
                    /* paper's -w0^2 (E - 3 I I^T) against the exact gradient of
                     * WGS-84 normal gravity: J2, centrifugal and the ellipsoidal
                     * (not geocentric) vertical, each < 1 % of w0^2. */
                    grav = fmax(grav, d / w02);
                    if (d > 0.02 * w02)
                        fprintf(stderr, "gravity F[%d][%d] = %.6e, numeric %.6e\n", i, j, g_f[i][j], g_fn[i][j]);
                    assert_true(d <= 0.02 * w02);
                } else {
                    /* central differences: theta enters at second order
                     * (h^2 = 1e-8, relative), everything else linearly; the
                     * rounding floor is eps * (row terms) / h. */
                    const double tol = 1e-8 * fabs(g_fn[i][j]) + 4.0 * 2.2e-16 * row_scale(&t, i) / fd_step(j);
                    worst = fmax(worst, d / tol);
                    if (d > tol)
                        fprintf(stderr, "kind %d state %d: F[%d][%d] = %.9e, numeric %.9e\n", (int)kind, which, i, j, g_f[i][j], g_fn[i][j]);
                    assert_true(d <= tol);
                }
            }
            for (int j = 0; j < m.q; ++j) {
                const double d = fabs(g_g[i][j] - g_gn[i][j]);
                const double tol = 1e-12 * fabs(g_gn[i][j]) + 4.0 * 2.2e-16 * row_scale(&t, i) / 1e-3;
                worst_g = fmax(worst_g, d / tol);
                if (d > tol)
                    fprintf(stderr, "G[%d][%d] = %.9e, numeric %.9e\n", i, j, g_g[i][j], g_gn[i][j]);
                assert_true(d <= tol);
            }
        }
    }
    printf("  kind %d state %d: max |F - Fnum|/tol %.3f, G %.3f, gravity block |dF|/w0^2 %.4f\n",
           (int)kind, which, worst, worst_g, grav);
}

static void test_fg_jacobian(void **state)
{
    (void)state;
    for (int which = 0; which < 3; ++which) {
        check_fg(VPMS_EM_IMU2, which);
        check_fg(VPMS_EM_IMU1, which);
    }
}

/* ---- dense matrices for the discrete reference ------------------------------ */

static double g_x[DMAX][DMAX], g_ref[DMAX][DMAX], g_absx[DMAX][DMAX];
static double g_poly[VPMS_EM_ORDER_MAX + 1][DMAX][DMAX]; /* P_{N+1}(X), N = 1..6 */
static double g_tail[VPMS_EM_ORDER_MAX + 1][DMAX][DMAX]; /* sum_{k >= N+2} |X|^k / k! */
static double g_expabs[DMAX][DMAX];
static double g_t1[DMAX][DMAX], g_t2[DMAX][DMAX], g_t3[DMAX][DMAX];

static void mmul(int d, double a[DMAX][DMAX], double b[DMAX][DMAX], double c[DMAX][DMAX])
{
    static double t[DMAX][DMAX];
    for (int i = 0; i < d; ++i)
        for (int j = 0; j < d; ++j) {
            double s = 0.0;
            for (int k = 0; k < d; ++k)
                s += a[i][k] * b[k][j];
            t[i][j] = s;
        }
    for (int i = 0; i < d; ++i)
        for (int j = 0; j < d; ++j)
            c[i][j] = t[i][j];
}

/* exp(X): scaling and squaring, Taylor degree 24 on |X / 2^s|_1 <= 1/8. */
static void expm(int d, double x[DMAX][DMAX], double out[DMAX][DMAX])
{
    double nrm = 0.0, sc = 1.0;
    int s = 0;
    for (int j = 0; j < d; ++j) {
        double c = 0.0;
        for (int i = 0; i < d; ++i)
            c += fabs(x[i][j]);
        nrm = fmax(nrm, c);
    }
    while (nrm * sc > 0.125 && s < 60) {
        sc *= 0.5;
        ++s;
    }
    for (int i = 0; i < d; ++i)
        for (int j = 0; j < d; ++j) {
            g_t1[i][j] = x[i][j] * sc;
            out[i][j] = (i == j) ? 1.0 : 0.0;
        }
    for (int k = 24; k >= 1; --k) {
        mmul(d, g_t1, out, g_t2);
        for (int i = 0; i < d; ++i)
            for (int j = 0; j < d; ++j)
                out[i][j] = (i == j ? 1.0 : 0.0) + g_t2[i][j] / k;
    }
    for (int k = 0; k < s; ++k)
        mmul(d, out, out, out);
}

/* The Taylor polynomials P_{N+1}(X), the tails of |X| and exp(|X|). */
static void series(int d)
{
    for (int i = 0; i < d; ++i)
        for (int j = 0; j < d; ++j) {
            g_absx[i][j] = fabs(g_x[i][j]);
            g_t1[i][j] = (i == j) ? 1.0 : 0.0; /* X^k / k! */
            g_t3[i][j] = g_t1[i][j];           /* |X|^k / k! */
            g_expabs[i][j] = g_t3[i][j];
            for (int nn = 0; nn <= VPMS_EM_ORDER_MAX; ++nn) {
                g_poly[nn][i][j] = g_t1[i][j];
                g_tail[nn][i][j] = 0.0;
            }
        }
    for (int k = 1; k <= 60; ++k) {
        mmul(d, g_x, g_t1, g_t2);
        for (int i = 0; i < d; ++i)
            for (int j = 0; j < d; ++j)
                g_t1[i][j] = g_t2[i][j] / k;
        mmul(d, g_absx, g_t3, g_t2);
        for (int i = 0; i < d; ++i)
            for (int j = 0; j < d; ++j) {
                g_t3[i][j] = g_t2[i][j] / k;
                g_expabs[i][j] += g_t3[i][j];
                for (int nn = 1; nn <= VPMS_EM_ORDER_MAX; ++nn) {
                    if (k <= nn + 1)
                        g_poly[nn][i][j] += g_t1[i][j];
                    else
                        g_tail[nn][i][j] += g_t3[i][j];
                }
            }
    }
}

/* Dense-G column of the drive of internal Markov state s. */
static int drive_col(vpms_em_kind_t kind, int s)
{
    const int p = vpms_em_paper_index(kind, s);
    if (p >= VPMS_X_GYRO_STOC && p < VPMS_X_GYRO_STOC + 3) return VPMS_EM_W_GYRO_MARKOV + p - VPMS_X_GYRO_STOC;
    if (p >= VPMS_X_ACC_STOC && p < VPMS_X_ACC_STOC + 3) return VPMS_EM_W_ACC_MARKOV + p - VPMS_X_ACC_STOC;
    if (kind == VPMS_EM_IMU2 && p >= VPMS_X_DS_STOC && p < VPMS_X_DS_STOC + 3) return VPMS_EM_W_DS_MARKOV + p - VPMS_X_DS_STOC;
    return -1;
}

/* The structured result as dense Phi (n x n) and Gamma (n x q), internal order. */
static void disc_dense(const vpms_em_model_t *m, const vpms_em_disc_t *d, int with_markov_a,
                       double phi[NN][NN], double gam[NN][QQ])
{
    const int n = m->n, nm = m->nm;
    memset(phi, 0, sizeof(double) * NN * NN);
    memset(gam, 0, sizeof(double) * NN * QQ);
    for (int r = 0; r < VPMS_EM_NA; ++r) {
        for (int c = 0; c < VPMS_EM_NA; ++c)
            phi[r][c] = d->phi_aa[r][c];
        for (int c = 0; c < VPMS_EM_NMC; ++c) {
            phi[r][VPMS_EM_NA + nm - VPMS_EM_NMC + c] = d->phi_am[r][c];
            if (with_markov_a)
                gam[r][drive_col(m->kind, VPMS_EM_NA + nm - VPMS_EM_NMC + c)] = d->gamma_a_markov[r][c];
        }
        for (int c = 0; c < VPMS_EM_NBC; ++c)
            phi[r][n - VPMS_EM_NBC + c] = d->phi_ab[r][c];
        for (int c = 0; c < VPMS_EM_QW; ++c)
            gam[r][c] = d->gamma_a[r][c];
    }
    for (int k = 0; k < nm; ++k) {
        phi[VPMS_EM_NA + k][VPMS_EM_NA + k] = d->markov_phi[k];
        gam[VPMS_EM_NA + k][drive_col(m->kind, VPMS_EM_NA + k)] = d->markov_gamma[k];
    }
    for (int k = VPMS_EM_NA + nm; k < n; ++k)
        phi[k][k] = 1.0;
}

static double g_phid[NN][NN], g_gamd[NN][QQ];

/* X = [[F, G], [0, 0]] T in internal order (G columns as the dense G). */
static void build_x(const vpms_em_model_t *m, const vpms_em_lin_t *lin, double t_s)
{
    const int n = m->n;
    assert_int_equal(vpms_em_continuous(m, lin, g_f, g_g), VPMS_OK);
    memset(g_x, 0, sizeof g_x);
    for (int i = 0; i < n; ++i) {
        const int pi = vpms_em_paper_index(m->kind, i);
        for (int j = 0; j < n; ++j)
            g_x[i][j] = g_f[pi][vpms_em_paper_index(m->kind, j)] * t_s;
        for (int j = 0; j < m->q; ++j)
            g_x[i][n + j] = g_g[pi][j] * t_s;
    }
}

static void check_disc(vpms_em_kind_t kind, int which, double t_s)
{
    vpms_em_model_t m;
    vpms_em_lin_t lin;
    vpms_em_disc_t dd;
    truth_t t;
    double prev_err = 0.0;
    int n, d;
    model(kind, &m);
    n = m.n;
    d = n + m.q;
    make_truth(which, &t);
    lin_of_truth(&t, &lin);
    build_x(&m, &lin, t_s);
    expm(d, g_x, g_ref);
    series(d);
    for (int order = VPMS_EM_ORDER_MIN; order <= VPMS_EM_ORDER_MAX; ++order) {
        double worst_poly = 0.0, worst_tail = 0.0;
        assert_int_equal(vpms_em_discretize(&m, &lin, t_s, order, &dd), VPMS_OK);
        { /* the caller's-scratch form (any prior content): the same bytes */
            static vpms_em_disc_work_t ws;
            vpms_em_disc_t dw;
            memset(&ws, 0xA5, sizeof ws);
            memset(&dw, 0, sizeof dw);
            assert_int_equal(vpms_em_discretize_ws(&m, &lin, t_s, order, &dw, &ws), VPMS_OK);
            const size_t o = offsetof(vpms_em_disc_t, phi_aa); /* past the ints' padding */
            assert_true(dw.n == dd.n && dw.nm == dd.nm && dw.nb == dd.nb);
            assert_memory_equal((const char *)&dw + o, (const char *)&dd + o, sizeof dd - o);
        }
        disc_dense(&m, &dd, 1, g_phid, g_gamd);
        for (int i = 0; i < n; ++i) {
            for (int j = 0; j < d; ++j) {
                const double v = j < n ? g_phid[i][j] : g_gamd[i][j - n];
                const double round = 1e-13 * g_expabs[i][j];
                const double dp = fabs(v - g_poly[order][i][j]);
                const double de = fabs(v - g_ref[i][j]);
                /* exactly the degree-(N+1) Taylor polynomial of the augmented X */
                if (dp > round)
                    fprintf(stderr, "N=%d [%d][%d]: %.15e vs poly %.15e\n", order, i, j, v, g_poly[order][i][j]);
                assert_true(dp <= round);
                /* and within the rigorous remainder bound of exp(X) */
                if (de > g_tail[order][i][j] + 2.0 * round)
                    fprintf(stderr, "N=%d [%d][%d]: %.15e vs exp %.15e, bound %.3e\n", order, i, j, v, g_ref[i][j], g_tail[order][i][j]);
                assert_true(de <= g_tail[order][i][j] + 2.0 * round);
                worst_poly = fmax(worst_poly, dp / round);
                if (g_tail[order][i][j] > 0.0)
                    worst_tail = fmax(worst_tail, de / (g_tail[order][i][j] + 2.0 * round));
            }
        }
        /* the y rows of Phi are [0, E] in the reference too */
        for (int i = n - m.nb; i < n; ++i)
            for (int j = 0; j < d; ++j)
                assert_true(fabs(g_ref[i][j] - (i == j ? 1.0 : 0.0)) <= 1e-15);
        /* a real truncation error that shrinks with N until rounding, in
         * sigma units: |err_ij| w_j / w_i with w = sqrt(P0) for states and
         * sqrt(Q1) for noise inputs (the effect of a 1-sigma j on i in sigma_i) */
        {
            double e = 0.0, floor = 0.0;
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < d; ++j) {
                    const double v = j < n ? g_phid[i][j] : g_gamd[i][j - n];
                    const double wj = j < n ? sqrt(m.p0[j]) : sqrt(m.q_cont[j - n] / t_s);
                    const double sc = wj / sqrt(m.p0[i]);
                    e = fmax(e, fabs(v - g_ref[i][j]) * sc);
                    floor = fmax(floor, 1e-13 * g_expabs[i][j] * sc);
                }
            if (order > 1 && prev_err > floor)
                assert_true(e < 0.5 * prev_err);
            prev_err = e;
            printf("  kind %d state %d T %.3f N %d: |err - P_N+1|/roundoff %.3f, |err - exp|/bound %.3f, err (sigma units) %.3e\n",
                   (int)kind, which, t_s, order, worst_poly, worst_tail, e);
        }
    }
}

static void test_disc_against_expm(void **state)
{
    (void)state;
    check_disc(VPMS_EM_IMU2, 2, 0.01);
    check_disc(VPMS_EM_IMU1, 2, 0.01);
    check_disc(VPMS_EM_IMU2, 1, 0.1);
    check_disc(VPMS_EM_IMU1, 0, 0.05);
}

/* The UD model binding: one vpms_ud_time_update equals the dense
 * Phi P Phi^T + Gamma Q1 Gamma^T with the Markov drives entering the Markov
 * rows only (what ud.h's model represents). */
static double g_p[NN * NN], g_pud[NN * NN], g_pref[NN * NN], g_store[VPMS_UD_PACKED_LEN(NN)];
static double g_work[VPMS_UD_WORK_LEN(NN, NN, 24) + VPMS_UD_PACKED_LEN(NN)];

static void test_ud_binding(void **state)
{
    (void)state;
    for (int kk = 0; kk < 2; ++kk) {
        const vpms_em_kind_t kind = kk ? VPMS_EM_IMU2 : VPMS_EM_IMU1;
        vpms_em_model_t m;
        vpms_em_lin_t lin;
        vpms_em_disc_t dd;
        vpms_ud_model_t um;
        vpms_ud_t f;
        truth_t t;
        rng_t r;
        const double t_s = 0.01;
        double q1[QQ], worst = 0.0;
        int n;
        model(kind, &m);
        n = m.n;
        make_truth(2, &t);
        lin_of_truth(&t, &lin);
        assert_int_equal(vpms_em_discretize(&m, &lin, t_s, 3, &dd), VPMS_OK);
        assert_int_equal(vpms_em_ud_model(&dd, &um), VPMS_OK);
        assert_int_equal(um.nx, 9);
        assert_int_equal(um.nm, (size_t)m.nm);
        assert_int_equal(um.nb, (size_t)m.nb);
        assert_int_equal(um.nmc, 6);
        assert_int_equal(um.nbc, 21);
        assert_int_equal(um.q, 6);
        /* a full correlated P: sigma_i sigma_j * (B B^T / n + E)/2 normalised */
        rng_seed(&r, 77u);
        {
            static double b[NN][NN];
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j)
                    b[i][j] = rng_normal(&r);
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    double s = 0.0;
                    for (int k = 0; k < n; ++k)
                        s += b[i][k] * b[j][k];
                    s = s / n + (i == j ? 1.0 : 0.0);
                    g_p[i * n + j] = s * sqrt(m.p0[i] * m.p0[j]) * 0.5;
                }
        }
        assert_int_equal(vpms_ud_init(&f, g_store, VPMS_UD_PACKED_LEN(NN), (size_t)n, m.p0), VPMS_OK);
        assert_int_equal(vpms_ud_set_cov(&f, g_p, g_work, sizeof g_work / sizeof g_work[0]), VPMS_OK);
        assert_int_equal(vpms_ud_time_update(&f, &um, g_work, sizeof g_work / sizeof g_work[0]), VPMS_OK);
        assert_int_equal(vpms_ud_cov(&f, g_pud), VPMS_OK);
        disc_dense(&m, &dd, 0, g_phid, g_gamd);
        for (int j = 0; j < m.q; ++j)
            q1[j] = j < 6 ? dd.q1[j] : 1.0 / t_s;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) {
                double s = 0.0;
                for (int k = 0; k < n; ++k)
                    for (int l = 0; l < n; ++l)
                        s += g_phid[i][k] * g_p[k * n + l] * g_phid[j][l];
                for (int k = 0; k < m.q; ++k)
                    s += g_gamd[i][k] * q1[k] * g_gamd[j][k];
                g_pref[i * n + j] = s;
            }
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) {
                const double sc = sqrt(g_pref[i * n + i] * g_pref[j * n + j]);
                const double e = fabs(g_pud[i * n + j] - g_pref[i * n + j]) / sc;
                worst = fmax(worst, e);
                assert_true(e <= 1e-11);
            }
        printf("  kind %d: UD time update vs dense, max |dP|/sqrt(PiiPjj) %.3e\n", (int)kind, worst);
    }
}

/* ---- measurement rows --------------------------------------------------------- */

static void set_est_from_dx(vpms_em_estimates_t *e, const vpms_em_model_t *m, const double *dx)
{
    assert_int_equal(vpms_em_estimates_init(e, m), VPMS_OK);
    assert_int_equal(vpms_em_apply_correction(e, dx), VPMS_OK);
}

static void test_h_imu2(void **state)
{
    (void)state;
    vpms_em_model_t m;
    vpms_em_estimates_t est, tru;
    double a_ns[3][3], rn[3], rk1[3] = { 0.3, -0.2, 1.1 }, rk2[3] = { 0.6, 0.4, 9.5 };
    double h[3][NN], l1[3][3], rm2[3], z0[3], zp[3], zm[3], rk2c[3];
    double ehat[NN];
    rng_t r;
    model(VPMS_EM_IMU2, &m);
    rng_seed(&r, 5u);
    random_rotation(&r, a_ns);
    {
        const double llh[3] = { 0.8, 0.2, 5000.0 };
        assert_int_equal(vpms_geo_to_ecef(llh, rn), VPMS_OK);
    }
    for (int pass = 0; pass < 2; ++pass) {
        /* pass 0: no estimates (H exact); pass 1: estimates of ~1e-3 (H is first-order) */
        double kmax = 0.0, worst = 0.0;
        for (int i = 0; i < NN; ++i)
            ehat[i] = pass ? 1e-3 * rng_normal(&r) : 0.0;
        set_est_from_dx(&est, &m, ehat);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                kmax = fmax(kmax, fabs(est.ds_dk[i][j]));
        /* the estimate corrected DS vector at zero residual is the input of H */
        {
            double raw[3];
            set_est_from_dx(&tru, &m, ehat);
            mulv(tru.ds_dk, rk2, raw);
            for (int k = 0; k < 3; ++k)
                raw[k] += rk2[k] + tru.ds_sys_m[k] + tru.ds_stoc_m[k];
            for (int k = 0; k < 3; ++k) {
                double l[3] = { rk1[0] + rk2[0], rk1[1] + rk2[1], rk1[2] + rk2[2] };
                rm2[k] = rn[k] + a_ns[k][0] * l[0] + a_ns[k][1] * l[1] + a_ns[k][2] * l[2];
            }
            assert_int_equal(vpms_em_innovation_imu2(&est, rm2, rn, a_ns, raw, rk1, z0, rk2c), VPMS_OK);
            /* consistent truth: zero innovation up to rounding of |R| ~ 6e6 m
             * and the second-order dK_hat (dK_hat R_K2 + b_hat) of the correction */
            for (int k = 0; k < 3; ++k)
                assert_true(fabs(z0[k]) <= 1e-8 + 9.0 * kmax * kmax * 10.0 + 3.0 * kmax * 0.01);
        }
        assert_int_equal(vpms_em_measurement(&m, a_ns, rk2c, h, l1), VPMS_OK);
        for (int j = 0; j < m.n; ++j) {
            const double step = 1.0; /* z is affine in the true errors */
            for (int sgn = -1; sgn <= 1; sgn += 2) {
                double dx[NN], raw[3], rc[3];
                for (int i = 0; i < NN; ++i)
                    dx[i] = ehat[i];
                dx[j] += sgn * step; /* true error = estimate + residual */
                set_est_from_dx(&tru, &m, dx);
                mulv(tru.ds_dk, rk2, raw);
                for (int k = 0; k < 3; ++k)
                    raw[k] += rk2[k] + tru.ds_sys_m[k] + tru.ds_stoc_m[k];
                for (int k = 0; k < 3; ++k)
                    rc[k] = rm2[k] + (j >= VPMS_EM_DR && j < VPMS_EM_DR + 3 && k == j - VPMS_EM_DR ? sgn * step : 0.0);
                assert_int_equal(vpms_em_innovation_imu2(&est, rc, rn, a_ns, raw, rk1, sgn < 0 ? zm : zp, NULL), VPMS_OK);
            }
            for (int k = 0; k < 3; ++k) {
                const double num = (zp[k] - zm[k]) / (2.0 * step);
                /* H uses the corrected R_K2; the exact derivative carries (E - dK_hat):
                 * relative gap <= 3 max|dK_hat|; rounding ~ eps |z terms| / step. */
                const double tol = 3.0 * kmax * 10.0 + 1e-8 / step;
                worst = fmax(worst, fabs(num - h[k][j]) / tol);
                if (fabs(num - h[k][j]) > tol)
                    fprintf(stderr, "pass %d H[%d][%d] = %.9e numeric %.9e\n", pass, k, j, h[k][j], num);
                assert_true(fabs(num - h[k][j]) <= tol);
            }
        }
        printf("  IMU2 H pass %d: max |H - Hnum| / tol %.3f\n", pass, worst);
    }
    /* L1 = A diag(sigma_DS^2) A^T + sigma_NS^2 E; A orthonormal -> diagonal */
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            const double want = i == j ? 0.015 * 0.015 + 0.01 * 0.01 : 0.0;
            assert_true(fabs(l1[i][j] - want) <= 1e-18);
        }
    assert_true(fabs(l1[0][0] - 3.25e-4) <= 1e-18);
}

static void test_h_imu1(void **state)
{
    (void)state;
    vpms_em_model_t m;
    vpms_em_estimates_t est;
    double a_ns[3][3], rn[3], rk1[3] = { 0.3, -0.2, 1.1 }, rm1[3], h[3][NN], l1[3][3];
    double ehat[NN] = { 0 }, zp[3], zm[3];
    rng_t r;
    model(VPMS_EM_IMU1, &m);
    rng_seed(&r, 6u);
    random_rotation(&r, a_ns);
    {
        const double llh[3] = { -0.5, 1.0, 200.0 };
        assert_int_equal(vpms_geo_to_ecef(llh, rn), VPMS_OK);
    }
    for (int i = 0; i < NN; ++i)
        ehat[i] = 1e-2 * rng_normal(&r);
    set_est_from_dx(&est, &m, ehat);
    for (int k = 0; k < 3; ++k)
        rm1[k] = rn[k] + a_ns[k][0] * rk1[0] + a_ns[k][1] * rk1[1] + a_ns[k][2] * rk1[2];
    assert_int_equal(vpms_em_measurement(&m, a_ns, NULL, h, l1), VPMS_OK);
    for (int j = 0; j < m.n; ++j) {
        const double step = 1.0; /* z is affine */
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            double stored[3], rc[3];
            for (int k = 0; k < 3; ++k) {
                const double eis = ehat[VPMS_EM1_IS + k] + (j == VPMS_EM1_IS + k ? sgn * step : 0.0);
                stored[k] = rk1[k] + eis;
                rc[k] = rm1[k] + (j == VPMS_EM_DR + k ? sgn * step : 0.0);
            }
            assert_int_equal(vpms_em_innovation_imu1(&est, rc, rn, a_ns, stored, sgn < 0 ? zm : zp), VPMS_OK);
        }
        for (int k = 0; k < 3; ++k) {
            const double num = (zp[k] - zm[k]) / (2.0 * step);
            if (fabs(num - h[k][j]) > 1e-8)
                fprintf(stderr, "IMU1 H[%d][%d] = %.9e numeric %.9e\n", k, j, h[k][j], num);
            assert_true(fabs(num - h[k][j]) <= 1e-8);
        }
    }
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            assert_true(fabs(l1[i][j] - (i == j ? 0.005 * 0.005 + 0.01 * 0.01 : 0.0)) <= 1e-20);
}

/* ---- permutation, Q, P0 ------------------------------------------------------ */

static void test_permutation(void **state)
{
    (void)state;
    for (int kk = 0; kk < 2; ++kk) {
        const vpms_em_kind_t kind = kk ? VPMS_EM_IMU2 : VPMS_EM_IMU1;
        const int n = kk ? 51 : 39;
        int seen[NN] = { 0 };
        for (int p = 0; p < n; ++p) {
            const int i = vpms_em_internal_index(kind, p);
            assert_true(i >= 0 && i < n);
            assert_int_equal(vpms_em_paper_index(kind, i), p);
            seen[i]++;
        }
        for (int i = 0; i < n; ++i)
            assert_int_equal(seen[i], 1);
        assert_int_equal(vpms_em_internal_index(kind, -1), -1);
        assert_int_equal(vpms_em_internal_index(kind, n), -1);
        assert_int_equal(vpms_em_paper_index(kind, n), -1);
    }
    assert_int_equal(vpms_em_internal_index((vpms_em_kind_t)7, 0), -1);
    /* spot values (ud.h layout: coupling Markov and constants last) */
    assert_int_equal(vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_DS_STOC), 9);
    assert_int_equal(vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_GYRO_STOC + 1), 13);
    assert_int_equal(vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_GYRO_SYS), 30);
    assert_int_equal(vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_ACC_MIS + 2), 50);
    assert_int_equal(vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_DS_MIS + 5), 29);
    assert_int_equal(vpms_em_internal_index(VPMS_EM_IMU1, VPMS_X_IS_SYS), 15);
    assert_int_equal(vpms_em_internal_index(VPMS_EM_IMU1, VPMS_X_GYRO_SYS), 18);
    assert_int_equal(vpms_em_internal_index(VPMS_EM_IMU1, VPMS_X_ACC_MIS + 2), 38);
    assert_int_equal(vpms_em_internal_index(VPMS_EM_IMU1, VPMS_X_DR + 2), 8);
}

static void test_q_p0(void **state)
{
    (void)state;
    vpms_em_model_t m2, m1;
    vpms_em_lin_t lin;
    vpms_em_disc_t dd;
    truth_t t;
    model(VPMS_EM_IMU2, &m2);
    model(VPMS_EM_IMU1, &m1);
    assert_int_equal(m2.n, 51); assert_int_equal(m2.nm, 9); assert_int_equal(m2.nb, 33); assert_int_equal(m2.q, 15);
    assert_int_equal(m1.n, 39); assert_int_equal(m1.nm, 6); assert_int_equal(m1.nb, 24); assert_int_equal(m1.q, 12);
    /* P0 in paper order against the specs, eqs. 7.7 and 7.8 */
    for (int kk = 0; kk < 2; ++kk) {
        const vpms_em_model_t *m = kk ? &m2 : &m1;
        for (int p = 0; p < m->n; ++p) {
            double s;
            if (p < 3) s = 1e-2;
            else if (p < 6) s = 0.05;
            else if (p < 9) s = 10.0;
            else if (p < 12) s = 1.5e-6;
            else if (p < 15) s = 1e-3;
            else if (p < 18) s = 2e-6;
            else if (p < 21) s = 5e-4;
            else if (p < 24) s = 1e-4;
            else if (p < 27) s = 3e-4;
            else if (p < 33) s = 2e-4;
            else if (p < 36) s = 4e-4;
            else if (!kk) s = 0.03;           /* IS */
            else if (p < 39) s = 0.02;
            else if (p < 42) s = 0.002;
            else if (p < 45) s = 1e-3;
            else s = 5e-4;
            assert_true(m->p0[vpms_em_internal_index(m->kind, p)] == s * s);
        }
    }
    /* Q (eqs. 7.5, 7.6): densities squared, 1 for the Markov drives */
    for (int k = 0; k < 15; ++k) {
        const double want = k < 3 ? 4.6e-8 * 4.6e-8 : (k < 6 ? 3.2e-5 * 3.2e-5 : 1.0);
        assert_true(m2.q_cont[k] == want);
        if (k < 12)
            assert_true(m1.q_cont[k] == want);
    }
    assert_true(fabs(m2.mu[0] - 2.0) <= 1e-15 && fabs(m2.mu[3] - 0.5) <= 1e-15 && fabs(m2.mu[6] - 4.0) <= 1e-15);
    assert_true(fabs(m2.markov_gain[6] - 0.002 * sqrt(8.0)) <= 1e-18);
    assert_true(fabs(m2.meas_var_m2 - 0.015 * 0.015) <= 1e-20);
    assert_true(fabs(m1.meas_var_m2 - 0.005 * 0.005) <= 1e-20);
    /* Q1 = Q / T, and the discrete Markov recursion keeps the stationary sigma:
     * gamma^2 q1 / (1 - phi^2) = sigma^2 (1 + O(mu T)) */
    make_truth(1, &t);
    lin_of_truth(&t, &lin);
    for (int kk = 0; kk < 2; ++kk) {
        const vpms_em_model_t *m = kk ? &m2 : &m1;
        const double t_s = 0.002;
        assert_int_equal(vpms_em_discretize(m, &lin, t_s, 6, &dd), VPMS_OK);
        for (int k = 0; k < 6; ++k)
            assert_true(fabs(dd.q1[k] - m->q_cont[k] / t_s) <= 1e-15 * dd.q1[k]);
        for (int k = 0; k < m->nm; ++k) {
            const int s = VPMS_EM_NA + k;
            const double var = dd.markov_gamma[k] * dd.markov_gamma[k] * dd.markov_q1[k]
                               / (1.0 - dd.markov_phi[k] * dd.markov_phi[k]);
            const int p = vpms_em_paper_index(m->kind, s);
            const double tau = p >= VPMS_X_DS_STOC ? 0.25 : (p >= VPMS_X_ACC_STOC ? 2.0 : 0.5);
            const double mut = t_s / tau;
            assert_true(fabs(dd.markov_q1[k] - 1.0 / t_s) <= 1e-12);
            assert_true(fabs(dd.markov_phi[k] - exp(-mut)) <= 1e-15);
            /* gamma^2 q1 / (1 - phi^2) = sigma^2 (1 + O((mu T)^2)) */
            assert_true(fabs(var / m->p0[s] - 1.0) <= mut * mut);
        }
    }
}

/* ---- linearisation accumulator ------------------------------------------------ */

static void test_accumulator(void **state)
{
    (void)state;
    vpms_em_accum_t acc;
    vpms_em_lin_t lin;
    double a[3][3], r[3] = { 4.0e6, 1.0e6, 4.8e6 };
    const double n0[3] = { 0.3, 9.8, -0.2 }, amp[3] = { 6.0, -9.0, 12.0 };
    const double w0[3] = { 0.01, 0.02, -0.03 }, wamp[3] = { 0.8, 0.3, -0.5 };
    rng_t rg;
    const int ns = 10; /* 10 samples over exactly one period of a 100 Hz vibration at 1 kHz */
    rng_seed(&rg, 9u);
    random_rotation(&rg, a);
    vpms_em_accum_reset(&acc);
    assert_int_equal(vpms_em_accum_mean(&acc, &lin), VPMS_E_EMPTY);
    for (int k = 0; k < ns; ++k) {
        const double s = sin(2.0 * PI * k / ns), c = cos(2.0 * PI * k / ns);
        double n[3], w[3];
        for (int i = 0; i < 3; ++i) {
            n[i] = n0[i] + amp[i] * s;
            w[i] = w0[i] + wamp[i] * c;
        }
        r[0] += 1.0;
        assert_int_equal(vpms_em_accum_add(&acc, a, w, n, r), VPMS_OK);
    }
    assert_int_equal(acc.count, (uint32_t)ns);
    assert_int_equal(vpms_em_accum_mean(&acc, &lin), VPMS_OK);
    {
        double f[3], fend[3], dev = 0.0;
        mulv(a, n0, f);
        for (int i = 0; i < 3; ++i) {
            assert_true(fabs(lin.f_ecef_mps2[i] - f[i]) <= 1e-13);
            assert_true(lin.r_ecef_m[i] == r[i]);
            for (int j = 0; j < 3; ++j) {
                assert_true(fabs(lin.a_body_to_ecef[i][j] - a[i][j]) <= 1e-15);
                for (int rr = 0; rr < 3; ++rr) {
                    /* mean of A[:,i] n_j = A[:,i] n0_j (the sine sums to zero) */
                    assert_true(fabs(lin.a_f[i][j][rr] - a[rr][i] * n0[j]) <= 1e-13);
                    assert_true(fabs(lin.a_w[i][j][rr] - a[rr][i] * w0[j]) <= 1e-14);
                }
            }
        }
        /* the end-of-interval value would be off by A amp sin(2 pi 9/10) ~ 10 m/s^2 */
        {
            double nend[3];
            for (int i = 0; i < 3; ++i)
                nend[i] = n0[i] + amp[i] * sin(2.0 * PI * 9.0 / ns);
            mulv(a, nend, fend);
            for (int i = 0; i < 3; ++i)
                dev = fmax(dev, fabs(fend[i] - f[i]));
            assert_true(dev > 4.0);
        }
    }
    vpms_em_accum_reset(&acc);
    assert_int_equal(acc.count, 0u);
}

/* ---- closed-loop estimates -------------------------------------------------- */

static void test_estimates(void **state)
{
    (void)state;
    vpms_em_model_t m;
    vpms_em_estimates_t e;
    double dx[NN];
    model(VPMS_EM_IMU2, &m);
    assert_int_equal(vpms_em_estimates_init(&e, &m), VPMS_OK);
    for (int i = 0; i < NN; ++i)
        dx[i] = 0.0;
    /* paper-order values, placed through the permutation */
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_GYRO_SYS + 1)] = 1e-5;
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_GYRO_STOC + 2)] = 2e-5;
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_GYRO_SCALE + 0)] = 1e-3;
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_GYRO_MIS + 3)] = 2e-3;   /* T_yz */
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_ACC_SYS + 2)] = 0.01;
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_ACC_STOC + 0)] = 0.02;
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_ACC_SCALE + 1)] = 3e-3;
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_ACC_MIS + 1)] = 4e-3;    /* T_zx */
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_DS_SYS + 0)] = 0.05;
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_DS_STOC + 1)] = 0.01;
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_DS_SCALE + 2)] = 2e-3;
    dx[vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X_DS_MIS + 4)] = 1e-3;     /* T_zx */
    dx[VPMS_EM_THETA] = 1.0; /* navigation part: not the estimates' business */
    assert_int_equal(vpms_em_apply_correction(&e, dx), VPMS_OK);
    assert_int_equal(vpms_em_apply_correction(&e, dx), VPMS_OK); /* accumulates */
    assert_true(e.gyro_sys_rad_s[1] == 2e-5 && e.gyro_stoc_rad_s[2] == 4e-5);
    assert_true(e.gyro_dk[0][0] == 2e-3 && e.gyro_dk[1][2] == 4e-3);
    assert_true(e.acc_sys_mps2[2] == 0.02 && e.acc_stoc_mps2[0] == 0.04);
    assert_true(e.acc_dk[1][1] == 6e-3 && e.acc_dk[2][0] == 8e-3);
    assert_true(e.ds_sys_m[0] == 0.1 && e.ds_stoc_m[1] == 0.02);
    assert_true(e.ds_dk[2][2] == 4e-3 && e.ds_dk[2][0] == 2e-3);
    assert_true(e.is_sys_m[0] == 0.0 && e.gyro_dk[2][1] == 0.0);
    {
        const double w[3] = { 1.0, 2.0, 3.0 }, f[3] = { 0.5, 9.0, -1.0 };
        double wo[3], fo[3];
        assert_int_equal(vpms_em_correct_imu(&e, w, f, wo, fo), VPMS_OK);
        /* w - (sys + stoc + dK w) by hand */
        assert_true(fabs(wo[0] - (1.0 - 2e-3 * 1.0)) <= 1e-15);
        assert_true(fabs(wo[1] - (2.0 - (2e-5 + 4e-3 * 3.0))) <= 1e-15);
        assert_true(fabs(wo[2] - (3.0 - 4e-5)) <= 1e-15);
        assert_true(fabs(fo[0] - (0.5 - 0.04)) <= 1e-15);
        assert_true(fabs(fo[1] - (9.0 - 6e-3 * 9.0)) <= 1e-15);
        assert_true(fabs(fo[2] - (-1.0 - (0.02 + 8e-3 * 0.5))) <= 1e-15);
        /* in place */
        double wi[3] = { 1.0, 2.0, 3.0 }, fi[3] = { 0.5, 9.0, -1.0 };
        assert_int_equal(vpms_em_correct_imu(&e, wi, fi, wi, fi), VPMS_OK);
        assert_memory_equal(wi, wo, sizeof wo);
        assert_memory_equal(fi, fo, sizeof fo);
    }
    {
        const double r[3] = { 0.5, 0.2, 9.0 };
        double o[3];
        assert_int_equal(vpms_em_correct_ds(&e, r, o), VPMS_OK);
        assert_true(fabs(o[0] - (0.5 - 0.1)) <= 1e-15);
        assert_true(fabs(o[1] - (0.2 - 0.02)) <= 1e-15);
        assert_true(fabs(o[2] - (9.0 - (4e-3 * 9.0 + 2e-3 * 0.5))) <= 1e-15);
    }
    /* eq. 8.1 between corrections: Markov parts decay by exp(-mu T) */
    assert_int_equal(vpms_em_propagate_estimates(&e, 0.1), VPMS_OK);
    assert_true(fabs(e.gyro_stoc_rad_s[2] - 4e-5 * exp(-0.2)) <= 1e-20);
    assert_true(fabs(e.acc_stoc_mps2[0] - 0.04 * exp(-0.05)) <= 1e-17);
    assert_true(fabs(e.ds_stoc_m[1] - 0.02 * exp(-0.4)) <= 1e-17);
    assert_true(e.gyro_sys_rad_s[1] == 2e-5 && e.ds_sys_m[0] == 0.1);
    /* IMU1: lever arm */
    {
        vpms_em_model_t m1;
        vpms_em_estimates_t e1;
        const double st[3] = { 0.0, 0.0, 1.1 };
        double o[3];
        model(VPMS_EM_IMU1, &m1);
        assert_int_equal(vpms_em_estimates_init(&e1, &m1), VPMS_OK);
        for (int i = 0; i < NN; ++i)
            dx[i] = 0.0;
        dx[VPMS_EM1_IS + 2] = 0.04;
        assert_int_equal(vpms_em_apply_correction(&e1, dx), VPMS_OK);
        assert_int_equal(vpms_em_correct_lever(&e1, st, o), VPMS_OK);
        assert_true(fabs(o[2] - 1.06) <= 1e-15 && o[0] == 0.0);
        assert_int_equal(vpms_em_correct_ds(&e1, st, o), VPMS_OK);
        assert_memory_equal(o, st, sizeof o);
    }
}

/* ---- bad inputs ------------------------------------------------------------ */

static void test_bad_inputs(void **state)
{
    (void)state;
    vpms_em_model_t m, mm;
    vpms_em_lin_t lin, bad;
    vpms_em_disc_t d, dref;
    vpms_em_accum_t acc, accref;
    vpms_em_estimates_t e, eref;
    truth_t t;
    static double f[NN][NN], g[NN][QQ], fref[NN][NN];
    double h[3][NN], href[3][NN], l1[3][3], dx[NN] = { 0 };
    const double nanv = nan("");
    model(VPMS_EM_IMU2, &m);
    make_truth(2, &t);
    lin_of_truth(&t, &lin);

    memset(&d, 0xA5, sizeof d);
    dref = d;
    bad = lin;
    bad.a_f[1][2][0] = nanv;
    assert_int_equal(vpms_em_discretize(&m, &bad, 0.01, 3, &d), VPMS_E_NONFINITE);
    bad = lin;
    bad.f_ecef_mps2[2] = INFINITY;
    assert_int_equal(vpms_em_discretize(&m, &bad, 0.01, 3, &d), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_discretize(&m, &lin, nanv, 3, &d), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_discretize(&m, &lin, 0.0, 3, &d), VPMS_E_RANGE);
    assert_int_equal(vpms_em_discretize(&m, &lin, -0.01, 3, &d), VPMS_E_RANGE);
    assert_int_equal(vpms_em_discretize(&m, &lin, 2.0, 3, &d), VPMS_E_RANGE);
    assert_int_equal(vpms_em_discretize(&m, &lin, 0.01, 0, &d), VPMS_E_RANGE);
    assert_int_equal(vpms_em_discretize(&m, &lin, 0.01, 7, &d), VPMS_E_RANGE);
    assert_int_equal(vpms_em_discretize(NULL, &lin, 0.01, 3, &d), VPMS_E_NULL);
    assert_int_equal(vpms_em_discretize_ws(&m, &lin, 0.01, 3, &d, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_discretize(&m, NULL, 0.01, 3, &d), VPMS_E_NULL);
    assert_int_equal(vpms_em_discretize(&m, &lin, 0.01, 3, NULL), VPMS_E_NULL);
    bad = lin;
    bad.r_ecef_m[0] = bad.r_ecef_m[1] = bad.r_ecef_m[2] = 100.0;
    assert_int_equal(vpms_em_discretize(&m, &bad, 0.01, 3, &d), VPMS_E_RANGE);
    bad = lin;
    memset(bad.a_body_to_ecef, 0, sizeof bad.a_body_to_ecef);
    assert_int_equal(vpms_em_discretize(&m, &bad, 0.01, 3, &d), VPMS_E_RANGE);
    mm = m;
    mm.kind = (vpms_em_kind_t)5;
    assert_int_equal(vpms_em_discretize(&mm, &lin, 0.01, 3, &d), VPMS_E_CONFIG);
    mm = m;
    mm.n = 39;
    assert_int_equal(vpms_em_discretize(&mm, &lin, 0.01, 3, &d), VPMS_E_CONFIG);
    assert_memory_equal(&d, &dref, sizeof d);
    {
        vpms_ud_model_t um;
        assert_int_equal(vpms_em_ud_model(&d, &um), VPMS_E_CONFIG);
        assert_int_equal(vpms_em_ud_model(NULL, &um), VPMS_E_NULL);
    }

    memset(f, 0x5A, sizeof f);
    memcpy(fref, f, sizeof f);
    bad = lin;
    bad.a_w[0][0][0] = nanv;
    assert_int_equal(vpms_em_continuous(&m, &bad, f, g), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_continuous(&m, &lin, NULL, g), VPMS_E_NULL);
    assert_memory_equal(f, fref, sizeof f);

    /* accumulator */
    vpms_em_accum_reset(&acc);
    assert_int_equal(vpms_em_accum_add(&acc, t.a, t.w, t.n, t.r), VPMS_OK);
    accref = acc;
    {
        double w[3] = { 0.1, nanv, 0.0 }, aa[3][3];
        memcpy(aa, t.a, sizeof aa);
        assert_int_equal(vpms_em_accum_add(&acc, t.a, w, t.n, t.r), VPMS_E_NONFINITE);
        aa[2][2] = INFINITY;
        assert_int_equal(vpms_em_accum_add(&acc, aa, t.w, t.n, t.r), VPMS_E_NONFINITE);
        assert_int_equal(vpms_em_accum_add(&acc, t.a, t.w, NULL, t.r), VPMS_E_NULL);
        assert_memory_equal(&acc, &accref, sizeof acc);
        acc.count = VPMS_EM_ACCUM_MAX;
        accref = acc;
        assert_int_equal(vpms_em_accum_add(&acc, t.a, t.w, t.n, t.r), VPMS_E_FULL);
        assert_memory_equal(&acc, &accref, sizeof acc);
    }
    assert_int_equal(vpms_em_accum_mean(NULL, &lin), VPMS_E_NULL);
    vpms_em_accum_reset(NULL); /* ignored */

    /* model */
    memset(&mm, 0x33, sizeof mm);
    {
        vpms_em_model_t mref = mm;
        vpms_imu_spec_t imu = g_imu;
        vpms_ds_spec_t ds = g_ds;
        imu.acc_scale_sigma = -1e-4;
        assert_int_equal(vpms_em_model_init(&mm, VPMS_EM_IMU2, &imu, &g_ds, &g_ns, &g_init), VPMS_E_RANGE);
        imu = g_imu;
        imu.gyro_arw_rad_s_rthz = nanv;
        assert_int_equal(vpms_em_model_init(&mm, VPMS_EM_IMU1, &imu, NULL, &g_ns, &g_init), VPMS_E_NONFINITE);
        imu = g_imu;
        imu.acc_markov_tau_s = 0.0;
        assert_int_equal(vpms_em_model_init(&mm, VPMS_EM_IMU1, &imu, NULL, &g_ns, &g_init), VPMS_E_RANGE);
        ds.markov_tau_s = -1.0;
        assert_int_equal(vpms_em_model_init(&mm, VPMS_EM_IMU2, &g_imu, &ds, &g_ns, &g_init), VPMS_E_RANGE);
        /* IMU1 ignores the DS spec, even a bad one */
        assert_int_equal(vpms_em_model_init(&mm, VPMS_EM_IMU1, &g_imu, &ds, &g_ns, &g_init), VPMS_OK);
        mm = mref;
        assert_int_equal(vpms_em_model_init(&mm, VPMS_EM_IMU2, &g_imu, NULL, &g_ns, &g_init), VPMS_E_NULL);
        assert_int_equal(vpms_em_model_init(&mm, (vpms_em_kind_t)3, &g_imu, &g_ds, &g_ns, &g_init), VPMS_E_CONFIG);
        assert_int_equal(vpms_em_model_init(&mm, VPMS_EM_IMU2, &g_imu, &g_ds, NULL, &g_init), VPMS_E_NULL);
        assert_memory_equal(&mm, &mref, sizeof mm);
    }

    /* estimates */
    assert_int_equal(vpms_em_estimates_init(&e, &m), VPMS_OK);
    dx[5] = 1.0;
    dx[40] = 1e-3;
    assert_int_equal(vpms_em_apply_correction(&e, dx), VPMS_OK);
    eref = e;
    dx[50] = nanv;
    assert_int_equal(vpms_em_apply_correction(&e, dx), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_propagate_estimates(&e, -0.01), VPMS_E_RANGE);
    assert_int_equal(vpms_em_propagate_estimates(&e, nanv), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_propagate_estimates(NULL, 0.01), VPMS_E_NULL);
    {
        double v[3] = { 1.0, 2.0, nanv }, o[3] = { 7.0, 7.0, 7.0 }, o2[3] = { 7.0, 7.0, 7.0 };
        const double ok[3] = { 1.0, 2.0, 3.0 };
        assert_int_equal(vpms_em_correct_imu(&e, v, ok, o, o2), VPMS_E_NONFINITE);
        assert_int_equal(vpms_em_correct_ds(&e, v, o), VPMS_E_NONFINITE);
        assert_int_equal(vpms_em_correct_lever(&e, v, o), VPMS_E_NONFINITE);
        assert_true(o[0] == 7.0 && o2[0] == 7.0);
        assert_int_equal(vpms_em_innovation_imu1(&e, ok, ok, t.a, ok, o), VPMS_E_STATE);
        assert_int_equal(vpms_em_innovation_imu2(&e, ok, v, t.a, ok, ok, o, NULL), VPMS_E_NONFINITE);
        assert_int_equal(vpms_em_innovation_imu2(&e, ok, ok, t.a, ok, NULL, o, NULL), VPMS_E_NULL);
        assert_true(o[0] == 7.0);
    }
    assert_memory_equal(&e, &eref, sizeof e);

    /* measurement */
    memset(h, 0x77, sizeof h);
    memcpy(href, h, sizeof h);
    {
        double an[3][3];
        const double rk[3] = { 0.0, 0.0, 9.0 };
        memcpy(an, t.a, sizeof an);
        an[1][1] = nanv;
        assert_int_equal(vpms_em_measurement(&m, an, rk, h, l1), VPMS_E_NONFINITE);
        assert_int_equal(vpms_em_measurement(&m, t.a, NULL, h, l1), VPMS_E_NULL);
        mm = m;
        mm.q = 3;
        assert_int_equal(vpms_em_measurement(&mm, t.a, rk, h, l1), VPMS_E_CONFIG);
    }
    assert_memory_equal(h, href, sizeof h);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_permutation),
        cmocka_unit_test(test_q_p0),
        cmocka_unit_test(test_accumulator),
        cmocka_unit_test(test_fg_jacobian),
        cmocka_unit_test(test_disc_against_expm),
        cmocka_unit_test(test_ud_binding),
        cmocka_unit_test(test_h_imu2),
        cmocka_unit_test(test_h_imu1),
        cmocka_unit_test(test_estimates),
        cmocka_unit_test(test_bad_inputs),
    };
    return cmocka_run_group_tests_name("errmodel", tests, NULL, NULL);
}
