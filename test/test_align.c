/* Static alignment (src/align.c): levelling from gravity, heading from the NS.
 * References: a true attitude built from geodetic angles; the specific force
 * the IMU would read at rest, -g_N in its axes. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "vpms/align.h"
#include "vpms/geodesy.h"
#include "vpms/vmath.h"

#define DEG (3.14159265358979323846 / 180.0)
#define CM3(m) ((const double (*)[3])(m))

/* body (X fwd, Y up, Z right) -> ECEF for heading/pitch/roll at lat/lon:
 * body -> NED by yaw-pitch-roll of the aircraft, with the ACS axes mapped
 * (X fwd = NED-frame x_b, Y up = -z_b, Z right = y_b). */
static void true_attitude(double lat, double lon, double psi, double theta, double phi, double a[3][3])
{
    double c_ned[3][3], cb[3][3], acs_to_frd[3][3] = {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}}, t[3][3], u[3][3];
    vpms_geo_ned_to_ecef(lat, lon, c_ned);
    const double cps = cos(psi), sps = sin(psi), cth = cos(theta), sth = sin(theta), cph = cos(phi),
                 sph = sin(phi);
    /* FRD body -> NED (3-2-1) */
    const double m[3][3] = {{cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps},
                            {cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps},
                            {-sth, sph * cth, cph * cth}};
    memcpy(cb, m, sizeof cb);
    vpms_m3_mul(CM3(cb), CM3(acs_to_frd), t);
    vpms_m3_mul(CM3(c_ned), CM3(t), u);
    memcpy(a, u, sizeof u);
}

typedef struct {
    vpms_ns_sample_t ns;
    double a_true[3][3];
    double f_body[3];
    double lever[3];
    double eye[3][3];
} fixture_t;

static void setup(fixture_t *fx, double yaw_err)
{
    memset(fx, 0, sizeof *fx);
    const double llh[3] = {55.9 * DEG, 37.4 * DEG, 180.0};
    vpms_geo_to_ecef(llh, fx->ns.r_ecef_m);
    true_attitude(llh[0], llh[1], 30.0 * DEG, 2.0 * DEG, -1.0 * DEG, fx->a_true);
    /* NS attitude: the truth turned by yaw_err about the local up */
    double up[3], g[3], rot[3][3];
    vpms_geo_gravity_ecef(fx->ns.r_ecef_m, g);
    vpms_v3_scale(g, -yaw_err / vpms_v3_norm(g), up);
    vpms_m3_exp(up, rot);
    vpms_m3_mul(CM3(rot), CM3(fx->a_true), fx->ns.a_ns_to_ecef);
    fx->lever[2] = 1.1;
    vpms_m3_identity(fx->eye);
    /* reading at rest at the IMU's position: f = -A^T g(r_imu) */
    double lever_e[3], r[3], gi[3], mg[3];
    vpms_m3_mul_v(CM3(fx->a_true), fx->lever, lever_e);
    vpms_v3_add(fx->ns.r_ecef_m, lever_e, r);
    vpms_geo_gravity_ecef(r, gi);
    vpms_v3_scale(gi, -1.0, mg);
    vpms_m3_tmul_v(CM3(fx->a_true), mg, fx->f_body);
}

static void test_exact(void **state)
{
    (void)state;
    fixture_t fx;
    setup(&fx, 0.0);
    vpms_nav_init_t in;
    assert_int_equal(vpms_align_static(&fx.ns, fx.f_body, CM3(fx.eye), fx.lever, &in), VPMS_OK);
    assert_true(vpms_m3_angle_between(CM3(in.a_body_to_ecef), CM3(fx.a_true)) < 1e-12);
    double d[3], le[3];
    vpms_m3_mul_v(CM3(fx.a_true), fx.lever, le);
    vpms_v3_sub(in.r_ecef_m, fx.ns.r_ecef_m, d);
    for (int k = 0; k < 3; ++k) {
        assert_true(fabs(d[k] - le[k]) < 1e-9);
    }
    assert_true(vpms_m3_orth_error(CM3(in.a_body_to_ecef)) < 1e-12);
}

static void test_heading_from_ns_tilt_from_gravity(void **state)
{
    (void)state;
    fixture_t fx;
    setup(&fx, 2e-3); /* NS heading 2 mrad off */
    /* accelerometer bias 1e-3 m/s^2 on the forward axis: a pitch error of ~1e-4 rad */
    double f0[3], c[3];
    vpms_v3_copy(fx.f_body, f0);
    fx.f_body[0] += 1e-3;
    vpms_v3_cross(f0, fx.f_body, c); /* the tilt error: the angle between true and biased f */
    const double tilt_ref = atan2(vpms_v3_norm(c), vpms_v3_dot(f0, fx.f_body));
    assert_true(tilt_ref > 9e-5 && tilt_ref < 1.1e-4);
    vpms_nav_init_t in;
    assert_int_equal(vpms_align_static(&fx.ns, fx.f_body, CM3(fx.eye), fx.lever, &in), VPMS_OK);
    double e[3][3], phi[3], g[3], up[3];
    vpms_m3_mult(CM3(in.a_body_to_ecef), CM3(fx.a_true), e); /* A * A_true^T: ECS error rotation */
    vpms_m3_log(CM3(e), phi);
    vpms_geo_gravity_ecef(in.r_ecef_m, g);
    vpms_v3_scale(g, -1.0 / vpms_v3_norm(g), up);
    const double yaw = vpms_v3_dot(phi, up);
    double tilt[3];
    vpms_v3_axpy(phi, -yaw, up, tilt);
    assert_true(fabs(yaw - 2e-3) < 2e-5);                           /* heading: the NS's */
    assert_true(fabs(vpms_v3_norm(tilt) - tilt_ref) < 2e-6);       /* tilt: ~ bias / g */
    /* the measured specific force is mapped exactly onto -g */
    double fe[3];
    vpms_m3_mul_v(CM3(in.a_body_to_ecef), fx.f_body, fe);
    assert_true(fabs(vpms_v3_dot(fe, up) - vpms_v3_norm(fx.f_body)) < 1e-9);
}

static void test_accumulator_and_errors(void **state)
{
    (void)state;
    fixture_t fx;
    setup(&fx, 0.0);
    vpms_align_acc_t acc;
    vpms_align_acc_init(&acc);
    double m[3], sd[3], w[3];
    assert_int_equal(vpms_align_acc_mean(&acc, m, sd, w), VPMS_E_EMPTY);
    vpms_imu_sample_t s;
    memset(&s, 0, sizeof s);
    for (int i = 0; i < 1000; ++i) { /* +-0.01 alternating: mean exact, std 0.01 */
        for (int k = 0; k < 3; ++k) {
            s.f_body_mps2[k] = fx.f_body[k] + ((i & 1) ? 0.01 : -0.01);
        }
        s.w_body_rad_s[1] = 1e-5;
        assert_int_equal(vpms_align_acc_add(&acc, &s), VPMS_OK);
    }
    s.f_body_mps2[0] = NAN;
    assert_int_equal(vpms_align_acc_add(&acc, &s), VPMS_E_NONFINITE);
    assert_int_equal(acc.rejected, 1);
    assert_int_equal(acc.n, 1000);
    assert_int_equal(vpms_align_acc_mean(&acc, m, sd, w), VPMS_OK);
    for (int k = 0; k < 3; ++k) {
        assert_true(fabs(m[k] - fx.f_body[k]) < 1e-9);
        assert_true(fabs(sd[k] - 0.01 * sqrt(1000.0 / 999.0)) < 1e-9);
    }
    assert_true(fabs(w[1] - 1e-5) < 1e-15);

    vpms_nav_init_t in, before;
    memset(&in, 0x5A, sizeof in);
    before = in;
    double small[3] = {0.0, 1.0, 0.0}; /* 1 m/s^2: not gravity */
    assert_int_equal(vpms_align_static(&fx.ns, small, CM3(fx.eye), fx.lever, &in), VPMS_E_RANGE);
    double bad[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, -1}}; /* a mirror */
    assert_int_equal(vpms_align_static(&fx.ns, fx.f_body, CM3(bad), fx.lever, &in), VPMS_E_RANGE);
    double nanv[3] = {NAN, 0.0, 0.0};
    assert_int_equal(vpms_align_static(&fx.ns, fx.f_body, CM3(fx.eye), nanv, &in), VPMS_E_NONFINITE);
    assert_int_equal(vpms_align_static(NULL, fx.f_body, CM3(fx.eye), fx.lever, &in), VPMS_E_NULL);
    fx.ns.r_ecef_m[0] = 10.0; /* inside the Earth */
    assert_int_equal(vpms_align_static(&fx.ns, fx.f_body, CM3(fx.eye), fx.lever, &in), VPMS_E_RANGE);
    assert_memory_equal(&in, &before, sizeof in);
}

/* Each argument NULL and each input non-finite in turn, the accumulator's
 * saturation and its optional outputs, an NS attitude that is not a rotation
 * and a specific force far above gravity: the status, the output untouched. */
static void test_each_argument(void **state)
{
    (void)state;
    fixture_t fx;
    setup(&fx, 0.0);
    vpms_align_acc_t acc;
    vpms_align_acc_init(NULL); /* tolerated */
    vpms_align_acc_init(&acc);
    vpms_imu_sample_t s;
    memset(&s, 0, sizeof s);
    vpms_v3_copy(fx.f_body, s.f_body_mps2);
    assert_int_equal(vpms_align_acc_add(NULL, &s), VPMS_E_NULL);
    assert_int_equal(vpms_align_acc_add(&acc, NULL), VPMS_E_NULL);
    s.w_body_rad_s[2] = INFINITY;
    assert_int_equal(vpms_align_acc_add(&acc, &s), VPMS_E_NONFINITE);
    s.w_body_rad_s[2] = 0.0;
    acc.rejected = UINT32_MAX; /* the count saturates */
    s.f_body_mps2[1] = NAN;
    assert_int_equal(vpms_align_acc_add(&acc, &s), VPMS_E_NONFINITE);
    assert_true(acc.rejected == UINT32_MAX);
    vpms_v3_copy(fx.f_body, s.f_body_mps2);
    assert_int_equal(acc.n, 0);
    /* identical samples of exactly representable sums: std exactly 0 */
    const double fx3[3] = { 1.0, -9.75, 0.5 };
    vpms_v3_copy(fx3, s.f_body_mps2);
    assert_int_equal(vpms_align_acc_add(&acc, &s), VPMS_OK);
    assert_int_equal(vpms_align_acc_add(&acc, &s), VPMS_OK);
    assert_int_equal(vpms_align_acc_add(&acc, &s), VPMS_OK);
    double m[3] = { 7, 7, 7 }, sd[3] = { 7, 7, 7 }, w[3] = { 7, 7, 7 };
    assert_int_equal(vpms_align_acc_mean(NULL, m, sd, w), VPMS_E_NULL);
    assert_int_equal(vpms_align_acc_mean(&acc, NULL, NULL, NULL), VPMS_OK);
    assert_true(m[0] == 7.0 && sd[0] == 7.0 && w[0] == 7.0);
    assert_int_equal(vpms_align_acc_mean(&acc, m, sd, w), VPMS_OK);
    for (int k = 0; k < 3; ++k) {
        assert_true(sd[k] == 0.0);
        assert_true(m[k] == fx3[k]);
        assert_true(w[k] == 0.0);
    }
    const vpms_align_acc_t keep = acc;
    acc.n = UINT32_MAX;
    assert_int_equal(vpms_align_acc_add(&acc, &s), VPMS_E_FULL);
    assert_true(acc.n == UINT32_MAX && acc.sum_f_mps2[0] == keep.sum_f_mps2[0]);

    vpms_nav_init_t in, before;
    memset(&in, 0x5A, sizeof in);
    before = in;
    assert_int_equal(vpms_align_static(&fx.ns, NULL, CM3(fx.eye), fx.lever, &in), VPMS_E_NULL);
    assert_int_equal(vpms_align_static(&fx.ns, fx.f_body, NULL, fx.lever, &in), VPMS_E_NULL);
    assert_int_equal(vpms_align_static(&fx.ns, fx.f_body, CM3(fx.eye), NULL, &in), VPMS_E_NULL);
    assert_int_equal(vpms_align_static(&fx.ns, fx.f_body, CM3(fx.eye), fx.lever, NULL), VPMS_E_NULL);
    double nanv[3] = { 0.0, NAN, 0.0 }, nanm[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, NAN } };
    assert_int_equal(vpms_align_static(&fx.ns, nanv, CM3(fx.eye), fx.lever, &in), VPMS_E_NONFINITE);
    assert_int_equal(vpms_align_static(&fx.ns, fx.f_body, CM3(nanm), fx.lever, &in), VPMS_E_NONFINITE);
    fixture_t fb = fx;
    fb.ns.r_ecef_m[2] = NAN;
    assert_int_equal(vpms_align_static(&fb.ns, fx.f_body, CM3(fx.eye), fx.lever, &in), VPMS_E_NONFINITE);
    fb = fx;
    fb.ns.u_ecef_mps[0] = INFINITY;
    assert_int_equal(vpms_align_static(&fb.ns, fx.f_body, CM3(fx.eye), fx.lever, &in), VPMS_E_NONFINITE);
    fb = fx;
    fb.ns.a_ns_to_ecef[1][1] = NAN;
    assert_int_equal(vpms_align_static(&fb.ns, fx.f_body, CM3(fx.eye), fx.lever, &in), VPMS_E_NONFINITE);
    fb = fx;
    fb.ns.a_ns_to_ecef[0][0] *= 1.001; /* not orthonormal */
    assert_int_equal(vpms_align_static(&fb.ns, fx.f_body, CM3(fx.eye), fx.lever, &in), VPMS_E_RANGE);
    double f3[3];
    vpms_v3_scale(fx.f_body, 3.0, f3); /* 3 g at rest: not gravity */
    assert_int_equal(vpms_align_static(&fx.ns, f3, CM3(fx.eye), fx.lever, &in), VPMS_E_RANGE);
    assert_memory_equal(&in, &before, sizeof in);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exact),
        cmocka_unit_test(test_heading_from_ns_tilt_from_gravity),
        cmocka_unit_test(test_accumulator_and_errors),
        cmocka_unit_test(test_each_argument),
    };
    return cmocka_run_group_tests_name("align", tests, NULL, NULL);
}
