/* Degraded paths of the modules below the system layer (issue 10, coverage):
 * the error returns of the UD filter, the mechanisation, geodesy, the
 * high-pass, the CAN codec and the error models for NULL, size, non-finite and
 * out-of-range arguments, each with the state left untouched. (The
 * configuration's limits are tested row by row in test_config_table.c.) */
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ud_bad_arguments),
        cmocka_unit_test(test_ud_update_bad_arguments),
        cmocka_unit_test(test_mech_bad_arguments),
        cmocka_unit_test(test_geodesy_bad_arguments),
        cmocka_unit_test(test_hpf_bad_input),
        cmocka_unit_test(test_cancodec_bad_arguments),
        cmocka_unit_test(test_errmodel_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
