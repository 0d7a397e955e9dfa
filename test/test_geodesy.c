/* geodesy: WGS-84 conversions (known points, round trips), normal gravity
 * (published values, direction, an independent J2 gravitation model) and
 * argument checks. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rng.h"
#include "vpms/geodesy.h"
#include "vpms/vmath.h"

#define PI 3.14159265358979323846
#define D2R (PI / 180.0)

static void test_constants(void **state)
{
    (void)state;
    assert_true(VPMS_EARTH_RATE_RAD_S == 7.292115e-5);
    assert_true(VPMS_WGS84_A == 6378137.0);
    assert_true(fabs(VPMS_WGS84_B - 6356752.314245) < 1e-6);
    assert_true(fabs(VPMS_WGS84_E2 - 6.69437999014e-3) < 1e-14);
    /* m = u0^2 a^2 b / GM */
    const double m = VPMS_EARTH_RATE_RAD_S * VPMS_EARTH_RATE_RAD_S * VPMS_WGS84_A * VPMS_WGS84_A
                   * VPMS_WGS84_B / VPMS_WGS84_GM;
    assert_true(fabs(m - VPMS_WGS84_M) < 1e-13);
    double u[3];
    vpms_geo_earth_rate_ecef(u);
    assert_true(u[0] == 0.0 && u[1] == 0.0 && u[2] == VPMS_EARTH_RATE_RAD_S);
}

static void test_known_points(void **state)
{
    (void)state;
    double r[3], llh[3];
    const double eq[3] = { 0, 0, 0 }, pole[3] = { PI / 2, 0.3, 100.0 };
    const double e90[3] = { 0, PI / 2, -50.0 };
    assert_int_equal(vpms_geo_to_ecef(eq, r), VPMS_OK);
    assert_true(fabs(r[0] - VPMS_WGS84_A) < 1e-9 && fabs(r[1]) < 1e-9 && fabs(r[2]) < 1e-9);
    assert_int_equal(vpms_geo_to_ecef(pole, r), VPMS_OK);
    assert_true(fabs(r[2] - (VPMS_WGS84_B + 100.0)) < 1e-8 && hypot(r[0], r[1]) < 1e-8);
    assert_int_equal(vpms_geo_to_ecef(e90, r), VPMS_OK);
    assert_true(fabs(r[1] - (VPMS_WGS84_A - 50.0)) < 1e-9 && fabs(r[0]) < 1e-8);

    /* back: pole, equator */
    const double rp[3] = { 0, 0, -(VPMS_WGS84_B + 1000.0) };
    assert_int_equal(vpms_geo_from_ecef(rp, llh), VPMS_OK);
    assert_true(fabs(llh[0] + PI / 2) < 1e-15 && llh[1] == 0.0 && fabs(llh[2] - 1000.0) < 1e-8);
    const double re[3] = { 0, -(VPMS_WGS84_A + 20.0), 0 };
    assert_int_equal(vpms_geo_from_ecef(re, llh), VPMS_OK);
    assert_true(fabs(llh[0]) < 1e-15 && fabs(llh[1] + PI / 2) < 1e-15 && fabs(llh[2] - 20.0) < 1e-8);

    /* the paper's site: 55.97 N 37.41 E 190 m; coordinates computed
     * independently (N = a / sqrt(1 - e^2 sin^2 lat)) in long double */
    const double site[3] = { 55.97 * D2R, 37.41 * D2R, 190.0 };
    assert_int_equal(vpms_geo_to_ecef(site, r), VPMS_OK);
    const long double sl = sinl(55.97L * 3.14159265358979323846264L / 180.0L);
    const long double cl = cosl(55.97L * 3.14159265358979323846264L / 180.0L);
    const long double n = 6378137.0L / sqrtl(1.0L - (long double)VPMS_WGS84_E2 * sl * sl);
    const long double rho = (n + 190.0L) * cl;
    assert_true(fabs(hypot(r[0], r[1]) - (double)rho) < 1e-8);
    assert_true(fabs(r[2] - (double)((n * (1.0L - (long double)VPMS_WGS84_E2) + 190.0L) * sl)) < 1e-8);
}

static void test_round_trip(void **state)
{
    (void)state;
    rng_t g;
    rng_seed(&g, 11);
    double worst_lat = 0.0, worst_h = 0.0;
    for (int n = 0; n < 20000; ++n) {
        const double llh[3] = { rng_range(&g, -PI / 2, PI / 2), rng_range(&g, -PI, PI),
                                (n % 2) ? rng_range(&g, -1e4, 2e4) : rng_range(&g, -1e4, 1e6) };
        double r[3], back[3], r2[3];
        assert_int_equal(vpms_geo_to_ecef(llh, r), VPMS_OK);
        assert_int_equal(vpms_geo_from_ecef(r, back), VPMS_OK);
        worst_lat = fmax(worst_lat, fabs(back[0] - llh[0]));
        worst_h = fmax(worst_h, fabs(back[2] - llh[2]));
        assert_true(fabs(back[0] - llh[0]) < 2e-15);
        assert_true(fabs(back[2] - llh[2]) < 1e-8);
        if (fabs(llh[0]) < PI / 2 - 1e-6) {
            assert_true(fabs(remainder(back[1] - llh[1], 2 * PI)) < 2e-15);
        }
        assert_int_equal(vpms_geo_to_ecef(back, r2), VPMS_OK);
        double d[3];
        vpms_v3_sub(r, r2, d);
        assert_true(vpms_v3_norm(d) < 1e-8);
    }
    printf("  round trip: lat %.2e rad, h %.2e m\n", worst_lat, worst_h);
}

static void test_normal_gravity(void **state)
{
    (void)state;
    /* published WGS-84 values (NIMA TR8350.2): equator, pole, 45 deg */
    assert_true(fabs(vpms_geo_normal_gravity(0.0, 0.0) - 9.7803253359) < 1e-10);
    assert_true(fabs(vpms_geo_normal_gravity(PI / 2, 0.0) - 9.8321849378) < 1e-10);
    /* Somigliana at 45 deg evaluated independently in long double */
    {
        const long double ge = 9.7803253359L, gp = 9.8321849378L, a = 6378137.0L;
        const long double b = a * (1.0L - 1.0L / 298.257223563L);
        const long double s2 = 0.5L;
        const long double g45 = (a * ge * (1.0L - s2) + b * gp * s2) / sqrtl(a * a * (1.0L - s2) + b * b * s2);
        assert_true(fabs(vpms_geo_normal_gravity(45 * D2R, 0.0) - (double)g45) < 1e-12);
    }
    /* free-air gradient ~ -3.086e-6 s^-2 */
    const double grad = (vpms_geo_normal_gravity(45 * D2R, 1000.0) - vpms_geo_normal_gravity(45 * D2R, 0.0)) / 1000.0;
    assert_true(fabs(grad + 3.086e-6) < 2e-9);
    assert_true(isnan(vpms_geo_normal_gravity(NAN, 0.0)));
    assert_true(isnan(vpms_geo_normal_gravity(0.0, 2e5)));
}

/* Independent cross-check: gravitation of a J2 Earth plus centrifugal term.
 * It differs from Somigliana normal gravity by J4-level terms only. */
static void j2_gravity(const double r[3], double g[3])
{
    const double j2 = 1.08262998905e-3, a = VPMS_WGS84_A, gm = VPMS_WGS84_GM, w = VPMS_EARTH_RATE_RAD_S;
    const double rn = vpms_v3_norm(r), z2 = r[2] * r[2] / (rn * rn);
    const double k = 1.5 * j2 * (a / rn) * (a / rn);
    const double c = -gm / (rn * rn * rn);
    g[0] = c * r[0] * (1.0 + k * (1.0 - 5.0 * z2)) + w * w * r[0];
    g[1] = c * r[1] * (1.0 + k * (1.0 - 5.0 * z2)) + w * w * r[1];
    g[2] = c * r[2] * (1.0 + k * (3.0 - 5.0 * z2));
}

static void test_gravity_vector(void **state)
{
    (void)state;
    rng_t rg;
    rng_seed(&rg, 12);
    double worst = 0.0;
    for (int n = 0; n < 2000; ++n) {
        const double llh[3] = { rng_range(&rg, -PI / 2, PI / 2), rng_range(&rg, -PI, PI), rng_range(&rg, -500.0, 12000.0) };
        double r[3], g[3], c[3][3], gj[3], d[3];
        assert_int_equal(vpms_geo_to_ecef(llh, r), VPMS_OK);
        assert_int_equal(vpms_geo_gravity_ecef(r, g), VPMS_OK);
        assert_int_equal(vpms_geo_ned_to_ecef(llh[0], llh[1], c), VPMS_OK);
        const double down[3] = { c[0][2], c[1][2], c[2][2] };
        const double gm = vpms_v3_norm(g);
        assert_true(fabs(gm - vpms_geo_normal_gravity(llh[0], llh[2])) < 1e-13);
        /* along the downward ellipsoidal normal */
        vpms_v3_scale(down, gm, d);
        vpms_v3_sub(g, d, d);
        assert_true(vpms_v3_norm(d) < 1e-13);
        j2_gravity(r, gj);
        vpms_v3_sub(g, gj, d);
        worst = fmax(worst, vpms_v3_norm(d));
        assert_true(vpms_v3_norm(d) < 1.5e-4 + 1e-8 * fabs(llh[2])); /* J4-level */
    }
    printf("  |g_N - g_J2| max %.2e m/s^2\n", worst);
}

static void test_bad_input(void **state)
{
    (void)state;
    double r[3] = { 1, 2, 3 }, g[3] = { 7, 7, 7 }, llh[3] = { 9, 9, 9 };
    const double nan3[3] = { NAN, 0, 0 }, inf3[3] = { 0, INFINITY, 0 };
    const double inside[3] = { 1000.0, 0, 0 }, far[3] = { 2e8, 0, 0 };
    const double high[3] = { VPMS_WGS84_A + 2e5, 0, 0 };
    const double badlat[3] = { 2.0, 0, 0 };
    assert_int_equal(vpms_geo_to_ecef(NULL, r), VPMS_E_NULL);
    assert_int_equal(vpms_geo_to_ecef(nan3, r), VPMS_E_NONFINITE);
    assert_int_equal(vpms_geo_to_ecef(badlat, r), VPMS_E_RANGE);
    assert_true(r[0] == 1 && r[1] == 2 && r[2] == 3);
    assert_int_equal(vpms_geo_from_ecef(inf3, llh), VPMS_E_NONFINITE);
    assert_int_equal(vpms_geo_from_ecef(inside, llh), VPMS_E_RANGE);
    assert_int_equal(vpms_geo_from_ecef(far, llh), VPMS_E_RANGE);
    assert_int_equal(vpms_geo_from_ecef(far, NULL), VPMS_E_RANGE);
    assert_true(llh[0] == 9 && llh[1] == 9 && llh[2] == 9);
    assert_int_equal(vpms_geo_gravity_ecef(NULL, g), VPMS_E_NULL);
    assert_int_equal(vpms_geo_gravity_ecef(nan3, g), VPMS_E_NONFINITE);
    assert_int_equal(vpms_geo_gravity_ecef(inside, g), VPMS_E_RANGE);
    assert_int_equal(vpms_geo_gravity_ecef(high, g), VPMS_E_RANGE);
    assert_true(g[0] == 7 && g[1] == 7 && g[2] == 7);
    double c[3][3];
    assert_int_equal(vpms_geo_ned_to_ecef(NAN, 0, c), VPMS_E_NONFINITE);
    assert_int_equal(vpms_geo_ned_to_ecef(0, 0, NULL), VPMS_E_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_constants),
        cmocka_unit_test(test_known_points),
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_normal_gravity),
        cmocka_unit_test(test_gravity_vector),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests_name("geodesy", tests, NULL, NULL);
}
