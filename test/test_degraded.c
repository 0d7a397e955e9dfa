/* Degraded paths of the modules below the system layer (issue 10, coverage):
 * every configuration check at its boundary (the limit accepted, the next
 * double beyond it and NaN rejected, the field named), and the error returns of
 * the UD filter, the mechanisation, geodesy and the high-pass for NULL, size,
 * non-finite and out-of-range arguments, each with the state left untouched. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "vpms/cancodec.h"
#include "vpms/errmodel.h"
#include "vpms/geodesy.h"
#include "vpms/hpf.h"
#include "vpms/mech.h"
#include "vpms/ud.h"
#include "vpms/vpms.h"
#include "vpms/hal.h"
#include "sim/scenario.h"
#include "../src/sys.h"

/* ---- configuration: every double field at and beyond its limits --------------- */

static void expect_bad(const vpms_config_t *c, const char *name)
{
    const char *bad = NULL;
    assert_int_equal(vpms_config_validate(c, &bad), VPMS_E_CONFIG);
    assert_non_null(bad);
    assert_string_equal(bad, name);
}

/* Every row's range is tested from the table itself (test_config_table.c);
 * here the rules between fields and the integer edges. */
static void test_config_integer_fields(void **state)
{
    (void)state;
    vpms_config_t c0, c;
    vpms_config_default(&c0);
    assert_int_equal(vpms_config_validate(NULL, NULL), VPMS_E_NULL);
    c = c0; c.t0_us = -((int64_t)1 << 61) - 1; expect_bad(&c, "t0_us");
    c = c0; c.t0_us = ((int64_t)1 << 61) + 1; expect_bad(&c, "t0_us");
    c = c0; c.t0_us = (int64_t)1 << 61; assert_int_equal(vpms_config_validate(&c, NULL), VPMS_OK);
    c = c0; c.imu_rate_hz = 40; expect_bad(&c, "imu_rate_hz");
    c = c0; c.imu_rate_hz = 20000; expect_bad(&c, "imu_rate_hz");
    c = c0; c.imu_rate_hz = 999; expect_bad(&c, "imu_rate_hz");          /* 1e6 % 999 != 0 */
    c = c0; c.filter_divisor = 0; expect_bad(&c, "filter_divisor");
    c = c0; c.filter_divisor = 1001; expect_bad(&c, "filter_divisor");
    c = c0; c.ds_rate_hz = 0; expect_bad(&c, "ds_rate_hz");
    c = c0; c.ds_rate_hz = 2000; expect_bad(&c, "ds_rate_hz");
    c = c0; c.ds_rate_hz = 300; expect_bad(&c, "ds_rate_hz");            /* 1000 % 300 != 0 */
    c = c0; c.ds_rate_hz = 200; expect_bad(&c, "ds_rate_hz");            /* 5 ticks, divisor 10 */
    c = c0; c.ds_rate_hz = 50; assert_int_equal(vpms_config_validate(&c, NULL), VPMS_OK);
    c = c0; c.ns_rate_hz = 0; expect_bad(&c, "ns_rate_hz");
    c = c0; c.ns_rate_hz = 1001; expect_bad(&c, "ns_rate_hz");
    c = c0; c.phi_order = 0; expect_bad(&c, "phi_order");
    c = c0; c.phi_order = 7; expect_bad(&c, "phi_order");
    c = c0; c.correction = (vpms_correction_t)2; expect_bad(&c, "correction");
    c = c0; c.use_imu1 = 2; expect_bad(&c, "use_imu1");
    c = c0; c.use_imu1 = -1; expect_bad(&c, "use_imu1");
    /* the hp corner limit follows the IMU rate */
    c = c0; c.imu_rate_hz = 100; c.filter_divisor = 1; c.ds_rate_hz = 100; c.ns_rate_hz = 10;
    c.hp_corner_hz = 25.0; assert_int_equal(vpms_config_validate(&c, NULL), VPMS_OK);
    c.hp_corner_hz = 25.5; expect_bad(&c, "hp_corner_hz");
    /* default setters tolerate NULL */
    vpms_config_default(NULL);
}

/* ---- UD filter error returns ---------------------------------------------------- */

#define UN 4
static double g_store[VPMS_UD_PACKED_LEN(UN)];
static double g_work[512];

static void ud_make(vpms_ud_t *f)
{
    const double p0[UN] = { 1.0, 2.0, 3.0, 4.0 };
    assert_int_equal(vpms_ud_init(f, g_store, VPMS_UD_PACKED_LEN(UN), UN, p0), VPMS_OK);
}

static void test_ud_bad_arguments(void **state)
{
    (void)state;
    vpms_ud_t f;
    const double p0[UN] = { 1.0, 2.0, 3.0, 4.0 };
    double p0n[UN] = { 1.0, NAN, 3.0, 4.0 };
    double p0neg[UN] = { 1.0, -2.0, 3.0, 4.0 };
    assert_int_equal(vpms_ud_init(NULL, g_store, VPMS_UD_PACKED_LEN(UN), UN, p0), VPMS_E_NULL);
    assert_int_equal(vpms_ud_init(&f, NULL, VPMS_UD_PACKED_LEN(UN), UN, p0), VPMS_E_NULL);
    assert_int_equal(vpms_ud_init(&f, g_store, VPMS_UD_PACKED_LEN(UN), UN, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_ud_init(&f, g_store, VPMS_UD_PACKED_LEN(UN), 0, p0), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_init(&f, g_store, VPMS_UD_PACKED_LEN(UN), VPMS_UD_MAX_N + 1, p0),
                     VPMS_E_SIZE);
    assert_int_equal(vpms_ud_init(&f, g_store, VPMS_UD_PACKED_LEN(UN) - 1, UN, p0), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_init(&f, g_store, VPMS_UD_PACKED_LEN(UN), UN, p0n), VPMS_E_NONFINITE);
    assert_int_equal(vpms_ud_init(&f, g_store, VPMS_UD_PACKED_LEN(UN), UN, p0neg), VPMS_E_RANGE);
    ud_make(&f);
    double saved[VPMS_UD_PACKED_LEN(UN)];
    memcpy(saved, g_store, sizeof saved);
    /* set_diag / set_cov */
    assert_int_equal(vpms_ud_set_diag(&f, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_ud_set_diag(&f, p0n), VPMS_E_NONFINITE);
    vpms_ud_t fbad = f;
    fbad.n = 0;
    assert_int_equal(vpms_ud_set_diag(&fbad, p0), VPMS_E_SIZE);
    fbad = f;
    fbad.ud = NULL;
    assert_int_equal(vpms_ud_set_diag(&fbad, p0), VPMS_E_NULL);
    double p[UN * UN];
    memset(p, 0, sizeof p);
    for (int i = 0; i < UN; ++i) {
        p[i * UN + i] = 1.0;
    }
    assert_int_equal(vpms_ud_set_cov(&f, NULL, g_work, 64), VPMS_E_NULL);
    assert_int_equal(vpms_ud_set_cov(&f, p, NULL, 64), VPMS_E_NULL);
    assert_int_equal(vpms_ud_set_cov(&fbad, p, g_work, 64), VPMS_E_NULL);
    assert_int_equal(vpms_ud_set_cov(&f, p, g_work, VPMS_UD_PACKED_LEN(UN) - 1), VPMS_E_SIZE);
    assert_memory_equal(saved, g_store, sizeof saved);
    /* readers */
    double d[UN], pc[UN * UN];
    assert_int_equal(vpms_ud_cov_diag(&f, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_ud_cov_diag(&fbad, d), VPMS_E_NULL);
    assert_int_equal(vpms_ud_cov(&f, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_ud_cov(&fbad, pc), VPMS_E_NULL);
    assert_int_equal(vpms_ud_cov_diag(&f, d), VPMS_OK);
    assert_true(d[3] == 4.0 && d[0] == 1.0);
    /* check: negative D, non-finite U, with and without bad_index */
    size_t bi = 99;
    assert_int_equal(vpms_ud_check(&f, NULL), VPMS_OK);
    assert_int_equal(vpms_ud_check(&f, &bi), VPMS_OK);
    assert_int_equal(bi, UN);
    assert_int_equal(vpms_ud_check(&fbad, &bi), VPMS_E_NULL);
    g_store[VPMS_UD_IDX(2, 2)] = -1.0;
    assert_int_equal(vpms_ud_check(&f, NULL), VPMS_E_NOT_POSDEF);
    assert_int_equal(vpms_ud_check(&f, &bi), VPMS_E_NOT_POSDEF);
    assert_int_equal(bi, 2);
    g_store[VPMS_UD_IDX(2, 2)] = INFINITY;
    assert_int_equal(vpms_ud_check(&f, &bi), VPMS_E_NOT_POSDEF);
    memcpy(g_store, saved, sizeof saved);
    g_store[VPMS_UD_IDX(1, 3)] = NAN;
    assert_int_equal(vpms_ud_check(&f, NULL), VPMS_E_NONFINITE);
    assert_int_equal(vpms_ud_check(&f, &bi), VPMS_E_NONFINITE);
    assert_int_equal(bi, 3);
    memcpy(g_store, saved, sizeof saved);
}

static void test_ud_update_bad_arguments(void **state)
{
    (void)state;
    vpms_ud_t f, fbad;
    ud_make(&f);
    fbad = f;
    fbad.n = VPMS_UD_MAX_N + 1;
    double saved[VPMS_UD_PACKED_LEN(UN)];
    memcpy(saved, g_store, sizeof saved);
    double phi[UN * UN], gam[UN], q1[1] = { 1e-3 };
    memset(phi, 0, sizeof phi);
    for (int i = 0; i < UN; ++i) {
        phi[i * UN + i] = 1.0;
        gam[i] = 1.0;
    }
    const size_t wl = VPMS_UD_WORK_LEN(UN, UN, 1);
    assert_int_equal(vpms_ud_time_update_dense(&fbad, phi, gam, q1, 1, g_work, wl), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_time_update_dense(&f, NULL, gam, q1, 1, g_work, wl), VPMS_E_NULL);
    assert_int_equal(vpms_ud_time_update_dense(&f, phi, gam, NULL, 1, g_work, wl), VPMS_E_NULL);
    assert_int_equal(vpms_ud_time_update_dense(&f, phi, gam, q1, 1, NULL, wl), VPMS_E_NULL);
    assert_int_equal(vpms_ud_time_update_dense(&f, phi, gam, q1, 1, g_work, wl - 1), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_time_update_dense(&f, phi, gam, q1, VPMS_UD_MAX_Q + 1, g_work, 512),
                     VPMS_E_SIZE);
    phi[5] = NAN;
    assert_int_equal(vpms_ud_time_update_dense(&f, phi, gam, q1, 1, g_work, wl), VPMS_E_NONFINITE);
    phi[5] = 0.0;
    assert_memory_equal(saved, g_store, sizeof saved);
    /* scalar update and innovation variance */
    const double h[UN] = { 1.0, 0.0, 0.0, 0.0 };
    double k[UN], alpha = 0.0, nis = 0.0;
    vpms_ud_scalar_t res;
    assert_int_equal(vpms_ud_innov_var(&f, h, 1.0, NULL, g_work, 64), VPMS_E_NULL);
    assert_int_equal(vpms_ud_innov_var(&f, NULL, 1.0, &alpha, g_work, 64), VPMS_E_NULL);
    assert_int_equal(vpms_ud_innov_var(&f, h, 1.0, &alpha, NULL, 64), VPMS_E_NULL);
    assert_int_equal(vpms_ud_innov_var(&f, h, 1.0, &alpha, g_work, UN - 1), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_innov_var(&f, h, 1.0, &alpha, g_work, 64), VPMS_OK);
    assert_true(fabs(alpha - 2.0) < 1e-15); /* P11 + r = 1 + 1 */
    assert_int_equal(vpms_ud_nis(3.0, 2.0, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_ud_nis(NAN, 2.0, &nis), VPMS_E_NONFINITE);
    assert_int_equal(vpms_ud_nis(3.0, INFINITY, &nis), VPMS_E_NONFINITE);
    assert_int_equal(vpms_ud_nis(3.0, 2.0, &nis), VPMS_OK);
    assert_true(nis == 4.5);
    assert_int_equal(vpms_ud_update_scalar(&f, h, 1.0, 0.5, NULL, &res, g_work, 64), VPMS_E_NULL);
    assert_int_equal(vpms_ud_update_scalar(&f, h, 1.0, NAN, k, &res, g_work, 64), VPMS_E_NONFINITE);
    assert_int_equal(vpms_ud_update_scalar(&fbad, h, 1.0, 0.5, k, &res, g_work, 64), VPMS_E_SIZE);
    assert_memory_equal(saved, g_store, sizeof saved);
    assert_int_equal(vpms_ud_update_scalar(&f, h, 1.0, 0.5, k, NULL, g_work, 64), VPMS_OK);
    assert_true(fabs(k[0] - 0.5) < 1e-15); /* K = P11 / (P11 + r) */
    memcpy(g_store, saved, sizeof saved);
    /* sequential update */
    const double r[2] = { 1.0, 1.0 }, z[2] = { 0.1, NAN };
    double dx[UN] = { 0, 0, 0, 0 }, hh[2 * UN];
    memcpy(hh, h, sizeof h);
    memcpy(hh + UN, h, sizeof h);
    assert_int_equal(vpms_ud_update_seq(&f, 1, NULL, r, z, dx, NULL, g_work, 64), VPMS_E_NULL);
    assert_int_equal(vpms_ud_update_seq(&f, 1, hh, r, z, NULL, NULL, g_work, 64), VPMS_E_NULL);
    assert_int_equal(vpms_ud_update_seq(&f, 0, hh, r, z, dx, NULL, g_work, 64), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_update_seq(&f, VPMS_UD_MAX_M + 1, hh, r, z, dx, NULL, g_work, 64),
                     VPMS_E_SIZE);
    assert_int_equal(vpms_ud_update_seq(&f, 1, hh, r, z, dx, NULL, g_work, 3 * UN - 1), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_update_seq(&f, 2, hh, r, z, dx, NULL, g_work, 64), VPMS_E_NONFINITE);
    assert_int_equal(vpms_ud_update_seq(&fbad, 1, hh, r, z, dx, NULL, g_work, 64), VPMS_E_SIZE);
    assert_memory_equal(saved, g_store, sizeof saved);
    double nis_sum = -1.0;
    assert_int_equal(vpms_ud_update_seq(&f, 1, hh, r, z, dx, &nis_sum, g_work, 64), VPMS_OK);
    assert_true(fabs(dx[0] - 0.05) < 1e-15);          /* K z = 0.5 * 0.1 */
    assert_true(fabs(nis_sum - 0.01 / 2.0) < 1e-15);  /* z^2 / alpha */
    memcpy(g_store, saved, sizeof saved);
    /* decorrelation */
    double rc[4] = { 1.0, 0.0, 0.0, 1.0 }, zz[2] = { 1.0, 2.0 }, ro[2];
    double h2[2 * UN];
    memcpy(h2, hh, sizeof h2);
    assert_int_equal(vpms_ud_decorrelate(2, UN, NULL, h2, zz, ro), VPMS_E_NULL);
    assert_int_equal(vpms_ud_decorrelate(2, UN, rc, h2, zz, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_ud_decorrelate(0, UN, rc, h2, zz, ro), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_decorrelate(2, 0, rc, h2, zz, ro), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_decorrelate(VPMS_UD_MAX_M + 1, UN, rc, h2, zz, ro), VPMS_E_SIZE);
    assert_int_equal(vpms_ud_decorrelate(2, VPMS_UD_MAX_N + 1, rc, h2, zz, ro), VPMS_E_SIZE);
    rc[3] = NAN;
    assert_int_equal(vpms_ud_decorrelate(2, UN, rc, h2, zz, ro), VPMS_E_NONFINITE);
    rc[3] = 1.0;
    zz[1] = INFINITY;
    assert_int_equal(vpms_ud_decorrelate(2, UN, rc, h2, zz, ro), VPMS_E_NONFINITE);
    zz[1] = 2.0;
    h2[3] = NAN;
    assert_int_equal(vpms_ud_decorrelate(2, UN, rc, h2, zz, ro), VPMS_E_NONFINITE);
}

/* ---- mechanisation, geodesy, high-pass ---------------------------------------- */

static void site(double r[3])
{
    const double llh[3] = { 0.9, 0.5, 100.0 };
    assert_int_equal(vpms_geo_to_ecef(llh, r), VPMS_OK);
}

static void test_mech_bad_arguments(void **state)
{
    (void)state;
    vpms_mech_config_t c0, c;
    assert_int_equal(vpms_mech_config_default(&c0), VPMS_OK);
    static vpms_mech_t m;
    double r[3], u[3] = { 0, 0, 0 }, a[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
    const double q[4] = { 1, 0, 0, 0 };
    site(r);
    assert_int_equal(vpms_mech_init(&m, &c0, r, u, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_mech_init(NULL, &c0, r, u, a), VPMS_E_NULL);
    assert_int_equal(vpms_mech_init(&m, &c0, r, NULL, a), VPMS_E_NULL);
    c = c0; c.rate_hz = 49.0; assert_int_equal(vpms_mech_init(&m, &c, r, u, a), VPMS_E_CONFIG);
    c = c0; c.rate_hz = 20000.0; assert_int_equal(vpms_mech_init(&m, &c, r, u, a), VPMS_E_CONFIG);
    c = c0; c.omega_max_rad_s = 0.0; assert_int_equal(vpms_mech_init(&m, &c, r, u, a), VPMS_E_CONFIG);
    c = c0; c.omega_max_rad_s = VPMS_MECH_OMEGA_LIMIT_RAD_S * 2; assert_int_equal(vpms_mech_init(&m, &c, r, u, a), VPMS_E_CONFIG);
    c = c0; c.accel_max_m_s2 = NAN; assert_int_equal(vpms_mech_init(&m, &c, r, u, a), VPMS_E_CONFIG);
    c = c0; c.accel_max_m_s2 = VPMS_MECH_ACCEL_LIMIT_M_S2 * 2; assert_int_equal(vpms_mech_init(&m, &c, r, u, a), VPMS_E_CONFIG);
    u[1] = NAN;
    assert_int_equal(vpms_mech_init(&m, &c0, r, u, a), VPMS_E_NONFINITE);
    u[1] = 0.0;
    const double r_core[3] = { 1.0e5, 0.0, 0.0 };
    assert_int_equal(vpms_mech_init(&m, &c0, r_core, u, a), VPMS_E_RANGE);
    a[2][2] = -1.0; /* improper */
    assert_int_equal(vpms_mech_init(&m, &c0, r, u, a), VPMS_E_RANGE);
    a[2][2] = INFINITY;
    assert_int_equal(vpms_mech_init(&m, &c0, r, u, a), VPMS_E_NONFINITE);
    a[2][2] = 1.0;
    assert_int_equal(vpms_mech_init_q(&m, &c0, r, u, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_mech_init_q(&m, &c, r, u, q), VPMS_E_CONFIG);
    const double qn[4] = { 1, NAN, 0, 0 }, q2[4] = { 1, 0.1, 0, 0 };
    assert_int_equal(vpms_mech_init_q(&m, &c0, r, u, qn), VPMS_E_NONFINITE);
    assert_int_equal(vpms_mech_init_q(&m, &c0, r, u, q2), VPMS_E_RANGE);
    /* correct before init; then bad corrections leave the state untouched */
    static vpms_mech_t fresh;
    memset(&fresh, 0, sizeof fresh);
    const double z3[3] = { 0, 0, 0 }, n3[3] = { NAN, 0, 0 }, big[3] = { 2.0, 0, 0 };
    assert_int_equal(vpms_mech_correct(&fresh, z3, z3, z3), VPMS_E_STATE);
    assert_int_equal(vpms_mech_init(&m, &c0, r, u, a), VPMS_OK);
    static vpms_mech_t keep;
    keep = m;
    assert_int_equal(vpms_mech_correct(&m, NULL, z3, z3), VPMS_E_NULL);
    assert_int_equal(vpms_mech_correct(&m, z3, z3, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_mech_correct(&m, z3, n3, z3), VPMS_E_NONFINITE);
    assert_int_equal(vpms_mech_correct(&m, z3, z3, n3), VPMS_E_NONFINITE);
    assert_int_equal(vpms_mech_correct(&m, big, z3, z3), VPMS_E_RANGE);
    assert_memory_equal(&keep, &m, sizeof m);
}

static void test_geodesy_bad_arguments(void **state)
{
    (void)state;
    double r[3], llh[3] = { 0.5, 0.2, 10.0 }, c[3][3], g[3];
    assert_int_equal(vpms_geo_to_ecef(NULL, r), VPMS_E_NULL);
    assert_int_equal(vpms_geo_to_ecef(llh, NULL), VPMS_E_NULL);
    llh[0] = 1.6; /* beyond the pole */
    assert_int_equal(vpms_geo_to_ecef(llh, r), VPMS_E_RANGE);
    llh[0] = 0.5;
    llh[2] = 1e9;
    assert_int_equal(vpms_geo_to_ecef(llh, r), VPMS_E_RANGE);
    llh[2] = 10.0;
    assert_int_equal(vpms_geo_to_ecef(llh, r), VPMS_OK);
    assert_int_equal(vpms_geo_from_ecef(r, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_geo_ned_to_ecef(NAN, 0.1, c), VPMS_E_NONFINITE);
    assert_int_equal(vpms_geo_ned_to_ecef(0.1, INFINITY, c), VPMS_E_NONFINITE);
    assert_int_equal(vpms_geo_ned_to_ecef(0.1, 0.1, NULL), VPMS_E_NULL);
    assert_true(isnan(vpms_geo_normal_gravity(NAN, 0.0)));
    assert_true(isnan(vpms_geo_normal_gravity(0.5, INFINITY)));
    assert_true(isnan(vpms_geo_normal_gravity(0.5, 2.0 * VPMS_GEO_GRAVITY_MAX_H_M)));
    assert_true(fabs(vpms_geo_normal_gravity(0.0, 0.0) - 9.7803253359) < 1e-9); /* WGS84 gamma_e */
    assert_int_equal(vpms_geo_gravity_ecef(r, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_geo_gravity_ecef(r, g), VPMS_OK);
}

static void test_hpf_bad_input(void **state)
{
    (void)state;
    vpms_hp2_t f;
    assert_int_equal(vpms_hp2_init(&f, 0.1, 1000.0), VPMS_OK);
    const vpms_hp2_t keep = f;
    double y[3];
    const double x1[3] = { 0.0, INFINITY, 0.0 }, x2[3] = { 0.0, 0.0, NAN };
    assert_int_equal(vpms_hp2_step(&f, x1, y), VPMS_E_NONFINITE);
    assert_int_equal(vpms_hp2_step(&f, x2, y), VPMS_E_NONFINITE);
    assert_memory_equal(&keep, &f, sizeof f);
}

/* ---- CAN codec: NULL arguments, classic frames with a bad shape --------------- */

static void test_cancodec_bad_arguments(void **state)
{
    (void)state;
    unsigned pdu = 99;
    int classic = -1;
    const uint8_t d3[3] = { 1, 2, 3 };
    assert_int_equal(vpms_can_lookup(0x100u, NULL, &classic), VPMS_E_NULL);
    assert_int_equal(vpms_can_lookup(0x100u, &pdu, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_can_lookup(0x101u + VPMS_CAN_CLASSIC_ID_OFFSET, &pdu, &classic), VPMS_OK);
    assert_int_equal(pdu, VPMS_CAN_PDU_IMU2);
    assert_int_equal(classic, 1);
    assert_null(vpms_can_pdu_info(VPMS_CAN_N_PDU));
    /* NULL data leaves the register as it is; real data moves it */
    assert_int_equal(vpms_can_crc16(0x1234u, NULL, 5), 0x1234u);
    assert_int_equal(vpms_can_crc8(0x5Au, NULL, 5), 0x5Au);
    assert_int_equal(vpms_can_crc16(0xFFFFu, (const uint8_t *)"123456789", 9), 0x29B1u); /* check value */
    assert_true(vpms_can_crc8(0xFFu, d3, 3) != 0xFFu);
    vpms_can_tx_init(NULL);
    vpms_can_rx_init(NULL);
    vpms_can_rx_resync(NULL);
    vpms_can_rx_totals(NULL, NULL);
    vpms_can_tx_t tx;
    vpms_can_tx_init(&tx);
    vpms_can_frame_t fr[16];
    size_t n = 0;
    vpms_can_payload_t pl;
    memset(&pl, 0, sizeof pl);
    vpms_imu_sample_t is;
    vpms_ds_sample_t ds;
    vpms_ns_sample_t ns;
    vpms_output_t out;
    memset(&is, 0, sizeof is);
    memset(&ds, 0, sizeof ds);
    memset(&ns, 0, sizeof ns);
    memset(&out, 0, sizeof out);
    assert_int_equal(vpms_can_encode(NULL, 0, &pl, 0, fr, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode(&tx, 0, NULL, 0, fr, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode(&tx, 0, &pl, 0, NULL, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode(&tx, 0, &pl, 0, fr, 16, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_imu(&tx, 0, NULL, 0, 0, fr, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_imu(&tx, 0, &is, 0, 0, fr, 16, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_ds(NULL, &ds, 0, 0, fr, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_ds(&tx, &ds, 0, 0, NULL, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_ns(&tx, NULL, 0, 0, fr, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_ns(&tx, &ns, 0, 0, fr, 16, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_output(&tx, NULL, 1, 0, fr, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_output(NULL, &out, 1, 0, fr, 16, &n), VPMS_E_NULL);
    static vpms_can_rx_t rx;
    vpms_can_rx_init(&rx);
    vpms_can_sample_t smp;
    assert_int_equal(vpms_can_rx_frame(NULL, fr, &pdu, &pl), VPMS_E_NULL);
    assert_int_equal(vpms_can_rx_frame(&rx, NULL, &pdu, &pl), VPMS_E_NULL);
    assert_int_equal(vpms_can_rx_frame(&rx, fr, NULL, &pl), VPMS_E_NULL);
    assert_int_equal(vpms_can_rx_frame(&rx, fr, &pdu, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_can_rx_sample(NULL, fr, &smp, NULL, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_can_rx_sample(&rx, NULL, &smp, NULL, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_can_rx_sample(&rx, fr, NULL, NULL, NULL), VPMS_E_NULL);
    /* a classic DS PDU: its first part as an FD frame, then with a part index beyond
     * the PDU's parts (CRC made valid), both counted as length errors */
    const vpms_can_pdu_info_t *in = vpms_can_pdu_info(VPMS_CAN_PDU_DS);
    ds.t_us = 1234;
    assert_int_equal(vpms_can_encode_ds(&tx, &ds, 0, 1, fr, 16, &n), VPMS_OK);
    assert_int_equal(n, in->parts);
    vpms_can_frame_t f = fr[0];
    f.fd = 1;
    assert_int_equal(vpms_can_rx_frame(&rx, &f, &pdu, &pl), VPMS_E_FORMAT);
    f = fr[0];
    f.data[1] = (uint8_t)((f.data[1] & 0xF0u) | 0x0Fu);
    uint8_t c = vpms_can_crc8(0xFFu, f.data + 1, 7);
    const uint8_t idb[2] = { (uint8_t)(f.id & 0xFFu), (uint8_t)(f.id >> 8) };
    f.data[0] = (uint8_t)(vpms_can_crc8(c, idb, 2) ^ 0xFFu);
    assert_int_equal(vpms_can_rx_frame(&rx, &f, &pdu, &pl), VPMS_E_FORMAT);
    uint32_t ph[VPMS_CAN_N_PH];
    memset(ph, 0xFF, sizeof ph);
    vpms_can_rx_totals(&rx, ph);
    assert_int_equal(ph[VPMS_CAN_PH_LENGTH], 2);
    assert_int_equal(ph[VPMS_CAN_PH_CRC], 0);
    assert_int_equal(ph[VPMS_CAN_PH_FRAMES], 0);
    /* the whole PDU in order still decodes, bit for bit */
    vpms_can_rx_init(&rx);
    vpms_status_t st = VPMS_E_EMPTY;
    for (size_t i = 0; i < n; ++i) {
        st = vpms_can_rx_sample(&rx, &fr[i], &smp, NULL, NULL);
    }
    assert_int_equal(st, VPMS_OK);
    assert_int_equal(smp.kind, VPMS_CAN_SAMPLE_DS);
    assert_true(smp.u.ds.t_us == 1234);
}

/* ---- error models: NULL, non-finite, wrong kind, outputs untouched --------------- */

static void test_errmodel_bad_arguments(void **state)
{
    (void)state;
    vpms_config_t c;
    vpms_config_default(&c);
    static vpms_em_model_t m2, m1, mbad;
    assert_int_equal(vpms_em_model_init(&m2, VPMS_EM_IMU2, &c.imu[1], &c.ds, &c.ns, &c.init[1]), VPMS_OK);
    assert_int_equal(vpms_em_model_init(&m1, VPMS_EM_IMU1, &c.imu[0], &c.ds, &c.ns, &c.init[0]), VPMS_OK);
    assert_int_equal(vpms_em_model_init(NULL, VPMS_EM_IMU2, &c.imu[1], &c.ds, &c.ns, &c.init[1]), VPMS_E_NULL);
    assert_int_equal(vpms_em_model_init(&mbad, VPMS_EM_IMU2, &c.imu[1], &c.ds, NULL, &c.init[1]), VPMS_E_NULL);
    assert_int_equal(vpms_em_model_init(&mbad, VPMS_EM_IMU2, &c.imu[1], &c.ds, &c.ns, NULL), VPMS_E_NULL);
    c.imu[1].gyro_markov_tau_s = INFINITY;
    assert_int_not_equal(vpms_em_model_init(&mbad, VPMS_EM_IMU2, &c.imu[1], &c.ds, &c.ns, &c.init[1]), VPMS_OK);
    vpms_config_default(&c);
    memset(&mbad, 0, sizeof mbad);
    mbad.kind = VPMS_EM_IMU2; /* sizes of neither filter: not initialised */
    /* permutation: out of range */
    assert_int_equal(vpms_em_internal_index(VPMS_EM_IMU2, -1), -1);
    assert_int_equal(vpms_em_internal_index(VPMS_EM_IMU2, VPMS_X2_N), -1);
    assert_int_equal(vpms_em_internal_index((vpms_em_kind_t)7, 0), -1);
    assert_int_equal(vpms_em_paper_index(VPMS_EM_IMU1, VPMS_X1_N), -1);
    assert_int_equal(vpms_em_paper_index(VPMS_EM_IMU1, -3), -1);
    assert_int_equal(vpms_em_paper_index((vpms_em_kind_t)7, 0), -1);
    for (int k = 0; k < VPMS_X1_N; ++k) {
        assert_int_equal(vpms_em_paper_index(VPMS_EM_IMU1, vpms_em_internal_index(VPMS_EM_IMU1, k)), k);
    }
    /* accumulator */
    vpms_em_accum_t acc;
    vpms_em_accum_reset(&acc);
    vpms_em_accum_reset(NULL);
    double a[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } }, w[3] = { 0, 0, 0 }, f[3] = { 0, 9.8, 0 };
    double r[3] = { 6.4e6, 0, 0 };
    assert_int_equal(vpms_em_accum_add(NULL, a, w, f, r), VPMS_E_NULL);
    assert_int_equal(vpms_em_accum_add(&acc, a, w, f, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_accum_add(&acc, NULL, w, f, r), VPMS_E_NULL);
    a[1][2] = NAN;
    assert_int_equal(vpms_em_accum_add(&acc, a, w, f, r), VPMS_E_NONFINITE);
    a[1][2] = 0.0;
    r[2] = INFINITY;
    assert_int_equal(vpms_em_accum_add(&acc, a, w, f, r), VPMS_E_NONFINITE);
    r[2] = 0.0;
    vpms_em_lin_t lin;
    assert_int_equal(vpms_em_accum_mean(NULL, &lin), VPMS_E_NULL);
    assert_int_equal(vpms_em_accum_mean(&acc, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_accum_add(&acc, a, w, f, r), VPMS_OK);
    assert_int_equal(vpms_em_accum_mean(&acc, &lin), VPMS_OK);
    assert_true(lin.f_ecef_mps2[1] == 9.8);
    /* continuous model */
    static double F[VPMS_EM_N_MAX][VPMS_EM_N_MAX], G[VPMS_EM_N_MAX][VPMS_EM_Q_MAX];
    assert_int_equal(vpms_em_continuous(NULL, &lin, F, G), VPMS_E_NULL);
    assert_int_equal(vpms_em_continuous(&m2, &lin, F, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_continuous(&mbad, &lin, F, G), VPMS_E_CONFIG);
    vpms_em_lin_t lbad = lin;
    lbad.r_ecef_m[0] = 10.0; /* inside the Earth */
    assert_int_equal(vpms_em_continuous(&m2, &lbad, F, G), VPMS_E_RANGE);
    lbad = lin;
    lbad.a_body_to_ecef[2][1] = NAN;
    assert_int_equal(vpms_em_continuous(&m2, &lbad, F, G), VPMS_E_NONFINITE);
    /* UD model view */
    static vpms_em_disc_t d;
    vpms_ud_model_t um;
    memset(&d, 0, sizeof d);
    assert_int_equal(vpms_em_ud_model(NULL, &um), VPMS_E_NULL);
    assert_int_equal(vpms_em_ud_model(&d, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_ud_model(&d, &um), VPMS_E_CONFIG); /* sizes of no filter */
    d.n = VPMS_X1_N;
    d.nm = VPMS_EM1_NM;
    d.nb = VPMS_EM2_NB;
    assert_int_equal(vpms_em_ud_model(&d, &um), VPMS_E_CONFIG);
    /* estimates and corrections */
    vpms_em_estimates_t e2, e1, ebad;
    assert_int_equal(vpms_em_estimates_init(NULL, &m2), VPMS_E_NULL);
    assert_int_equal(vpms_em_estimates_init(&ebad, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_estimates_init(&ebad, &mbad), VPMS_E_CONFIG);
    assert_int_equal(vpms_em_estimates_init(&e2, &m2), VPMS_OK);
    assert_int_equal(vpms_em_estimates_init(&e1, &m1), VPMS_OK);
    double wo[3] = { 7, 7, 7 }, fo[3] = { 7, 7, 7 }, wn[3] = { 0, NAN, 0 };
    assert_int_equal(vpms_em_correct_imu(NULL, w, f, wo, fo), VPMS_E_NULL);
    assert_int_equal(vpms_em_correct_imu(&e2, w, f, wo, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_correct_imu(&e2, wn, f, wo, fo), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_correct_imu(&e2, w, wn, wo, fo), VPMS_E_NONFINITE);
    assert_true(wo[1] == 7.0 && fo[1] == 7.0); /* untouched */
    assert_int_equal(vpms_em_correct_ds(NULL, w, wo), VPMS_E_NULL);
    assert_int_equal(vpms_em_correct_ds(&e2, w, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_correct_lever(NULL, w, wo), VPMS_E_NULL);
    assert_int_equal(vpms_em_correct_lever(&e1, NULL, wo), VPMS_E_NULL);
    double dx[VPMS_EM_N_MAX];
    memset(dx, 0, sizeof dx);
    assert_int_equal(vpms_em_apply_correction(NULL, dx), VPMS_E_NULL);
    assert_int_equal(vpms_em_apply_correction(&e2, NULL), VPMS_E_NULL);
    ebad = e2;
    ebad.kind = (vpms_em_kind_t)5;
    assert_int_equal(vpms_em_apply_correction(&ebad, dx), VPMS_E_CONFIG);
    /* innovations */
    double z[3] = { 9, 9, 9 }, rk[3] = { 0, 0, 8.5 }, r1[3] = { 0, 0, 1.1 }, rn[3] = { 6.4e6, 0, 0 };
    double rbad[3] = { 6.4e6, NAN, 0 };
    assert_int_equal(vpms_em_innovation_imu2(NULL, r, rn, a, rk, r1, z, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu2(&e2, r, rn, a, rk, NULL, z, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu2(&e2, r, rn, a, rk, r1, NULL, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu2(&e1, r, rn, a, rk, r1, z, NULL), VPMS_E_STATE);
    assert_int_equal(vpms_em_innovation_imu2(&e2, rbad, rn, a, rk, r1, z, NULL), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_innovation_imu2(&e2, r, rn, a, rk, rbad, z, NULL), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_innovation_imu1(NULL, r, rn, a, r1, z), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu1(&e1, r, rn, NULL, r1, z), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu1(&e2, r, rn, a, r1, z), VPMS_E_STATE);
    assert_int_equal(vpms_em_innovation_imu1(&e1, r, rbad, a, r1, z), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_innovation_imu1(&e1, r, rn, a, rbad, z), VPMS_E_NONFINITE);
    assert_true(z[0] == 9.0 && z[2] == 9.0);
    /* measurement matrix */
    static double h[3][VPMS_EM_N_MAX];
    double l1[3][3];
    assert_int_equal(vpms_em_measurement(NULL, a, rk, h, l1), VPMS_E_NULL);
    assert_int_equal(vpms_em_measurement(&m2, a, rk, h, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_measurement(&m2, NULL, rk, h, l1), VPMS_E_NULL);
    a[0][0] = INFINITY;
    assert_int_equal(vpms_em_measurement(&m2, a, rk, h, l1), VPMS_E_NONFINITE);
    a[0][0] = 1.0;
    assert_int_equal(vpms_em_measurement(&m2, a, rbad, h, l1), VPMS_E_NONFINITE);
}

/* Each pointer argument NULL in turn, each input non-finite in turn, each size
 * of a model or a discretisation off by itself: the matching status, and the
 * outputs left as they were. */
static void test_errmodel_each_argument(void **state)
{
    (void)state;
    vpms_config_t c;
    vpms_config_default(&c);
    static vpms_em_model_t m2, m1, mb;
    assert_int_equal(vpms_em_model_init(&m2, VPMS_EM_IMU2, &c.imu[1], &c.ds, &c.ns, &c.init[1]), VPMS_OK);
    assert_int_equal(vpms_em_model_init(&m1, VPMS_EM_IMU1, &c.imu[0], &c.ds, &c.ns, &c.init[0]), VPMS_OK);
    assert_int_equal(vpms_em_model_init(&mb, VPMS_EM_IMU2, NULL, &c.ds, &c.ns, &c.init[1]), VPMS_E_NULL);
    /* a linearisation point from one accumulated step */
    vpms_em_accum_t acc;
    vpms_em_accum_reset(&acc);
    double a[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } }, w[3] = { 0, 0, 0 }, f[3] = { 0, 9.8, 0 };
    double r[3] = { 6.4e6, 0, 0 };
    const double nan3[3] = { 0, NAN, 0 };
    assert_int_equal(vpms_em_accum_add(&acc, a, NULL, f, r), VPMS_E_NULL);
    assert_int_equal(vpms_em_accum_add(&acc, a, w, NULL, r), VPMS_E_NULL);
    assert_int_equal(vpms_em_accum_add(&acc, a, nan3, f, r), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_accum_add(&acc, a, w, nan3, r), VPMS_E_NONFINITE);
    assert_int_equal(acc.count, 0);
    assert_int_equal(vpms_em_accum_add(&acc, a, w, f, r), VPMS_OK);
    vpms_em_lin_t lin, lb;
    assert_int_equal(vpms_em_accum_mean(&acc, &lin), VPMS_OK);
    static double F[VPMS_EM_N_MAX][VPMS_EM_N_MAX], G[VPMS_EM_N_MAX][VPMS_EM_Q_MAX];
    F[0][0] = 42.0;
    assert_int_equal(vpms_em_continuous(&m2, NULL, F, G), VPMS_E_NULL);
    assert_int_equal(vpms_em_continuous(&m2, &lin, NULL, G), VPMS_E_NULL);
    lb = lin; lb.f_ecef_mps2[2] = INFINITY;
    assert_int_equal(vpms_em_continuous(&m2, &lb, F, G), VPMS_E_NONFINITE);
    lb = lin; lb.r_ecef_m[1] = NAN;
    assert_int_equal(vpms_em_continuous(&m2, &lb, F, G), VPMS_E_NONFINITE);
    lb = lin; lb.a_w[2][1][0] = NAN;
    assert_int_equal(vpms_em_continuous(&m2, &lb, F, G), VPMS_E_NONFINITE);
    lb = lin; lb.a_f[0][2][2] = -INFINITY;
    assert_int_equal(vpms_em_continuous(&m2, &lb, F, G), VPMS_E_NONFINITE);
    lb = lin; lb.r_ecef_m[0] = 1.0e9; /* beyond the gravity model */
    assert_int_equal(vpms_em_continuous(&m2, &lb, F, G), VPMS_E_RANGE);
    /* a model whose sizes are not its kind's, one size at a time */
    static vpms_em_model_t mx;
    mx = m2; mx.nm = m2.nm + 1; assert_int_equal(vpms_em_continuous(&mx, &lin, F, G), VPMS_E_CONFIG);
    mx = m2; mx.nb = m2.nb + 1; assert_int_equal(vpms_em_continuous(&mx, &lin, F, G), VPMS_E_CONFIG);
    mx = m2; mx.q = m2.q + 1; assert_int_equal(vpms_em_continuous(&mx, &lin, F, G), VPMS_E_CONFIG);
    mx = m1; mx.n = m1.n + 1; assert_int_equal(vpms_em_continuous(&mx, &lin, F, G), VPMS_E_CONFIG);
    mx = m1; mx.nm = m1.nm + 1; assert_int_equal(vpms_em_continuous(&mx, &lin, F, G), VPMS_E_CONFIG);
    mx = m1; mx.nb = m1.nb + 1; assert_int_equal(vpms_em_continuous(&mx, &lin, F, G), VPMS_E_CONFIG);
    mx = m1; mx.q = m1.q + 1; assert_int_equal(vpms_em_continuous(&mx, &lin, F, G), VPMS_E_CONFIG);
    assert_true(F[0][0] == 42.0);
    assert_int_equal(vpms_em_continuous(&m1, &lin, F, G), VPMS_OK);
    /* the UD view of a discretisation: sizes of neither filter */
    static vpms_em_disc_t d;
    vpms_ud_model_t um;
    memset(&d, 0, sizeof d);
    d.n = VPMS_X2_N; d.nm = VPMS_EM2_NM; d.nb = VPMS_EM2_NB + 1;
    assert_int_equal(vpms_em_ud_model(&d, &um), VPMS_E_CONFIG);
    d.n = VPMS_X2_N; d.nm = VPMS_EM2_NM + 1; d.nb = VPMS_EM2_NB;
    assert_int_equal(vpms_em_ud_model(&d, &um), VPMS_E_CONFIG);
    d.n = VPMS_X1_N; d.nm = VPMS_EM1_NM + 1; d.nb = VPMS_EM1_NB;
    assert_int_equal(vpms_em_ud_model(&d, &um), VPMS_E_CONFIG);
    d.n = VPMS_X1_N; d.nm = VPMS_EM1_NM; d.nb = VPMS_EM1_NB;
    assert_int_equal(vpms_em_ud_model(&d, &um), VPMS_OK);
    assert_int_equal(um.nm, VPMS_EM1_NM);
    assert_int_equal(um.nb, VPMS_EM1_NB);
    /* corrections */
    vpms_em_estimates_t e2, e1;
    assert_int_equal(vpms_em_estimates_init(&e2, &m2), VPMS_OK);
    assert_int_equal(vpms_em_estimates_init(&e1, &m1), VPMS_OK);
    double wo[3] = { 7, 7, 7 }, fo[3] = { 7, 7, 7 };
    assert_int_equal(vpms_em_correct_imu(&e2, NULL, f, wo, fo), VPMS_E_NULL);
    assert_int_equal(vpms_em_correct_imu(&e2, w, NULL, wo, fo), VPMS_E_NULL);
    assert_int_equal(vpms_em_correct_imu(&e2, w, f, NULL, fo), VPMS_E_NULL);
    assert_int_equal(vpms_em_correct_ds(&e2, NULL, wo), VPMS_E_NULL);
    assert_int_equal(vpms_em_correct_ds(&e2, nan3, wo), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_correct_lever(&e1, f, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_correct_lever(&e1, nan3, wo), VPMS_E_NONFINITE);
    assert_true(wo[0] == 7.0 && wo[1] == 7.0 && wo[2] == 7.0 && fo[1] == 7.0);
    /* innovations: each pointer, then each input non-finite */
    double z[3] = { 9, 9, 9 }, rk[3] = { 0, 0, 8.5 }, r1[3] = { 0, 0, 1.1 }, rn[3] = { 6.4e6, 0, 0 };
    double an[3][3] = { { 1, 0, 0 }, { 0, NAN, 0 }, { 0, 0, 1 } };
    assert_int_equal(vpms_em_innovation_imu2(&e2, NULL, rn, a, rk, r1, z, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu2(&e2, r, NULL, a, rk, r1, z, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu2(&e2, r, rn, NULL, rk, r1, z, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu2(&e2, r, rn, a, NULL, r1, z, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu2(&e2, r, nan3, a, rk, r1, z, NULL), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_innovation_imu2(&e2, r, rn, an, rk, r1, z, NULL), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_innovation_imu2(&e2, r, rn, a, nan3, r1, z, NULL), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_innovation_imu1(&e1, NULL, rn, a, r1, z), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu1(&e1, r, NULL, a, r1, z), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu1(&e1, r, rn, a, NULL, z), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu1(&e1, r, rn, a, r1, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_em_innovation_imu1(&e1, nan3, rn, a, r1, z), VPMS_E_NONFINITE);
    assert_int_equal(vpms_em_innovation_imu1(&e1, r, rn, an, r1, z), VPMS_E_NONFINITE);
    assert_true(z[0] == 9.0 && z[1] == 9.0 && z[2] == 9.0);
    /* the same inputs, finite: z = R_M1 - (R_N + A_NS (R_K1 - is_sys)), is_sys = 0 */
    assert_int_equal(vpms_em_innovation_imu1(&e1, r, rn, a, r1, z), VPMS_OK);
    assert_true(z[0] == 0.0 && z[1] == 0.0 && fabs(z[2] + 1.1) < 1e-15);
    double l1[3][3];
    assert_int_equal(vpms_em_measurement(&m2, a, rk, NULL, l1), VPMS_E_NULL);
}

/* ---- the remaining argument checks, one argument at a time ------------------- */

static void test_mech_each_argument(void **state)
{
    (void)state;
    vpms_mech_config_t c0;
    assert_int_equal(vpms_mech_config_default(&c0), VPMS_OK);
    static vpms_mech_t m, keep;
    double r[3], u[3] = { 0, 0, 0 }, a[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
    site(r);
    assert_int_equal(vpms_mech_init(&m, NULL, r, u, a), VPMS_E_NULL);
    assert_int_equal(vpms_mech_init(&m, &c0, NULL, u, a), VPMS_E_NULL);
    assert_int_equal(vpms_mech_init(&m, &c0, r, u, a), VPMS_OK);
    const double w0[3] = { 0, 0, 0 }, f0[3] = { 0, 0, 0 }, z3[3] = { 0, 0, 0 };
    assert_int_equal(vpms_mech_step(&m, w0, f0), VPMS_OK);
    assert_int_equal(vpms_mech_step(&m, w0, f0), VPMS_OK);
    keep = m;
    assert_int_equal(vpms_mech_correct(NULL, z3, z3, z3), VPMS_E_NULL);
    assert_int_equal(vpms_mech_correct(&m, z3, NULL, z3), VPMS_E_NULL);
    /* a correction that moves R out of the gravity model's domain */
    const double far[3] = { -2.0e8, 0, 0 };
    assert_int_equal(vpms_mech_correct(&m, z3, z3, far), VPMS_E_RANGE);
    assert_memory_equal(&keep, &m, sizeof m);
    /* the tick counter about to overflow: refused, untouched */
    m.tick = UINT64_MAX;
    keep = m;
    assert_int_equal(vpms_mech_step(&m, w0, f0), VPMS_E_STATE);
    assert_memory_equal(&keep, &m, sizeof m);
    /* leaving the gravity model's domain within one step: 1 m below its
     * height limit over the equator, 1e4 m/s up (tens of m beyond it a step later) */
    double r_edge[3] = { 6378137.0 + VPMS_GEO_GRAVITY_MAX_H_M - 1.0, 0, 0 }, u_out[3] = { 1.0e4, 0, 0 };
    assert_int_equal(vpms_mech_init(&m, &c0, r_edge, u_out, a), VPMS_OK);
    assert_int_equal(vpms_mech_step(&m, w0, f0), VPMS_OK); /* the first sample primes only */
    keep = m;
    assert_int_equal(vpms_mech_step(&m, w0, f0), VPMS_E_RANGE);
    assert_memory_equal(&keep, &m, sizeof m);
}

static void test_hpf_first_component(void **state)
{
    (void)state;
    vpms_hp2_t f;
    assert_int_equal(vpms_hp2_init(&f, 0.1, 1000.0), VPMS_OK);
    const vpms_hp2_t keep = f;
    double y[3] = { 5, 5, 5 };
    const double x0[3] = { NAN, 0.0, 0.0 };
    assert_int_equal(vpms_hp2_step(&f, x0, y), VPMS_E_NONFINITE);
    assert_memory_equal(&keep, &f, sizeof f);
    assert_true(y[0] == 5.0 && y[1] == 5.0 && y[2] == 5.0);
}

/* UD: the structured model's sizes and blocks one at a time, the remaining
 * NULL arguments, and degenerate but legal factors (a zero variance). */
static void test_ud_model_checks(void **state)
{
    (void)state;
    vpms_ud_t f;
    ud_make(&f); /* n = 4 */
    double saved[VPMS_UD_PACKED_LEN(UN)];
    memcpy(saved, g_store, sizeof saved);
    double aa[4] = { 1, 0, 0, 1 }, ga[2] = { 1, 1 }, q1[1] = { 1e-3 };
    double mp[1] = { 0.9 }, mg[1] = { 1.0 }, mq[1] = { 1e-2 };
    const vpms_ud_model_t m0 = { 2, 1, 1, 1, 0, 0, aa, NULL, NULL, ga, q1, mp, mg, mq };
    vpms_ud_model_t m;
    const size_t wl = 512;
    assert_int_equal(vpms_ud_time_update(&f, &m0, g_work, wl), VPMS_OK);
    memcpy(g_store, saved, sizeof saved);
    m = m0; m.nx = 0; m.nm = 2;   assert_int_equal(vpms_ud_time_update(&f, &m, g_work, wl), VPMS_E_SIZE);
    m = m0; m.nx = 5;             assert_int_equal(vpms_ud_time_update(&f, &m, g_work, wl), VPMS_E_SIZE);
    m = m0; m.nm = 5;             assert_int_equal(vpms_ud_time_update(&f, &m, g_work, wl), VPMS_E_SIZE);
    m = m0; m.nb = 5;             assert_int_equal(vpms_ud_time_update(&f, &m, g_work, wl), VPMS_E_SIZE);
    m = m0; m.nb = 2;             assert_int_equal(vpms_ud_time_update(&f, &m, g_work, wl), VPMS_E_SIZE);
    m = m0; m.nmc = 2;            assert_int_equal(vpms_ud_time_update(&f, &m, g_work, wl), VPMS_E_SIZE);
    m = m0; m.nbc = 2;            assert_int_equal(vpms_ud_time_update(&f, &m, g_work, wl), VPMS_E_SIZE);
    m = m0; m.q = VPMS_UD_MAX_Q + 1; assert_int_equal(vpms_ud_time_update(&f, &m, g_work, 100000), VPMS_E_SIZE);
    m = m0;                       assert_int_equal(vpms_ud_time_update(&f, &m, g_work, 1), VPMS_E_SIZE);
    m = m0; m.q1 = NULL;          assert_int_equal(vpms_ud_time_update(&f, &m, g_work, wl), VPMS_E_NULL);
    m = m0; m.markov_q1 = NULL;   assert_int_equal(vpms_ud_time_update(&f, &m, g_work, wl), VPMS_E_NULL);
    m = m0; m.phi_aa = NULL;      assert_int_equal(vpms_ud_time_update(&f, &m, g_work, wl), VPMS_E_NULL);
    assert_int_equal(vpms_ud_time_update(&f, NULL, g_work, wl), VPMS_E_NULL);
    assert_int_equal(vpms_ud_time_update(&f, &m0, NULL, wl), VPMS_E_NULL);
    assert_memory_equal(saved, g_store, sizeof saved);
    /* zero variances, zero noise: P stays exactly what it was, no division by 0
     * (a state with D = 0 keeps U = 0 in its column) */
    const double pz[UN] = { 0.0, 2.0, 0.0, 4.0 };
    assert_int_equal(vpms_ud_set_diag(&f, pz), VPMS_OK);
    double q0[1] = { 0.0 }, mq0[1] = { 0.0 };
    m = m0; m.q1 = q0; m.markov_q1 = mq0; mp[0] = 1.0;
    assert_int_equal(vpms_ud_time_update(&f, &m, g_work, wl), VPMS_OK);
    double d[UN];
    assert_int_equal(vpms_ud_cov_diag(&f, d), VPMS_OK);
    assert_true(d[0] == 0.0 && d[1] == 2.0 && d[2] == 0.0 && d[3] == 4.0);
    const double pneg[UN] = { 1.0, -1.0, 1.0, 1.0 };
    memcpy(saved, g_store, sizeof saved);
    assert_int_equal(vpms_ud_set_diag(&f, pneg), VPMS_E_RANGE);
    assert_memory_equal(saved, g_store, sizeof saved);
    /* a full P with a zero pivot factorises: U column 0 where D is 0 */
    double p[UN * UN] = { 2, 0, 1, 0,  0, 0, 0, 0,  1, 0, 3, 0,  0, 0, 0, 0 };
    assert_int_equal(vpms_ud_set_cov(&f, p, g_work, 64), VPMS_OK);
    double pc[UN * UN];
    assert_int_equal(vpms_ud_cov(&f, pc), VPMS_OK);
    for (int i = 0; i < UN * UN; ++i) {
        assert_true(fabs(pc[i] - p[i]) < 1e-15);
    }
    ud_make(&f);
    memcpy(saved, g_store, sizeof saved);
    /* measurement calls on no filter; the remaining NULL arguments */
    const double h[UN] = { 1.0, 0.0, 0.0, 0.0 }, r2[2] = { 1.0, 1.0 }, z2[2] = { 0.1, 0.2 };
    double k[UN], alpha = 0.0, dx[UN] = { 0, 0, 0, 0 }, hh[2 * UN];
    memcpy(hh, h, sizeof h);
    memcpy(hh + UN, h, sizeof h);
    vpms_ud_scalar_t res;
    assert_int_not_equal(vpms_ud_innov_var(NULL, h, 1.0, &alpha, g_work, 64), VPMS_OK);
    assert_int_not_equal(vpms_ud_update_scalar(NULL, h, 1.0, 0.5, k, &res, g_work, 64), VPMS_OK);
    assert_int_equal(vpms_ud_update_seq(&f, 1, hh, NULL, z2, dx, NULL, g_work, 64), VPMS_E_NULL);
    assert_int_equal(vpms_ud_update_seq(&f, 1, hh, r2, NULL, dx, NULL, g_work, 64), VPMS_E_NULL);
    assert_int_equal(vpms_ud_update_seq(&f, 1, hh, r2, z2, dx, NULL, NULL, 64), VPMS_E_NULL);
    double dxn[UN] = { 0, INFINITY, 0, 0 };
    assert_int_equal(vpms_ud_update_seq(&f, 1, hh, r2, z2, dxn, NULL, g_work, 64), VPMS_E_NONFINITE);
    assert_memory_equal(saved, g_store, sizeof saved);
    /* without a NIS sum: the same update as with one */
    assert_int_equal(vpms_ud_update_seq(&f, 2, hh, r2, z2, dx, NULL, g_work, 64), VPMS_OK);
    /* two unit-variance measurements of x0 (P0 = 1): K1 = 1/2 then 1/3, dx = 0.05 + (0.2 - 0.05)/3 */
    assert_true(fabs(dx[0] - (0.05 + 0.15 / 3.0)) < 1e-15);
    double rc[4] = { 1.0, 0.0, 0.0, 1.0 }, zz[2] = { 1.0, 2.0 }, ro[2];
    assert_int_equal(vpms_ud_decorrelate(2, UN, rc, NULL, zz, ro), VPMS_E_NULL);
    assert_int_equal(vpms_ud_decorrelate(2, UN, rc, hh, NULL, ro), VPMS_E_NULL);
}

static void test_cancodec_each_argument(void **state)
{
    (void)state;
    vpms_can_tx_t tx;
    vpms_can_tx_init(&tx);
    vpms_can_frame_t fr[16];
    size_t n = 0;
    vpms_imu_sample_t is;
    vpms_ds_sample_t ds;
    vpms_ns_sample_t ns;
    vpms_output_t out;
    memset(&is, 0, sizeof is);
    memset(&ds, 0, sizeof ds);
    memset(&ns, 0, sizeof ns);
    memset(&out, 0, sizeof out);
    assert_int_equal(vpms_can_encode_imu(NULL, 0, &is, 0, 0, fr, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_imu(&tx, 0, &is, 0, 0, NULL, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_ds(&tx, NULL, 0, 0, fr, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_ds(&tx, &ds, 0, 0, fr, 16, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_ns(NULL, &ns, 0, 0, fr, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_ns(&tx, &ns, 0, 0, NULL, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_output(&tx, &out, 1, 0, NULL, 16, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_output(&tx, &out, 1, 0, fr, 16, NULL), VPMS_E_NULL);
    uint32_t ph[VPMS_CAN_N_PH] = { 7 };
    static vpms_can_rx_t rx;
    vpms_can_rx_init(&rx);
    vpms_can_rx_totals(&rx, NULL); /* tolerated */
    /* an output PDU through the sample receiver: decoded, reported, not a sample */
    out.t_us = 4321;
    out.disp_body1_m[1] = 0.25;
    assert_int_equal(vpms_can_encode_output(&tx, &out, 0, 0, fr, 16, &n), VPMS_OK);
    assert_true(n >= 1);
    unsigned pdu = 99;
    vpms_can_payload_t pl;
    vpms_can_sample_t smp;
    memset(&pl, 0, sizeof pl);
    vpms_status_t st = VPMS_OK;
    for (size_t i = 0; i < n; ++i) {
        st = vpms_can_rx_sample(&rx, &fr[i], &smp, &pdu, &pl);
        if (pdu == VPMS_CAN_PDU_OUT_DV) {
            break;
        }
    }
    assert_int_equal(st, VPMS_E_EMPTY);
    assert_int_equal(pdu, VPMS_CAN_PDU_OUT_DV);
    assert_true(pl.t_us == 4321);
    vpms_can_rx_totals(&rx, ph);
    assert_int_equal(ph[VPMS_CAN_PH_CRC], 0);
    assert_true(ph[VPMS_CAN_PH_FRAMES] >= 1);
}

/* ---- the system layer: misuse, push checks, the HAL poll, a stopped filter ---- */
/* White-box where a fault cannot be produced through the API (a covariance
 * gone bad, as a memory upset or a numerical failure would leave it): the test
 * writes the private state (src/sys.h) and checks what the API then reports. */

static sim_scenario_t g_sc;
static vpms_config_t g_cfg;
static vpms_t g_sys, g_keep;

/* The paper scenario's samples of tick k pushed (IMU every tick, DS every 10th,
 * NS every 100th), then one step. */
static vpms_status_t sys_tick_k(vpms_t *s, int k, vpms_output_t *out)
{
    const int64_t t = (int64_t)k * 1000;
    vpms_imu_sample_t a, b;
    assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU1, t, &a), VPMS_OK);
    assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU2, t, &b), VPMS_OK);
    if (g_cfg.use_imu1) {
        assert_int_equal(vpms_push_imu(s, VPMS_IMU1, &a), VPMS_OK);
    }
    assert_int_equal(vpms_push_imu(s, VPMS_IMU2, &b), VPMS_OK);
    if (k % 10 == 0) {
        vpms_ds_sample_t d;
        assert_int_equal(sim_ds_sample(&g_sc, t, &d), VPMS_OK);
        assert_int_equal(vpms_push_ds(s, &d), VPMS_OK);
    }
    if (k % 100 == 0) {
        vpms_ns_sample_t n;
        assert_int_equal(sim_ns_sample(&g_sc, t, &n), VPMS_OK);
        assert_int_equal(vpms_push_ns(s, &n), VPMS_OK);
    }
    return vpms_step(s, out);
}

static void sys_start(int use_imu1, int carry)
{
    assert_int_equal(sim_scenario_setup(&g_sc, &sim_preset_paper, 3u, 0.1, VPMS_CLOSED_LOOP, &g_cfg,
                                        &g_sys), VPMS_OK);
    g_cfg.use_imu1 = use_imu1;
    g_cfg.ns.attitude_carry = carry;
    assert_int_equal(vpms_init(&g_sys, &g_cfg, &g_sc.nav_init[0], &g_sc.nav_init[1]), VPMS_OK);
}

static void assert_out_finite(const vpms_output_t *o)
{
    for (int i = 0; i < 3; ++i) {
        assert_true(isfinite(o->disp_body1_m[i]) && isfinite(o->vel_body1_mps[i]));
        assert_true(isfinite(o->disp_sigma_m[i]) && o->disp_sigma_m[i] >= 0.0);
    }
}

/* The private state equal but for the sensor health counters. */
static void assert_untouched_but_health(const vpms_t *now, const vpms_t *before)
{
    static vpms_t tmp;
    tmp = *now;
    memcpy(sys_priv(&tmp)->health, sys_cpriv(before)->health, sizeof sys_cpriv(before)->health);
    assert_memory_equal(&tmp, before, sizeof tmp);
}

static void test_sys_misuse(void **state)
{
    (void)state;
    static vpms_t blank;
    memset(&blank, 0, sizeof blank);
    vpms_output_t out;
    vpms_imu_sample_t is;
    vpms_ds_sample_t ds;
    vpms_ns_sample_t ns;
    memset(&is, 0, sizeof is);
    memset(&ds, 0, sizeof ds);
    memset(&ns, 0, sizeof ns);
    const vpms_hal_t hal = { NULL, NULL, NULL, NULL, NULL, NULL };
    /* not initialised */
    assert_int_equal(vpms_push_imu(&blank, VPMS_IMU2, &is), VPMS_E_STATE);
    assert_int_equal(vpms_push_ds(&blank, &ds), VPMS_E_STATE);
    assert_int_equal(vpms_push_ns(&blank, &ns), VPMS_E_STATE);
    assert_int_equal(vpms_step(&blank, &out), VPMS_E_STATE);
    assert_int_equal(vpms_tick(&blank, &out), VPMS_E_STATE);
    assert_int_equal(vpms_epoch(&blank), VPMS_E_STATE);
    assert_int_equal(vpms_run_tick(&blank, &hal, &out), VPMS_E_STATE);
    assert_true(vpms_next_tick_us(&blank) == 0 && vpms_next_tick_us(NULL) == 0);
    /* NULL */
    assert_int_equal(vpms_push_imu(NULL, VPMS_IMU2, &is), VPMS_E_NULL);
    assert_int_equal(vpms_push_ds(&blank, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_push_ns(NULL, &ns), VPMS_E_NULL);
    assert_int_equal(vpms_push_ns(&blank, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_step(NULL, &out), VPMS_E_NULL);
    assert_int_equal(vpms_push_ds(NULL, &ds), VPMS_E_NULL);
    assert_int_equal(vpms_tick(NULL, &out), VPMS_E_NULL);
    assert_int_equal(vpms_epoch(NULL), VPMS_E_NULL);
    assert_int_equal(vpms_run_tick(NULL, &hal, &out), VPMS_E_NULL);
    assert_int_equal(vpms_run_tick_split(&blank, NULL, &out), VPMS_E_NULL);
    for (size_t i = 0; i < sizeof blank; ++i) {
        assert_int_equal(((const unsigned char *)&blank)[i], 0);
    }
    /* vpms_init: each argument; a refusal leaves a running system as it was */
    sys_start(1, 2);
    for (int k = 0; k < 30; ++k) {
        assert_int_equal(sys_tick_k(&g_sys, k, &out), VPMS_OK);
    }
    g_keep = g_sys;
    vpms_nav_init_t in1 = g_sc.nav_init[0], in2 = g_sc.nav_init[1];
    assert_int_equal(vpms_init(NULL, &g_cfg, &in1, &in2), VPMS_E_NULL);
    assert_int_equal(vpms_init(&g_sys, NULL, &in1, &in2), VPMS_E_NULL);
    assert_int_equal(vpms_init(&g_sys, &g_cfg, &in1, NULL), VPMS_E_NULL);
    assert_int_equal(vpms_init(&g_sys, &g_cfg, NULL, &in2), VPMS_E_NULL);
    in1.u_ecef_mps[1] = NAN;
    assert_int_equal(vpms_init(&g_sys, &g_cfg, &in1, &in2), VPMS_E_NONFINITE);
    in1 = g_sc.nav_init[0];
    in1.a_body_to_ecef[0][0] = -in1.a_body_to_ecef[0][0]; /* not a rotation */
    assert_int_equal(vpms_init(&g_sys, &g_cfg, &in1, &in2), VPMS_E_RANGE);
    in1 = g_sc.nav_init[0];
    in1.r_ecef_m[2] = 2.0 * VPMS_GEO_MAX_RADIUS_M;
    assert_int_equal(vpms_init(&g_sys, &g_cfg, &in1, &in2), VPMS_E_RANGE);
    assert_memory_equal(&g_sys, &g_keep, sizeof g_sys);
    /* without IMU1 its initial state is not needed */
    vpms_config_t c1 = g_cfg;
    c1.use_imu1 = 0;
    static vpms_t s0;
    assert_int_equal(vpms_init(&s0, &c1, NULL, &in2), VPMS_OK);
    assert_int_equal(vpms_push_imu(&s0, VPMS_IMU1, &is), VPMS_E_STATE);
}

static void test_sys_push_checks(void **state)
{
    (void)state;
    sys_start(1, 2);
    vpms_output_t out;
    for (int k = 0; k < 101; ++k) {
        assert_int_equal(sys_tick_k(&g_sys, k, &out), VPMS_OK);
    }
    const vpms_sensor_health_t h0 = out.health[VPMS_SENSOR_NS];
    vpms_ns_sample_t n0, n;
    assert_int_equal(sim_ns_sample(&g_sc, 101000, &n0), VPMS_OK);
    g_keep = g_sys;
    n = n0; n.u_ecef_mps[2] = INFINITY;        assert_int_equal(vpms_push_ns(&g_sys, &n), VPMS_E_NONFINITE);
    n = n0; n.a_ns_to_ecef[2][1] = NAN;        assert_int_equal(vpms_push_ns(&g_sys, &n), VPMS_E_NONFINITE);
    n = n0; vpms_v3_scale(n0.r_ecef_m, 20.0, n.r_ecef_m); /* beyond the gravity model */
    assert_int_equal(vpms_push_ns(&g_sys, &n), VPMS_E_RANGE);
    n = n0; vpms_v3_scale(n0.r_ecef_m, 0.1, n.r_ecef_m);  /* inside the Earth */
    assert_int_equal(vpms_push_ns(&g_sys, &n), VPMS_E_RANGE);
    n = n0;                                   /* a mirror: det -1 */
    for (int j = 0; j < 3; ++j) {
        n.a_ns_to_ecef[j][0] = -n.a_ns_to_ecef[j][0];
    }
    assert_int_equal(vpms_push_ns(&g_sys, &n), VPMS_E_RANGE);
    n = n0; n.u_ecef_mps[0] = 2.0e4;          assert_int_equal(vpms_push_ns(&g_sys, &n), VPMS_E_RANGE);
    n = n0; n.t_us = g_cfg.t0_us + ((int64_t)1 << 61) + 1; /* beyond the time span */
    assert_int_equal(vpms_push_ns(&g_sys, &n), VPMS_E_TIME);
    assert_untouched_but_health(&g_sys, &g_keep);
    const vpms_sensor_health_t *h = &sys_cpriv(&g_sys)->health[VPMS_SENSOR_NS];
    assert_int_equal(h->rejected_nonfinite, h0.rejected_nonfinite + 2);
    assert_int_equal(h->rejected_range, h0.rejected_range + 4);
    assert_int_equal(h->rejected_time, h0.rejected_time + 1);
    /* a DS stamp before the span: rejected and counted (it also starts the
     * clock-step watch, which needs the other sensors to agree) */
    vpms_ds_sample_t d;
    assert_int_equal(sim_ds_sample(&g_sc, 110000, &d), VPMS_OK);
    d.t_us = g_cfg.t0_us - ((int64_t)1 << 61) - 1;
    const uint32_t dt0 = sys_cpriv(&g_sys)->health[VPMS_SENSOR_DS].rejected_time;
    assert_int_equal(vpms_push_ds(&g_sys, &d), VPMS_E_TIME);
    assert_int_equal(sys_cpriv(&g_sys)->health[VPMS_SENSOR_DS].rejected_time, dt0 + 1);
    assert_int_equal(sys_cpriv(&g_sys)->icnt.clock_steps, 0);
    /* the good sample after them is taken */
    assert_int_equal(vpms_push_ns(&g_sys, &n0), VPMS_OK);
    /* an IMU specific force beyond the sensor's range */
    vpms_imu_sample_t is;
    assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU2, 101000, &is), VPMS_OK);
    is.f_body_mps2[2] = 1.01 * g_cfg.imu[VPMS_IMU2].max_specific_force_mps2;
    const uint32_t r0 = sys_cpriv(&g_sys)->health[VPMS_SENSOR_IMU2].rejected_range;
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &is), VPMS_E_RANGE);
    assert_int_equal(sys_cpriv(&g_sys)->health[VPMS_SENSOR_IMU2].rejected_range, r0 + 1);
}

/* A HAL whose reads first report a dropped (malformed) message, then give the
 * samples of the due tick, then nothing. */
typedef struct {
    int64_t t_us;
    int fmt[4];   /* E_FORMAT still to report per sensor (IMU1, IMU2, DS, NS) */
    int done[4];
    unsigned published;
} poll_ctx_t;

/* Sensor k of the tick: VPMS_E_FORMAT while some remain to report, then
 * VPMS_OK once when due (at multiples of every_us), else VPMS_E_EMPTY. */
static vpms_status_t p_due(poll_ctx_t *p, int k, int64_t up, int64_t every_us)
{
    if (p->fmt[k] > 0) {
        --p->fmt[k];
        return VPMS_E_FORMAT;
    }
    if (p->done[k] || p->t_us > up || p->t_us % every_us != 0) {
        return VPMS_E_EMPTY;
    }
    p->done[k] = 1;
    return VPMS_OK;
}
static vpms_status_t p_imu(void *c, int w, int64_t up, vpms_imu_sample_t *s)
{
    poll_ctx_t *p = c;
    const vpms_status_t st = p_due(p, w, up, 1); /* every tick */
    return st == VPMS_OK ? sim_imu_sample(&g_sc, w, p->t_us, s) : st;
}
static vpms_status_t p_ds(void *c, int64_t up, vpms_ds_sample_t *s)
{
    poll_ctx_t *p = c;
    const vpms_status_t st = p_due(p, 2, up, 10000);
    return st == VPMS_OK ? sim_ds_sample(&g_sc, p->t_us, s) : st;
}
static vpms_status_t p_ns(void *c, int64_t up, vpms_ns_sample_t *s)
{
    poll_ctx_t *p = c;
    const vpms_status_t st = p_due(p, 3, up, 100000);
    return st == VPMS_OK ? sim_ns_sample(&g_sc, p->t_us, s) : st;
}
static void p_pub(void *c, const vpms_output_t *o)
{
    poll_ctx_t *p = c;
    (void)o;
    ++p->published;
}

static void test_sys_hal_poll(void **state)
{
    (void)state;
    sys_start(1, 2);
    poll_ctx_t pc;
    memset(&pc, 0, sizeof pc);
    const vpms_hal_t hal = { &pc, NULL, p_imu, p_ds, p_ns, p_pub };
    vpms_output_t out;
    for (int k = 0; k < 200; ++k) {
        pc.t_us = (int64_t)k * 1000;
        memset(pc.done, 0, sizeof pc.done);
        for (int i = 0; i < 4; ++i) {
            pc.fmt[i] = (k % 7 == 0) ? 2 : 0; /* dropped messages: read on */
        }
        assert_int_equal(vpms_run_tick(&g_sys, &hal, &out), VPMS_OK);
    }
    assert_int_equal(pc.published, 200);
    assert_int_equal(out.health[VPMS_SENSOR_IMU1].accepted, 200);
    assert_int_equal(out.health[VPMS_SENSOR_IMU2].accepted, 200);
    assert_int_equal(out.health[VPMS_SENSOR_DS].accepted, 20);
    assert_int_equal(out.health[VPMS_SENSOR_NS].accepted, 2);
    /* a port that reports malformed messages without end: each sensor is read
     * VPMS_QUEUE_LEN times per tick, no more (the tick stays bounded) */
    pc.t_us = 200000;
    memset(pc.done, 0, sizeof pc.done);
    for (int i = 0; i < 4; ++i) {
        pc.fmt[i] = 1000;
    }
    assert_int_equal(vpms_run_tick(&g_sys, &hal, &out), VPMS_OK);
    for (int i = 0; i < 4; ++i) {
        assert_int_equal(pc.fmt[i], 1000 - VPMS_QUEUE_LEN);
    }
    assert_int_equal(pc.published, 201);
    /* a HAL without sensors and without a publisher: every IMU sample missing */
    const vpms_hal_t none = { &pc, NULL, NULL, NULL, NULL, NULL };
    assert_int_equal(vpms_run_tick(&g_sys, &hal, NULL), VPMS_OK); /* no output: nothing published */
    assert_int_equal(pc.published, 201);
    assert_int_equal(vpms_run_tick(&g_sys, &none, &out), VPMS_OK);
    assert_int_equal(vpms_run_tick(&g_sys, &none, NULL), VPMS_OK);
    assert_int_equal(pc.published, 201);
    assert_int_equal(sys_cpriv(&g_sys)->health[VPMS_SENSOR_IMU2].missing,
                     out.health[VPMS_SENSOR_IMU2].missing + 1);
}

/* A filter whose covariance is found bad stops: vpms_step returns
 * VPMS_E_NOT_POSDEF on every tick from then, the output is flagged stopped
 * and invalid, its measurements are counted rejected, the outputs stay finite. */
static void check_stop(int which)
{
    sys_start(1, 2);
    vpms_output_t out;
    int k = 0;
    for (; k < 300; ++k) {
        assert_int_equal(sys_tick_k(&g_sys, k, &out), VPMS_OK);
    }
    filt_t *f = &sys_priv(&g_sys)->filt[which];
    f->ud.ud[VPMS_UD_IDX(2, 2)] = -1.0;
    const vpms_sensor_health_t h0 = out.health[VPMS_SENSOR_DS], n0 = out.health[VPMS_SENSOR_NS];
    int bad_ticks = 0;
    for (; k < 600; ++k) {
        const vpms_status_t st = sys_tick_k(&g_sys, k, &out);
        if (st == VPMS_E_NOT_POSDEF) {
            ++bad_ticks;
            assert_true(out.integrity & VPMS_INV_STOPPED);
            assert_int_equal(out.valid, 0);
        } else {
            assert_int_equal(bad_ticks, 0); /* once stopped, stopped for good */
        }
        assert_out_finite(&out);
    }
    assert_true(bad_ticks >= 290);
    assert_int_equal(f->bad, 1);
    if (which == VPMS_IMU2) {
        /* every DS sample after the stop has no filter to take it */
        assert_true(out.health[VPMS_SENSOR_DS].rejected_gate >= h0.rejected_gate + 28);
        assert_true(out.health[VPMS_SENSOR_DS].accepted <= h0.accepted + 1); /* the epoch that found it */
    } else {
        assert_true(out.health[VPMS_SENSOR_NS].accepted >= n0.accepted + 2);
    }
}

static void test_sys_filter_stops(void **state)
{
    (void)state;
    check_stop(VPMS_IMU2);
    check_stop(VPMS_IMU1);
}

/* The NS attitude carried to the epoch by each mode, and without IMU1: after
 * 3 s each meets the integrity rule (a valid output within 5 sigma of the truth). */
static void test_sys_carry_modes(void **state)
{
    (void)state;
    const int modes[4][2] = { { 1, 0 }, { 1, 1 }, { 1, 3 }, { 0, 2 } };
    for (int m = 0; m < 4; ++m) {
        sys_start(modes[m][0], modes[m][1]);
        vpms_output_t out;
        for (int k = 0; k < 3000; ++k) {
            assert_int_equal(sys_tick_k(&g_sys, k, &out), VPMS_OK);
        }
        sim_truth_t tr;
        assert_int_equal(sim_truth_eval(&g_sc, out.t_us, &tr), VPMS_OK);
        assert_out_finite(&out);
        for (int i = 0; i < 3; ++i) {
            const double e = fabs(out.disp_body1_m[i] - tr.disp_body1_m[i]);
            assert_true(e <= 5.0 * out.disp_sigma_m[i]);
            assert_true(e < 0.2);
        }
    }
}

/* The Jacobians' attitude tracker (sys_jac_track): its first call and a
 * zero interval take the input; a constant rotation rate is followed without
 * lag (a type-2 loop); a 9 Hz oscillation is cut to ~5 % (above ~0.4 Hz the
 * proportional gain alpha rolls it off in first order: alpha / (2 pi f dt) =
 * 0.0264 / 0.565 = 4.7 %); an interval long against the loop takes
 * the input (the gain clamped at 1). */
static double rot_angle(const double a[3][3], const double b[3][3])
{
    double d[3][3], phi[3];
    vpms_m3_mult(a, b, d);
    vpms_m3_log(CM3(d), phi);
    return sqrt(vpms_v3_dot(phi, phi));
}

static void test_sys_jac_track(void **state)
{
    (void)state;
    sys_start(1, 3);
    struct vpms_sys *s = sys_priv(&g_sys);
    s->have_jac = 0;
    double a0[3][3], a[3][3], out[3][3], phi[3];
    const double ax[3] = { 0.3, -0.5, 0.8 };
    vpms_m3_exp(ax, a0);
    sys_jac_track(s, CM3(a0), 0.01, out);
    assert_memory_equal(out, a0, sizeof out);
    /* constant rate 0.05 rad/s about a fixed axis, 60 s at 100 Hz */
    const double w[3] = { 0.02, 0.03, -0.035 };
    double err = 1.0;
    for (int k = 1; k <= 6000; ++k) {
        vpms_v3_scale(w, 0.01 * (double)k, phi);
        double r[3][3];
        vpms_m3_exp(phi, r);
        vpms_m3_mul(CM3(r), CM3(a0), a);
        sys_jac_track(s, CM3(a), 0.01, out);
        err = rot_angle(CM3(a), CM3(out));
    }
    print_message("  jac tracker: constant 0.05 rad/s, lag after 60 s %.2e rad\n", err);
    assert_true(err < 1e-9);
    /* zero interval: restart on the input */
    sys_jac_track(s, CM3(a0), 0.0, out);
    assert_memory_equal(out, a0, sizeof out);
    /* 9 Hz, 1e-3 rad about x: after 20 s the tracked attitude swings < 6e-5 rad */
    double worst = 0.0;
    for (int k = 1; k <= 3000; ++k) {
        const double ang[3] = { 1e-3 * sin(2.0 * 3.14159265358979323846 * 9.0 * 0.01 * (double)k), 0.0, 0.0 };
        double r[3][3];
        vpms_m3_exp(ang, r);
        vpms_m3_mul(CM3(r), CM3(a0), a);
        sys_jac_track(s, CM3(a), 0.01, out);
        if (k > 2000) {
            const double e = rot_angle(CM3(out), CM3(a0));
            worst = e > worst ? e : worst;
        }
    }
    print_message("  jac tracker: 9 Hz 1e-3 rad, tracked swing %.2e rad\n", worst);
    assert_true(worst < 6e-5 && worst > 3e-5);
    /* a long interval: the gain clamps, the output is the input */
    sys_jac_track(s, CM3(a), 10.0, out);
    assert_true(rot_angle(CM3(out), CM3(a)) < 1e-12);
}

/* Stuck detection switched off (integrity.stuck_count 0): bit-identical
 * repeats are accepted, none counted stuck, the output never flagged stuck. */
static void test_sys_stuck_off(void **state)
{
    (void)state;
    sys_start(1, 2);
    g_cfg.integrity.stuck_count = 0u;
    assert_int_equal(vpms_init(&g_sys, &g_cfg, &g_sc.nav_init[0], &g_sc.nav_init[1]), VPMS_OK);
    vpms_output_t out;
    int k = 0;
    for (; k < 50; ++k) {
        assert_int_equal(sys_tick_k(&g_sys, k, &out), VPMS_OK);
    }
    vpms_imu_sample_t a, b;
    assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU1, (int64_t)k * 1000, &a), VPMS_OK);
    assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU2, (int64_t)k * 1000, &b), VPMS_OK);
    for (int j = 0; j < 40; ++j, ++k) {
        a.t_us = b.t_us = (int64_t)k * 1000;
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU1, &a), VPMS_OK);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &b), VPMS_OK);
        (void)vpms_step(&g_sys, &out);
        assert_int_equal(out.integrity & VPMS_INV_STUCK, 0);
    }
    assert_int_equal(out.health[VPMS_SENSOR_IMU2].rejected_stuck, 0);
    assert_int_equal(out.health[VPMS_SENSOR_IMU2].accepted, 90);
}

/* Without IMU1 the NS is the base: once it is older than ns.max_age_s the
 * output has no base (flagged, invalid, finite), and the DS samples of those
 * epochs are counted as having nothing to be compared with. */
static void test_sys_no_base(void **state)
{
    (void)state;
    sys_start(0, 2);
    vpms_output_t out;
    int k = 0;
    for (; k <= 200; ++k) {
        assert_int_equal(sys_tick_k(&g_sys, k, &out), VPMS_OK);
    }
    assert_int_equal(out.integrity & VPMS_INV_NO_BASE, 0);
    const uint32_t gate0 = out.health[VPMS_SENSOR_DS].rejected_gate;
    const int last = 200 + (int)(g_cfg.ns.max_age_s * 1000.0) + 300;
    int nobase = 0;
    for (; k < last; ++k) {
        const int64_t t = (int64_t)k * 1000;
        vpms_imu_sample_t b;
        assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU2, t, &b), VPMS_OK);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &b), VPMS_OK);
        if (k % 10 == 0) {
            vpms_ds_sample_t d;
            assert_int_equal(sim_ds_sample(&g_sc, t, &d), VPMS_OK);
            assert_int_equal(vpms_push_ds(&g_sys, &d), VPMS_OK);
        }
        (void)vpms_step(&g_sys, &out);
        assert_out_finite(&out);
        if (out.integrity & VPMS_INV_NO_BASE) {
            ++nobase;
            assert_true(out.integrity & VPMS_INV_NS_STALE);
            assert_int_equal(out.valid, 0);
        }
    }
    assert_true(nobase >= 250);
    assert_true(out.health[VPMS_SENSOR_DS].rejected_gate >= gate0 + 25);
}

/* Open loop without IMU1: 3 s of the paper scenario, finite, within 5 sigma. */
static void test_sys_open_loop_without_imu1(void **state)
{
    (void)state;
    assert_int_equal(sim_scenario_setup(&g_sc, &sim_preset_paper, 3u, 0.1, VPMS_OPEN_LOOP, &g_cfg,
                                        &g_sys), VPMS_OK);
    g_cfg.use_imu1 = 0;
    assert_int_equal(vpms_init(&g_sys, &g_cfg, NULL, &g_sc.nav_init[1]), VPMS_OK);
    vpms_output_t out;
    for (int k = 0; k < 3000; ++k) {
        assert_int_equal(sys_tick_k(&g_sys, k, &out), VPMS_OK);
    }
    sim_truth_t tr;
    assert_int_equal(sim_truth_eval(&g_sc, out.t_us, &tr), VPMS_OK);
    assert_out_finite(&out);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(out.disp_body1_m[i] - tr.disp_body1_m[i]) <= 5.0 * out.disp_sigma_m[i]);
    }
}

/* The NS: a sample pushed ahead of its tick waits in the queue for it; a
 * 1.5 s outage is flagged while it lasts and the samples after it are taken
 * (the IMU1 -> NS mounting filter then takes a full step); a latency beyond
 * IMU1's attitude history (VPMS_ATT_HIST ticks) uses its oldest attitude. */
static void test_sys_ns_timing(void **state)
{
    (void)state;
    sys_start(1, 3);
    vpms_output_t out;
    int k = 0;
    for (; k < 199; ++k) {
        assert_int_equal(sys_tick_k(&g_sys, k, &out), VPMS_OK);
    }
    const uint32_t acc0 = out.health[VPMS_SENSOR_NS].accepted;
    /* the tick-200 NS sample pushed now (one tick early): taken at tick 200 */
    vpms_ns_sample_t n;
    assert_int_equal(sim_ns_sample(&g_sc, 200000, &n), VPMS_OK);
    assert_int_equal(vpms_push_ns(&g_sys, &n), VPMS_OK);
    vpms_imu_sample_t a, b;
    for (int j = 0; j < 2; ++j, ++k) {
        assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU1, (int64_t)k * 1000, &a), VPMS_OK);
        assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU2, (int64_t)k * 1000, &b), VPMS_OK);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU1, &a), VPMS_OK);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &b), VPMS_OK);
        if (k % 10 == 0) {
            vpms_ds_sample_t d;
            assert_int_equal(sim_ds_sample(&g_sc, (int64_t)k * 1000, &d), VPMS_OK);
            assert_int_equal(vpms_push_ds(&g_sys, &d), VPMS_OK);
        }
        assert_int_equal(vpms_step(&g_sys, &out), VPMS_OK);
        assert_int_equal(out.health[VPMS_SENSOR_NS].accepted, acc0 + (uint32_t)j);
    }
    /* an outage: IMU and DS only for 1.5 s */
    int stale = 0;
    for (; k < 1800; ++k) {
        const int64_t t = (int64_t)k * 1000;
        assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU1, t, &a), VPMS_OK);
        assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU2, t, &b), VPMS_OK);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU1, &a), VPMS_OK);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &b), VPMS_OK);
        if (k % 10 == 0) {
            vpms_ds_sample_t d;
            assert_int_equal(sim_ds_sample(&g_sc, t, &d), VPMS_OK);
            assert_int_equal(vpms_push_ds(&g_sys, &d), VPMS_OK);
        }
        (void)vpms_step(&g_sys, &out);
        assert_out_finite(&out);
        stale += (out.integrity & VPMS_INV_NS_STALE) != 0;
    }
    assert_true(stale >= 1000);
    /* then the NS again, 100 ms late (beyond the 64-tick attitude history) */
    const uint32_t acc1 = out.health[VPMS_SENSOR_NS].accepted;
    for (; k < 3500; ++k) {
        const int64_t t = (int64_t)k * 1000;
        assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU1, t, &a), VPMS_OK);
        assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU2, t, &b), VPMS_OK);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU1, &a), VPMS_OK);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &b), VPMS_OK);
        if (k % 10 == 0) {
            vpms_ds_sample_t d;
            assert_int_equal(sim_ds_sample(&g_sc, t, &d), VPMS_OK);
            assert_int_equal(vpms_push_ds(&g_sys, &d), VPMS_OK);
        }
        if (k % 100 == 0) {
            assert_int_equal(sim_ns_sample(&g_sc, t - 100000, &n), VPMS_OK);
            assert_int_equal(vpms_push_ns(&g_sys, &n), VPMS_OK);
        }
        (void)vpms_step(&g_sys, &out);
        assert_out_finite(&out);
    }
    assert_int_equal(out.health[VPMS_SENSOR_NS].accepted, acc1 + 17);
    assert_int_equal(out.integrity & VPMS_INV_NS_STALE, 0);
}

/* A DS at half the epoch rate (50 Hz, epochs at 100 Hz): the epochs between
 * its samples do not count it missing. */
static void test_sys_ds_half_rate(void **state)
{
    (void)state;
    assert_int_equal(sim_scenario_setup(&g_sc, &sim_preset_paper, 3u, 0.1, VPMS_CLOSED_LOOP, &g_cfg,
                                        &g_sys), VPMS_OK);
    g_cfg.ds_rate_hz = 50;
    assert_int_equal(vpms_init(&g_sys, &g_cfg, &g_sc.nav_init[0], &g_sc.nav_init[1]), VPMS_OK);
    vpms_output_t out;
    for (int k = 0; k < 1000; ++k) {
        const int64_t t = (int64_t)k * 1000;
        vpms_imu_sample_t a, b;
        assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU1, t, &a), VPMS_OK);
        assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU2, t, &b), VPMS_OK);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU1, &a), VPMS_OK);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &b), VPMS_OK);
        if (k % 20 == 0) {
            vpms_ds_sample_t d;
            assert_int_equal(sim_ds_sample(&g_sc, t, &d), VPMS_OK);
            assert_int_equal(vpms_push_ds(&g_sys, &d), VPMS_OK);
        }
        if (k % 100 == 0) {
            vpms_ns_sample_t n;
            assert_int_equal(sim_ns_sample(&g_sc, t, &n), VPMS_OK);
            assert_int_equal(vpms_push_ns(&g_sys, &n), VPMS_OK);
        }
        assert_int_equal(vpms_step(&g_sys, &out), VPMS_OK);
    }
    assert_int_equal(out.health[VPMS_SENSOR_DS].missing, 0);
    assert_int_equal(out.health[VPMS_SENSOR_DS].accepted + out.health[VPMS_SENSOR_DS].rejected_gate, 50);
}

/* Every sensor's clock steps +1 s and stays. With samples of each sensor queued
 * ahead at the moment the grid is re-synchronised, they move with it; without
 * IMU1 the DS and IMU2 alone confirm the step (the DS pushed first, so its
 * push is the one that completes the evidence). */
static void push_stepped(int k, int64_t shift, int ds_first)
{
    const int64_t t = (int64_t)k * 1000;
    vpms_imu_sample_t a, b;
    vpms_ds_sample_t d;
    assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU1, t, &a), VPMS_OK);
    assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU2, t, &b), VPMS_OK);
    a.t_us += shift;
    b.t_us += shift;
    if (k % 10 == 0) {
        assert_int_equal(sim_ds_sample(&g_sc, t, &d), VPMS_OK);
        d.t_us += shift;
        if (ds_first) {
            (void)vpms_push_ds(&g_sys, &d);
        }
    }
    if (g_cfg.use_imu1) {
        (void)vpms_push_imu(&g_sys, VPMS_IMU1, &a);
    }
    (void)vpms_push_imu(&g_sys, VPMS_IMU2, &b);
    if (k % 10 == 0 && !ds_first) {
        (void)vpms_push_ds(&g_sys, &d);
    }
    if (k % 100 == 0) {
        vpms_ns_sample_t n;
        assert_int_equal(sim_ns_sample(&g_sc, t, &n), VPMS_OK);
        n.t_us += shift;
        (void)vpms_push_ns(&g_sys, &n);
    }
}

static void test_sys_clock_step_queued(void **state)
{
    (void)state;
    /* (a) with IMU1, a short confirmation, one sample of each sensor queued ahead */
    sys_start(1, 2);
    g_cfg.integrity.clock_step_confirm_s = 0.005;
    assert_int_equal(vpms_init(&g_sys, &g_cfg, &g_sc.nav_init[0], &g_sc.nav_init[1]), VPMS_OK);
    vpms_output_t out;
    int k = 0;
    for (; k < 100; ++k) {
        assert_int_equal(sys_tick_k(&g_sys, k, &out), VPMS_OK);
    }
    const struct vpms_sys *p = sys_cpriv(&g_sys);
    vpms_imu_sample_t a = p->held[VPMS_IMU1], b = p->held[VPMS_IMU2];
    a.t_us = b.t_us = 112000;
    vpms_ds_sample_t d;
    assert_int_equal(sim_ds_sample(&g_sc, 99500, &d), VPMS_OK);
    d.t_us = 150000;
    vpms_ns_sample_t n = p->ns;
    n.t_us = 150000;
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU1, &a), VPMS_OK);
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &b), VPMS_OK);
    assert_int_equal(vpms_push_ds(&g_sys, &d), VPMS_OK);
    assert_int_equal(vpms_push_ns(&g_sys, &n), VPMS_OK);
    int resync_tick = -1;
    for (; k < 200; ++k) {
        push_stepped(k, 1000000, 0);
        (void)vpms_step(&g_sys, &out);
        assert_out_finite(&out);
        if (resync_tick < 0 && out.counters.clock_steps == 1u) {
            resync_tick = k;
            /* the queued ones moved with the grid, by the same whole ticks */
            const int64_t shift = p->cfg.t0_us - g_cfg.t0_us;
            assert_true(shift == 1000000);
            assert_int_equal(p->ring[VPMS_SENSOR_NS].count, 1);
            assert_true(p->ns_q[p->ring[VPMS_SENSOR_NS].head].t_us == 150000 + shift);
            assert_true(p->ds_q[p->ring[VPMS_SENSOR_DS].head].t_us == 150000 + shift);
            assert_true(p->imu_q[VPMS_IMU2][p->ring[VPMS_SENSOR_IMU2].head].t_us == 112000 + shift);
            assert_true(p->imu_q[VPMS_IMU1][p->ring[VPMS_SENSOR_IMU1].head].t_us == 112000 + shift);
        }
    }
    assert_true(resync_tick > 100 && resync_tick < 112);
    assert_int_equal(out.counters.clock_steps, 1);
    assert_true(vpms_next_tick_us(&g_sys) == 200000 + 1000000);
    /* (b) without IMU1 */
    sys_start(0, 2);
    for (k = 0; k < 100; ++k) {
        assert_int_equal(sys_tick_k(&g_sys, k, &out), VPMS_OK);
    }
    for (; k < 200; ++k) {
        push_stepped(k, 1000000, 1);
        (void)vpms_step(&g_sys, &out);
        assert_out_finite(&out);
    }
    assert_int_equal(out.counters.clock_steps, 1);
    assert_true(vpms_next_tick_us(&g_sys) == 200000 + 1000000);
    assert_int_equal(out.integrity & VPMS_INV_COAST_IMU2, 0);
}

/* A mechanisation that jumps 30 m (as a memory upset would leave it): its
 * position aiding is gated from then on, and after recovery_gate_s the filter
 * is reset from the NS (and DS): counted, flagged, accurate again. IMU1 with
 * its attitude from the NS; IMU2 without IMU1 (velocity from the NS). */
static void check_jump_recovered(int use_imu1, int which)
{
    sys_start(use_imu1, 2);
    vpms_output_t out;
    int k = 0;
    for (; k < 1000; ++k) {
        assert_int_equal(sys_tick_k(&g_sys, k, &out), VPMS_OK);
    }
    sys_priv(&g_sys)->mech[which].r_ecef[1] += 30.0;
    uint32_t seen = 0;
    for (; k < 5000; ++k) {
        (void)sys_tick_k(&g_sys, k, &out);
        assert_out_finite(&out);
        seen |= out.integrity;
    }
    assert_true(out.counters.resets[which] >= 1u);
    assert_true(seen & VPMS_INV_RESET);
    assert_true(seen & VPMS_INV_GATED);
    assert_int_equal(out.counters.ns_steps, 0);
    sim_truth_t tr;
    assert_int_equal(sim_truth_eval(&g_sc, out.t_us, &tr), VPMS_OK);
    for (int i = 0; i < 3; ++i) {
        const double e = fabs(out.disp_body1_m[i] - tr.disp_body1_m[i]);
        assert_true(e <= 5.0 * out.disp_sigma_m[i] && e < 0.2);
    }
}

static void test_sys_jump_recovered(void **state)
{
    (void)state;
    check_jump_recovered(1, VPMS_IMU1);
    check_jump_recovered(0, VPMS_IMU2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config_integer_fields),
        cmocka_unit_test(test_ud_bad_arguments),
        cmocka_unit_test(test_ud_update_bad_arguments),
        cmocka_unit_test(test_mech_bad_arguments),
        cmocka_unit_test(test_geodesy_bad_arguments),
        cmocka_unit_test(test_hpf_bad_input),
        cmocka_unit_test(test_cancodec_bad_arguments),
        cmocka_unit_test(test_errmodel_bad_arguments),
        cmocka_unit_test(test_errmodel_each_argument),
        cmocka_unit_test(test_mech_each_argument),
        cmocka_unit_test(test_hpf_first_component),
        cmocka_unit_test(test_ud_model_checks),
        cmocka_unit_test(test_cancodec_each_argument),
        cmocka_unit_test(test_sys_misuse),
        cmocka_unit_test(test_sys_push_checks),
        cmocka_unit_test(test_sys_hal_poll),
        cmocka_unit_test(test_sys_filter_stops),
        cmocka_unit_test(test_sys_carry_modes),
        cmocka_unit_test(test_sys_jac_track),
        cmocka_unit_test(test_sys_stuck_off),
        cmocka_unit_test(test_sys_no_base),
        cmocka_unit_test(test_sys_open_loop_without_imu1),
        cmocka_unit_test(test_sys_ns_timing),
        cmocka_unit_test(test_sys_ds_half_rate),
        cmocka_unit_test(test_sys_clock_step_queued),
        cmocka_unit_test(test_sys_jump_recovered),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
