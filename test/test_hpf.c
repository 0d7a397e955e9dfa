/* Second-order Butterworth high-pass: response against the analytic transfer
 * function of the prewarped bilinear design, start-up, argument checks. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "vpms/hpf.h"

#define PI 3.14159265358979323846

/* Analytic response of the design at f: the Butterworth prototype evaluated at
 * the prewarped frequency ratio r = tan(pi f/fs) / tan(pi fc/fs):
 * H = -r^2 / (1 - r^2 + j sqrt(2) r). */
static void analytic(double f, double fc, double fs, double *mag, double *phase)
{
    const double r = tan(PI * f / fs) / tan(PI * fc / fs);
    const double re_d = 1.0 - r * r, im_d = sqrt(2.0) * r;
    *mag = r * r / sqrt(re_d * re_d + im_d * im_d);
    *phase = atan2(0.0, -r * r) - atan2(im_d, re_d);   /* pi - arg(den) */
}

/* Drive axis k with sin(2 pi f t) (other axes with scaled copies), skip the
 * transient, then project the output on sin/cos over whole periods. */
static void measure(double f, double fc, double fs, double settle_s,
                    double *mag, double *phase)
{
    vpms_hp2_t hp;
    assert_int_equal(vpms_hp2_init(&hp, fc, fs), VPMS_OK);
    const long n_settle = (long)(settle_s * fs);
    const long per = (long)llround(fs / f);           /* f chosen so fs/f is integral */
    const long n_meas = per * (long)ceil(20.0 * fs / (double)per); /* >= 20 s */
    double ss = 0.0, sc = 0.0, s_other = 0.0;
    for (long i = 0; i < n_settle + n_meas; ++i) {
        const double t = (double)i / fs;
        const double s = sin(2.0 * PI * f * t);
        double x[3] = {s, 3.0 * s + 7.0, -0.5 * s}, y[3];
        assert_int_equal(vpms_hp2_step(&hp, x, y), VPMS_OK);
        if (i >= n_settle) {
            ss += y[0] * s;
            sc += y[0] * cos(2.0 * PI * f * t);
            /* axes are independent and linear: y1 = 3 y0, y2 = -0.5 y0 */
            s_other += fabs(y[1] - 3.0 * y[0]) + fabs(y[2] + 0.5 * y[0]);
        }
    }
    ss *= 2.0 / (double)n_meas;
    sc *= 2.0 / (double)n_meas;
    *mag = sqrt(ss * ss + sc * sc);
    *phase = atan2(sc, ss);
    assert_true(s_other / (double)n_meas < 1e-9);
}

static void check_freq(double f, double fc, double fs, double tol_mag, double tol_ph)
{
    double m, p, ma, pa;
    measure(f, fc, fs, 60.0 / fc, &m, &p);
    analytic(f, fc, fs, &ma, &pa);
    assert_true(fabs(m - ma) < tol_mag);
    double dp = p - pa;
    while (dp > PI) dp -= 2.0 * PI;
    while (dp < -PI) dp += 2.0 * PI;
    assert_true(fabs(dp) < tol_ph);
}

/* -3 dB and +90 degrees at the corner, at the core's two rates. */
static void test_corner(void **state)
{
    (void)state;
    double m, p;
    measure(0.1, 0.1, 100.0, 600.0, &m, &p);
    assert_true(fabs(m - 1.0 / sqrt(2.0)) < 1e-5);
    assert_true(fabs(20.0 * log10(m) + 3.0103) < 1e-3);
    assert_true(fabs(p - PI / 2.0) < 1e-4);
    measure(1.0, 1.0, 1000.0, 60.0, &m, &p);
    assert_true(fabs(m - 1.0 / sqrt(2.0)) < 1e-5);
    assert_true(fabs(p - PI / 2.0) < 1e-4);
}

/* The whole curve matches the analytic transfer function. */
static void test_response_curve(void **state)
{
    (void)state;
    const double fs = 100.0, fc = 0.1;
    const double freqs[] = {0.02, 0.05, 0.2, 0.5, 1.0, 5.0, 20.0, 25.0};
    for (size_t i = 0; i < sizeof freqs / sizeof freqs[0]; ++i) {
        check_freq(freqs[i], fc, fs, 1e-5, 2e-4);
    }
    /* near Nyquist the prewarping matters: 33.3 Hz of 100 Hz, corner 10 Hz
     * (an unwarped design would be off there by several percent) */
    check_freq(100.0 / 3.0, 10.0, 100.0, 1e-6, 1e-5);
    check_freq(10.0, 10.0, 100.0, 1e-6, 1e-5);
}

/* High frequencies pass with unit gain; low ones are rejected as r^2. */
static void test_limits(void **state)
{
    (void)state;
    double m, p;
    measure(10.0, 0.1, 1000.0, 600.0, &m, &p);
    assert_true(fabs(m - 1.0) < 1e-5);
    assert_true(fabs(p - sqrt(2.0) * 0.01) < 1e-4);  /* phase lead ~ sqrt(2) fc/f */
    measure(0.01, 0.1, 100.0, 600.0, &m, &p);
    assert_true(fabs(m - 0.01) < 2e-4);   /* (f/fc)^2 = 0.01, 40 dB down */
}

/* DC: a constant gives exactly zero from the first sample (steady-state
 * start); a step and a ramp (two zeros at DC) decay to zero. */
static void test_dc(void **state)
{
    (void)state;
    vpms_hp2_t hp;
    assert_int_equal(vpms_hp2_init(&hp, 0.1, 100.0), VPMS_OK);
    double y[3];
    for (int i = 0; i < 1000; ++i) {
        const double x[3] = {9.6, -1.1, 0.25};
        assert_int_equal(vpms_hp2_step(&hp, x, y), VPMS_OK);
        assert_true(y[0] == 0.0 && y[1] == 0.0 && y[2] == 0.0);
    }
    /* a step of 1 after the start: first output equals b0 ~ 1, then decays */
    double peak = 0.0;
    for (int i = 0; i < 20000; ++i) {
        const double x[3] = {10.6, -1.1 + 1e-3 * i / 100.0, 0.25};
        assert_int_equal(vpms_hp2_step(&hp, x, y), VPMS_OK);
        if (i == 0) {
            peak = y[0];
        }
    }
    assert_true(peak > 0.99 && peak <= 1.0);
    assert_true(fabs(y[0]) < 1e-9);       /* 200 s = 89 time constants */
    assert_true(fabs(y[1]) < 1e-9);       /* ramp 1 mm/s rejected */
    assert_true(y[2] == 0.0);
    /* reset: the next sample is the new reference */
    assert_int_equal(vpms_hp2_reset(&hp), VPMS_OK);
    const double x0[3] = {-5.0, 5.0, 1e3};
    assert_int_equal(vpms_hp2_step(&hp, x0, y), VPMS_OK);
    assert_true(y[0] == 0.0 && y[1] == 0.0 && y[2] == 0.0);
}

/* In-place use (y == x) gives the same numbers as separate arrays. */
static void test_alias(void **state)
{
    (void)state;
    vpms_hp2_t a, b;
    assert_int_equal(vpms_hp2_init(&a, 0.5, 100.0), VPMS_OK);
    b = a;
    for (int i = 0; i < 500; ++i) {
        double x[3] = {sin(0.1 * i), cos(0.03 * i), (double)(i % 7)}, y[3];
        assert_int_equal(vpms_hp2_step(&a, x, y), VPMS_OK);
        assert_int_equal(vpms_hp2_step(&b, x, x), VPMS_OK);
        assert_memory_equal(x, y, sizeof y);
    }
}

static void test_bad_args(void **state)
{
    (void)state;
    vpms_hp2_t hp, ref;
    memset(&hp, 0xA5, sizeof hp);
    ref = hp;
    assert_int_equal(vpms_hp2_init(NULL, 0.1, 100.0), VPMS_E_NULL);
    assert_int_equal(vpms_hp2_init(&hp, NAN, 100.0), VPMS_E_NONFINITE);
    assert_int_equal(vpms_hp2_init(&hp, 0.1, INFINITY), VPMS_E_NONFINITE);
    assert_int_equal(vpms_hp2_init(&hp, 0.0, 100.0), VPMS_E_RANGE);
    assert_int_equal(vpms_hp2_init(&hp, -0.1, 100.0), VPMS_E_RANGE);
    assert_int_equal(vpms_hp2_init(&hp, 0.1, 0.0), VPMS_E_RANGE);
    assert_int_equal(vpms_hp2_init(&hp, 0.1, -100.0), VPMS_E_RANGE);
    assert_int_equal(vpms_hp2_init(&hp, 45.0, 100.0), VPMS_E_RANGE);
    assert_memory_equal(&hp, &ref, sizeof hp);

    double y[3] = {1.0, 2.0, 3.0};
    const double x[3] = {0.0, 0.0, 0.0};
    assert_int_equal(vpms_hp2_step(&hp, x, y), VPMS_E_STATE);   /* never initialised */
    assert_int_equal(vpms_hp2_reset(&hp), VPMS_E_STATE);
    assert_int_equal(vpms_hp2_reset(NULL), VPMS_E_NULL);

    assert_int_equal(vpms_hp2_init(&hp, 44.9, 100.0), VPMS_OK);
    assert_int_equal(vpms_hp2_init(&hp, 0.1, 100.0), VPMS_OK);
    const double x1[3] = {1.0, 2.0, 3.0};
    assert_int_equal(vpms_hp2_step(&hp, x1, y), VPMS_OK);
    ref = hp;
    const double ybefore[3] = {y[0], y[1], y[2]};
    const double xnan[3] = {1.0, NAN, 3.0};
    const double xinf[3] = {1.0, 2.0, -INFINITY};
    assert_int_equal(vpms_hp2_step(&hp, xnan, y), VPMS_E_NONFINITE);
    assert_int_equal(vpms_hp2_step(&hp, xinf, y), VPMS_E_NONFINITE);
    assert_int_equal(vpms_hp2_step(NULL, x1, y), VPMS_E_NULL);
    assert_int_equal(vpms_hp2_step(&hp, NULL, y), VPMS_E_NULL);
    assert_int_equal(vpms_hp2_step(&hp, x1, NULL), VPMS_E_NULL);
    assert_memory_equal(&hp, &ref, sizeof hp);
    assert_memory_equal(y, ybefore, sizeof y);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_corner),
        cmocka_unit_test(test_response_curve),
        cmocka_unit_test(test_limits),
        cmocka_unit_test(test_dc),
        cmocka_unit_test(test_alias),
        cmocka_unit_test(test_bad_args),
    };
    return cmocka_run_group_tests_name("hpf", tests, NULL, NULL);
}
