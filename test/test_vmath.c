/* vmath: quaternion / DCM identities against independent references (the
 * Hamilton product written out here, a matrix-exponential Taylor series),
 * exp/log round trips, kinematics of the paper's Lambda. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rng.h"
#include "vpms/vmath.h"

#define PI 3.14159265358979323846
#define N_RANDOM 2000

static void random_unit_q(rng_t *r, double q[4])
{
    double n;
    do {
        for (int i = 0; i < 4; ++i) {
            q[i] = rng_normal(r);
        }
        n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    } while (n < 1e-3);
    for (int i = 0; i < 4; ++i) {
        q[i] /= n;
    }
}

static void random_v3(rng_t *r, double s, double v[3])
{
    for (int i = 0; i < 3; ++i) {
        v[i] = s * rng_normal(r);
    }
}

static double m3_maxdiff(const double a[3][3], const double b[3][3])
{
    double e = 0.0;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            e = fmax(e, fabs(a[i][j] - b[i][j]));
        }
    }
    return e;
}

static double v3_maxdiff(const double a[3], const double b[3])
{
    return fmax(fabs(a[0] - b[0]), fmax(fabs(a[1] - b[1]), fabs(a[2] - b[2])));
}

/* Reference Hamilton product, written from (p0 q0 - p.q, p0 q + q0 p + p x q). */
static void ref_qmul(const double p[4], const double q[4], double o[4])
{
    const double pv[3] = { p[1], p[2], p[3] }, qv[3] = { q[1], q[2], q[3] };
    const double cx = pv[1] * qv[2] - pv[2] * qv[1];
    const double cy = pv[2] * qv[0] - pv[0] * qv[2];
    const double cz = pv[0] * qv[1] - pv[1] * qv[0];
    o[0] = p[0] * q[0] - (pv[0] * qv[0] + pv[1] * qv[1] + pv[2] * qv[2]);
    o[1] = p[0] * qv[0] + q[0] * pv[0] + cx;
    o[2] = p[0] * qv[1] + q[0] * pv[1] + cy;
    o[3] = p[0] * qv[2] + q[0] * pv[2] + cz;
}

/* Reference exp(K_phi) by Taylor series (|phi| <= 3: 60 terms is plenty). */
static void ref_expm(const double phi[3], double out[3][3])
{
    const double k[3][3] = { { 0, -phi[2], phi[1] }, { phi[2], 0, -phi[0] }, { -phi[1], phi[0], 0 } };
    double term[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
    double sum[3][3];
    memcpy(sum, term, sizeof sum);
    for (int n = 1; n < 60; ++n) {
        double t2[3][3];
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                t2[i][j] = (term[i][0] * k[0][j] + term[i][1] * k[1][j] + term[i][2] * k[2][j]) / n;
            }
        }
        memcpy(term, t2, sizeof term);
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                sum[i][j] += term[i][j];
            }
        }
    }
    memcpy(out, sum, sizeof sum);
}

static void test_skew_cross(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 1);
    for (int n = 0; n < N_RANDOM; ++n) {
        double a[3], x[3], k[3][3], kx[3], c[3];
        random_v3(&r, 1.0, a);
        random_v3(&r, 1.0, x);
        vpms_m3_skew(a, k);
        vpms_m3_mul_v((const double (*)[3])k, x, kx);
        vpms_v3_cross(a, x, c);
        assert_true(v3_maxdiff(kx, c) < 1e-15);
        /* K_a x by hand: (a2 x3 - a3 x2, ...) */
        assert_true(fabs(c[0] - (a[1] * x[2] - a[2] * x[1])) < 1e-15);
    }
}

/* The paper's DCM (2 l0^2 - 1) E + 2 l l^T - 2 l0 K_l equals the standard
 * Hamilton matrix of the conjugate, equals conj(q) o v o q, is a proper
 * rotation, and its quaternion comes back from vpms_q_from_m3. */
static void test_paper_dcm_identities(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 2);
    double worst = 0.0;
    for (int n = 0; n < N_RANDOM; ++n) {
        double q[4], qc[4], c[3][3], m[3][3], v[3], cv[3], rv[3], qr[4];
        random_unit_q(&r, q);
        random_v3(&r, 1.0, v);
        vpms_q_to_m3(q, c);
        vpms_q_conj(q, qc);
        vpms_q_hamilton_m3(qc, m);
        worst = fmax(worst, m3_maxdiff((const double (*)[3])c, (const double (*)[3])m));
        assert_true(m3_maxdiff((const double (*)[3])c, (const double (*)[3])m) < 1e-15);

        /* explicit formula, written out here element by element */
        const double l0 = q[0], l[3] = { q[1], q[2], q[3] };
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                const double kij = (i == j) ? 0.0
                                 : (i == 0 && j == 1) ? -l[2] : (i == 0 && j == 2) ? l[1]
                                 : (i == 1 && j == 0) ? l[2] : (i == 1 && j == 2) ? -l[0]
                                 : (i == 2 && j == 0) ? -l[1] : l[0];
                const double ref = ((i == j) ? 2 * l0 * l0 - 1 : 0.0) + 2 * l[i] * l[j] - 2 * l0 * kij;
                assert_true(fabs(c[i][j] - ref) < 1e-15);
            }
        }

        /* C(q) v = q* o v o q with the reference product */
        const double vq[4] = { 0.0, v[0], v[1], v[2] };
        double t[4], o[4];
        ref_qmul(qc, vq, t);
        ref_qmul(t, q, o);
        vpms_m3_mul_v((const double (*)[3])c, v, cv);
        const double ov[3] = { o[1], o[2], o[3] };
        assert_true(fabs(o[0]) < 1e-15);
        assert_true(v3_maxdiff(cv, ov) < 2e-15 * (1.0 + vpms_v3_norm(v)));
        vpms_q_rotate(q, v, rv);
        assert_true(v3_maxdiff(cv, rv) < 2e-15 * (1.0 + vpms_v3_norm(v)));

        assert_true(vpms_m3_orth_error((const double (*)[3])c) < 4e-15);
        assert_true(fabs(vpms_m3_det((const double (*)[3])c) - 1.0) < 4e-15);

        vpms_q_from_m3((const double (*)[3])c, qr);
        const double sgn = (q[0] >= 0.0) ? 1.0 : -1.0;
        for (int i = 0; i < 4; ++i) {
            assert_true(fabs(qr[i] - sgn * q[i]) < 1e-15);
        }
    }
    printf("  paper DCM vs Hamilton(conj): max diff %.2e\n", worst);
}

/* Near-180 degree rotations exercise every branch of vpms_q_from_m3. */
static void test_from_m3_branches(void **state)
{
    (void)state;
    const double qs[][4] = {
        { 1, 0, 0, 0 }, { 0, 1, 0, 0 }, { 0, 0, 1, 0 }, { 0, 0, 0, 1 },
        { 1e-9, 0.6, 0.8, 0 }, { 1e-9, 0, 0.6, 0.8 }, { 1e-9, 0.8, 0, 0.6 },
        { 0.5, 0.5, 0.5, 0.5 }, { 0.1, -0.2, 0.3, -0.9 },
    };
    for (size_t n = 0; n < sizeof qs / sizeof qs[0]; ++n) {
        double q[4], c[3][3], qr[4];
        vpms_q_normalize(qs[n], q);
        vpms_q_to_m3(q, c);
        vpms_q_from_m3((const double (*)[3])c, qr);
        const double dot = q[0] * qr[0] + q[1] * qr[1] + q[2] * qr[2] + q[3] * qr[3];
        assert_true(fabs(fabs(dot) - 1.0) < 1e-15);
        assert_true(qr[0] >= 0.0);
    }
}

/* Rotation vector <-> quaternion <-> matrix: the exponential map matches the
 * Taylor-series matrix exponential, and round trips hold to 1e-15. */
static void test_exp_log(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 3);
    double worst_rt = 0.0, worst_ex = 0.0;
    for (int n = 0; n < N_RANDOM; ++n) {
        /* magnitudes from 1e-12 to 3 rad, random directions */
        double phi[3], q[4], qc[4], back[3], c[3][3], e[3][3], ref[3][3], mback[3];
        random_v3(&r, 1.0, phi);
        const double mag = (n % 4 == 0) ? pow(10.0, rng_range(&r, -12.0, -2.0))
                                        : rng_range(&r, 0.0, 3.0);
        vpms_v3_scale(phi, mag / vpms_v3_norm(phi), phi);

        vpms_q_exp(phi, q);
        assert_true(fabs(vpms_q_norm(q) - 1.0) < 1e-15);
        vpms_q_log(q, back);
        const double rt = v3_maxdiff(phi, back) / fmax(1.0, mag);
        worst_rt = fmax(worst_rt, rt);
        assert_true(rt < 1e-15);
        /* relative accuracy for small angles */
        assert_true(v3_maxdiff(phi, back) <= 4e-16 * mag + 1e-30);

        /* exp(K_phi) three ways: Rodrigues, M(exp(phi)), C(exp(phi)*) */
        vpms_m3_exp(phi, e);
        ref_expm(phi, ref);
        vpms_q_conj(q, qc);
        vpms_q_to_m3(qc, c);
        worst_ex = fmax(worst_ex, m3_maxdiff((const double (*)[3])e, (const double (*)[3])ref));
        assert_true(m3_maxdiff((const double (*)[3])e, (const double (*)[3])ref) < 2e-15);
        assert_true(m3_maxdiff((const double (*)[3])c, (const double (*)[3])ref) < 2e-15);

        vpms_m3_log((const double (*)[3])e, mback);
        assert_true(v3_maxdiff(phi, mback) < 1e-15 * fmax(1.0, mag) + 4e-16 * mag);
        assert_true(fabs(vpms_m3_angle_between((const double (*)[3])ref, (const double (*)[3])e)) < 1e-15);

        /* q -> log -> exp gives +-q */
        double q2[4], qq[4];
        random_unit_q(&r, q2);
        vpms_q_log(q2, back);
        vpms_q_exp(back, qq);
        const double s = (q2[0] >= 0.0) ? 1.0 : -1.0;
        for (int i = 0; i < 4; ++i) {
            assert_true(fabs(qq[i] - s * q2[i]) < 1e-15);
        }
    }
    const double zero[3] = { 0, 0, 0 };
    double q0[4], p0[3];
    vpms_q_exp(zero, q0);
    assert_true(q0[0] == 1.0 && q0[1] == 0.0 && q0[2] == 0.0 && q0[3] == 0.0);
    vpms_q_log(q0, p0);
    assert_true(p0[0] == 0.0 && p0[1] == 0.0 && p0[2] == 0.0);
    printf("  exp/log round trip %.2e, exp vs series %.2e\n", worst_rt, worst_ex);
}

/* dLambda/dt = 0.5 M_omega Lambda: the exact solution for constant body rate
 * Lambda(t) = exp(omega t)* o Lambda0 has C(Lambda(t)) = C0 exp(K_omega t)
 * (dC/dt = C K_omega), and its central difference matches M_omega. */
static void test_kinematics(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 4);
    for (int n = 0; n < 200; ++n) {
        double q0[4], w[3], m4[4][4];
        random_unit_q(&r, q0);
        random_v3(&r, 2.0, w);
        vpms_q_rate_m4(w, m4);
        for (int i = 0; i < 4; ++i) {
            for (int j = 0; j < 4; ++j) {
                assert_true(m4[i][j] == -m4[j][i]);
            }
        }
        const double t = 0.7, h = 1e-5;
        double wt[3], dq[4], qt[4], ct[3][3], c0[3][3], e[3][3], ref[3][3];
        vpms_v3_scale(w, t, wt);
        vpms_q_exp(wt, dq);
        vpms_q_conj(dq, dq);
        vpms_q_mul(dq, q0, qt);
        vpms_q_to_m3(qt, ct);
        vpms_q_to_m3(q0, c0);
        ref_expm(wt, e);
        vpms_m3_mul((const double (*)[3])c0, (const double (*)[3])e, ref);
        assert_true(m3_maxdiff((const double (*)[3])ct, (const double (*)[3])ref) < 1e-14);

        double qp[4], qm[4], wh[3];
        vpms_v3_scale(w, h, wh);
        vpms_q_exp(wh, dq);
        vpms_q_conj(dq, dq);
        vpms_q_mul(dq, q0, qp);
        vpms_v3_scale(w, -h, wh);
        vpms_q_exp(wh, dq);
        vpms_q_conj(dq, dq);
        vpms_q_mul(dq, q0, qm);
        for (int i = 0; i < 4; ++i) {
            const double num = (qp[i] - qm[i]) / (2 * h);
            const double ana = 0.5 * (m4[i][0] * q0[0] + m4[i][1] * q0[1] + m4[i][2] * q0[2] + m4[i][3] * q0[3]);
            assert_true(fabs(num - ana) < 1e-9);
        }
    }
}

/* R3(u0 t) maps inertial to ECS: an Earth-fixed point on the ECS x axis is at
 * (cos a, sin a, 0) in the inertial frame. */
static void test_r3(void **state)
{
    (void)state;
    const double a = 0.3;
    double r3[3][3], out[3];
    const double in[3] = { cos(a), sin(a), 0.0 };
    vpms_m3_r3(a, r3);
    vpms_m3_mul_v((const double (*)[3])r3, in, out);
    assert_true(fabs(out[0] - 1.0) < 1e-16 && fabs(out[1]) < 1e-16 && out[2] == 0.0);
    /* R3(a) = exp(K_{-a z}) */
    const double phi[3] = { 0, 0, -a };
    double e[3][3];
    ref_expm(phi, e);
    assert_true(m3_maxdiff((const double (*)[3])r3, (const double (*)[3])e) < 1e-15);
}

/* Outputs may alias inputs. */
static void test_aliasing(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 5);
    double a[3][3], b[3][3], ref[3][3], x[3], y[3], c[3];
    for (int i = 0; i < 3; ++i) {
        random_v3(&r, 1.0, a[i]);
        random_v3(&r, 1.0, b[i]);
    }
    vpms_m3_mul((const double (*)[3])a, (const double (*)[3])b, ref);
    vpms_m3_mul((const double (*)[3])a, (const double (*)[3])b, a);
    assert_true(m3_maxdiff((const double (*)[3])a, (const double (*)[3])ref) == 0.0);
    vpms_m3_transpose((const double (*)[3])b, ref);
    vpms_m3_transpose((const double (*)[3])b, b);
    assert_true(m3_maxdiff((const double (*)[3])b, (const double (*)[3])ref) == 0.0);
    random_v3(&r, 1.0, x);
    random_v3(&r, 1.0, y);
    vpms_v3_cross(x, y, c);
    vpms_v3_cross(x, y, x);
    assert_true(v3_maxdiff(x, c) == 0.0);
    double p[4], q[4], pq[4];
    random_unit_q(&r, p);
    random_unit_q(&r, q);
    vpms_q_mul(p, q, pq);
    vpms_q_mul(p, q, q);
    for (int i = 0; i < 4; ++i) {
        assert_true(q[i] == pq[i]);
    }
    double bad[4] = { 0, 0, 0, 0 };
    assert_int_equal(vpms_q_normalize(bad, bad), 0);
    assert_true(bad[0] == 1.0);
    double inf[4] = { 0, INFINITY, 0, 0 }; /* not finite: the identity as well */
    assert_int_equal(vpms_q_normalize(inf, inf), 0);
    assert_true(inf[0] == 1.0 && inf[1] == 0.0 && inf[2] == 0.0 && inf[3] == 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_skew_cross),
        cmocka_unit_test(test_paper_dcm_identities),
        cmocka_unit_test(test_from_m3_branches),
        cmocka_unit_test(test_exp_log),
        cmocka_unit_test(test_kinematics),
        cmocka_unit_test(test_r3),
        cmocka_unit_test(test_aliasing),
    };
    return cmocka_run_group_tests_name("vmath", tests, NULL, NULL);
}
