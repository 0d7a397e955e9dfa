/* Modal wing model (tools/sim/modes): the exact discretisation against a
 * series matrix exponential and a quadrature of the noise integral; stationary
 * variances and autocorrelation against the continuous-time analytic values
 * (at a coarse step, where only an exact discretisation gets them right);
 * the damping ramp; outputs; repeatability. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "modes.h"

#define PI 3.14159265358979323846

/* exp(A t), A = [0 1; -w^2 -2 z w], by scaling and squaring of a Taylor series. */
static void expm2(double w, double z, double t, double out[4])
{
    int sq = 0;
    double sc = t;
    while (fabs(sc) * (w * w + 2.0 * z * w + 1.0) > 0.05) {
        sc *= 0.5;
        ++sq;
    }
    const double A[4] = {0.0, sc, -w * w * sc, -2.0 * z * w * sc};
    double term[4] = {1.0, 0.0, 0.0, 1.0}, sum[4] = {1.0, 0.0, 0.0, 1.0};
    for (int n = 1; n < 30; ++n) {
        double nt[4];
        nt[0] = (term[0] * A[0] + term[1] * A[2]) / n;
        nt[1] = (term[0] * A[1] + term[1] * A[3]) / n;
        nt[2] = (term[2] * A[0] + term[3] * A[2]) / n;
        nt[3] = (term[2] * A[1] + term[3] * A[3]) / n;
        memcpy(term, nt, sizeof term);
        for (int i = 0; i < 4; ++i) {
            sum[i] += term[i];
        }
    }
    for (int k = 0; k < sq; ++k) {
        double p[4];
        p[0] = sum[0] * sum[0] + sum[1] * sum[2];
        p[1] = sum[0] * sum[1] + sum[1] * sum[3];
        p[2] = sum[2] * sum[0] + sum[3] * sum[2];
        p[3] = sum[2] * sum[1] + sum[3] * sum[3];
        memcpy(sum, p, sizeof sum);
    }
    memcpy(out, sum, sizeof sum);
}

static void check_discretisation(double f, double z, double q, double h)
{
    const double w = 2.0 * PI * f;
    double phi[4], qd[3], ref[4];
    assert_int_equal(sim_modes_discretise(w, z, q, h, phi, qd), 0);
    expm2(w, z, h, ref);
    for (int i = 0; i < 4; ++i) {
        assert_true(fabs(phi[i] - ref[i]) < 1e-11 * (1.0 + fabs(ref[i])));
    }
    /* Qd = q int_0^h (phi12, phi22)(phi12, phi22)^T dt, composite Simpson */
    const int n = 2000;
    double acc[3] = {0.0, 0.0, 0.0};
    for (int k = 0; k <= n; ++k) {
        double p[4];
        expm2(w, z, h * k / n, p);
        const double wt = (k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0);
        acc[0] += wt * p[1] * p[1];
        acc[1] += wt * p[1] * p[3];
        acc[2] += wt * p[3] * p[3];
    }
    for (int i = 0; i < 3; ++i) {
        const double r = q * acc[i] * h / (3.0 * n);
        assert_true(fabs(qd[i] - r) < 1e-8 * fabs(r));
    }
    /* positive definite */
    assert_true(qd[0] > 0.0 && qd[0] * qd[2] - qd[1] * qd[1] > 0.0);
}

static void test_discretisation(void **state)
{
    (void)state;
    check_discretisation(2.0, 0.01, 1.0, 1e-3);     /* system rate, light damping */
    check_discretisation(7.3, 0.05, 3.0, 1e-3);
    check_discretisation(5.0, 0.003, 0.2, 0.02);    /* flutter-onset damping, 50 Hz */
    check_discretisation(10.0, 0.3, 1.0, 0.07);     /* coarse step: omega h = 4.4 */
    double phi[4] = {9, 9, 9, 9}, qd[3] = {9, 9, 9};
    assert_int_equal(sim_modes_discretise(0.0, 0.1, 1.0, 1e-3, phi, qd), -1);
    assert_int_equal(sim_modes_discretise(1.0, 0.0, 1.0, 1e-3, phi, qd), -1);
    assert_int_equal(sim_modes_discretise(1.0, 1.0, 1.0, 1e-3, phi, qd), -1);
    assert_int_equal(sim_modes_discretise(1.0, 0.1, -1.0, 1e-3, phi, qd), -1);
    assert_int_equal(sim_modes_discretise(1.0, 0.1, 1.0, 0.0, phi, qd), -1);
    assert_int_equal(sim_modes_discretise(1.0, 0.1, NAN, 1e-3, phi, qd), -1);
    assert_true(phi[0] == 9.0 && qd[0] == 9.0);
}

static sim_modes_cfg_t two_modes(double rate)
{
    sim_modes_cfg_t c;
    memset(&c, 0, sizeof c);
    c.n = 2;
    c.rate_hz = rate;
    c.seed = 14;
    c.mode[0] = (sim_mode_cfg_t){2.0, 0.02, 0.02, 0.0, 0.0, 0.010, {0.0, 3.0, 0.0}};
    c.mode[1] = (sim_mode_cfg_t){7.0, 0.05, 0.05, 0.0, 0.0, 0.002, {1.0, 0.0, 1.0}};
    return c;
}

/* Stationary variance of x and v and the normalised autocorrelation of x at
 * lags, against sigma_x^2 = q/(4 z w^3), sigma_v^2 = q/(4 z w) and
 * R(tau)/R(0) = e^{-z w tau} (cos wd tau + z/sqrt(1-z^2) sin wd tau).
 * Step 1/40 s: omega h = 1.1 for the 7 Hz mode, where Euler or any low-order
 * scheme would be off by tens of percent. */
static void test_stationary(void **state)
{
    (void)state;
    const double rate = 40.0, T = 10000.0;
    sim_modes_cfg_t c = two_modes(rate);
    sim_modes_t s;
    assert_int_equal(sim_modes_init(&s, &c), 0);
    enum { NLAG = 4 };
    const int lag[NLAG] = {3, 5, 10, 20};           /* samples */
    double hist[2][32];
    double sxx[2] = {0, 0}, svv[2] = {0, 0}, sxy = 0.0, slag[2][NLAG];
    memset(slag, 0, sizeof slag);
    const long n = (long)(T * rate);
    for (long k = 0; k < n; ++k) {
        for (int m = 0; m < 2; ++m) {
            hist[m][k % 32] = s.x[m];
            sxx[m] += s.x[m] * s.x[m];
            svv[m] += s.v[m] * s.v[m];
            for (int j = 0; j < NLAG; ++j) {
                if (k >= lag[j]) {
                    slag[m][j] += s.x[m] * hist[m][(k - lag[j]) % 32];
                }
            }
        }
        sxy += s.x[0] * s.x[1];
        sim_modes_step(&s);
    }
    for (int m = 0; m < 2; ++m) {
        const double w = 2.0 * PI * c.mode[m].freq_hz, z = c.mode[m].damping0;
        const double q = sim_modes_q(&s, (unsigned)m);
        const double vx = q / (4.0 * z * w * w * w), vv = q / (4.0 * z * w);
        assert_true(fabs(vx - c.mode[m].rms_m * c.mode[m].rms_m) < 1e-12 * vx);
        /* relative sd of a variance estimate of a narrow-band process ~ 1/sqrt(z w T) */
        const double tol = 4.0 / sqrt(z * w * T);
        const double ex = sxx[m] / n, ev = svv[m] / n;
        assert_true(fabs(ex / vx - 1.0) < tol);
        assert_true(fabs(ev / vv - 1.0) < tol);
        const double wd = w * sqrt(1.0 - z * z);
        for (int j = 0; j < NLAG; ++j) {
            const double tau = lag[j] / rate;
            const double r = exp(-z * w * tau) * (cos(wd * tau) + z / sqrt(1.0 - z * z) * sin(wd * tau));
            const double e = slag[m][j] / (n - lag[j]) / ex;
            assert_true(fabs(e - r) < 2.0 * tol);
        }
    }
    /* independent modes */
    assert_true(fabs(sxy / n) < 0.05 * c.mode[0].rms_m * c.mode[1].rms_m);
}

/* Ramp truth, and the response variance after the damping drops: the
 * stationary q/(4 zeta1 w^3) (q unchanged). */
static void test_ramp(void **state)
{
    (void)state;
    sim_modes_cfg_t c;
    memset(&c, 0, sizeof c);
    c.n = 1;
    c.rate_hz = 50.0;
    c.seed = 3;
    c.mode[0] = (sim_mode_cfg_t){5.0, 0.05, 0.01, 10.0, 20.0, 0.001, {0.0, 0.0, 2.0}};
    sim_modes_t s;
    assert_int_equal(sim_modes_init(&s, &c), 0);
    assert_true(sim_modes_damping(&s, 0, 0.0) == 0.05);
    assert_true(sim_modes_damping(&s, 0, 10.0) == 0.05);
    assert_true(fabs(sim_modes_damping(&s, 0, 15.0) - 0.03) < 1e-15);
    assert_true(sim_modes_damping(&s, 0, 20.0) == 0.01);
    assert_true(sim_modes_damping(&s, 0, 1e6) == 0.01);
    assert_true(isnan(sim_modes_damping(&s, 1, 0.0)));
    assert_true(fabs(sim_modes_damped_freq_hz(&s, 0, 0.0) - 5.0 * sqrt(1.0 - 0.0025)) < 1e-14);
    double dir[3];
    sim_modes_dir(&s, 0, dir);
    assert_true(dir[0] == 0.0 && dir[1] == 0.0 && dir[2] == 1.0);
    const double w = 2.0 * PI * 5.0, q = sim_modes_q(&s, 0);
    assert_true(fabs(q - 4.0 * 0.05 * w * w * w * 1e-6) < 1e-12 * q);
    double sxx = 0.0;
    long n = 0;
    const double T = 3000.0;
    while (sim_modes_time(&s) < T) {
        if (sim_modes_time(&s) >= 30.0) {
            sxx += s.x[0] * s.x[0];
            ++n;
        }
        sim_modes_step(&s);
        if (sim_modes_time(&s) > 12.0 && sim_modes_time(&s) < 18.0) {
            assert_true(s.zeta_step[0] < 0.05 && s.zeta_step[0] > 0.01);
        }
    }
    const double v1 = q / (4.0 * 0.01 * w * w * w);
    assert_true(fabs(sxx / n / v1 - 1.0) < 4.0 / sqrt(0.01 * w * (T - 30.0)));
    assert_true(sxx / n > 3.0 * 1e-6);   /* well above the variance at 5 % */
}

/* Outputs: direction-weighted sums; acceleration the structural response;
 * same seed, same sequence; init rejects bad configs. */
static void test_outputs(void **state)
{
    (void)state;
    sim_modes_cfg_t c = two_modes(1000.0);
    sim_modes_t a, b;
    assert_int_equal(sim_modes_init(&a, &c), 0);
    assert_int_equal(sim_modes_init(&b, &c), 0);
    for (int k = 0; k < 1234; ++k) {
        sim_modes_step(&a);
        sim_modes_step(&b);
    }
    assert_memory_equal(a.x, b.x, sizeof a.x);
    double d[3], v[3], acc[3];
    sim_modes_output(&a, d, v, acc);
    const double s2 = 1.0 / sqrt(2.0);
    const double w0 = 2.0 * PI * 2.0, w1 = 2.0 * PI * 7.0;
    const double a0 = -w0 * w0 * a.x[0] - 2.0 * 0.02 * w0 * a.v[0];
    const double a1 = -w1 * w1 * a.x[1] - 2.0 * 0.05 * w1 * a.v[1];
    assert_true(fabs(d[0] - s2 * a.x[1]) < 1e-15);
    assert_true(fabs(d[1] - a.x[0]) < 1e-15);
    assert_true(fabs(v[2] - s2 * a.v[1]) < 1e-15);
    assert_true(fabs(acc[1] - a0) < 1e-12 * fabs(a0) + 1e-15);
    assert_true(fabs(acc[0] - s2 * a1) < 1e-12 * fabs(a1) + 1e-15);
    sim_modes_output(&a, NULL, NULL, acc);  /* NULLs allowed */
    /* a different seed gives a different sequence */
    c.seed = 15;
    assert_int_equal(sim_modes_init(&b, &c), 0);
    assert_true(b.x[0] != a.x[0]);
    sim_modes_cfg_t bad = two_modes(1000.0);
    bad.mode[1].dir[0] = bad.mode[1].dir[2] = 0.0;
    assert_int_equal(sim_modes_init(&b, &bad), -1);
    bad = two_modes(1000.0);
    bad.mode[0].damping1 = 0.0;
    assert_int_equal(sim_modes_init(&b, &bad), -1);
    bad = two_modes(0.0);
    assert_int_equal(sim_modes_init(&b, &bad), -1);
    bad = two_modes(1000.0);
    bad.n = SIM_MODES_MAX + 1;
    assert_int_equal(sim_modes_init(&b, &bad), -1);
    /* at rest */
    c.start_at_rest = 1;
    assert_int_equal(sim_modes_init(&b, &c), 0);
    assert_true(b.x[0] == 0.0 && b.v[1] == 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_discretisation),
        cmocka_unit_test(test_stationary),
        cmocka_unit_test(test_ramp),
        cmocka_unit_test(test_outputs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
