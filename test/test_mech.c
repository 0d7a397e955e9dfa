/* mech + traj: the analytic trajectory generator against numerical
 * differentiation of itself, then the mechanisation against the exact motion:
 * stationary on the rotating Earth (1 h), classic coning (100 s, with the
 * lower-order integrators shown to fail), wing-tip vibration (10 s), bad
 * input, closed-loop correction. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sim/traj.h"
#include "vpms/geodesy.h"
#include "vpms/mech.h"
#include "vpms/vmath.h"

#define PI 3.14159265358979323846
#define D2R (PI / 180.0)
#define CM3(a) ((const double (*)[3])(a))

/* The paper's site: aircraft parked at 55.97 N, 37.41 E, 190 m. */
static void site(double r0[3], double ab[3][3])
{
    assert_int_equal(vpms_traj_base_from_geodetic(55.97 * D2R, 37.41 * D2R, 190.0, 30.0 * D2R,
                                                  2.0 * D2R, -1.0 * D2R, r0, ab), VPMS_OK);
}

static void coning_traj(vpms_traj_t *tr, double beta, double f_hz)
{
    double r0[3], ab[3][3];
    site(r0, ab);
    assert_int_equal(vpms_traj_init(tr, r0, CM3(ab)), VPMS_OK);
    const double a1[3] = { beta, 0, 0 }, a2[3] = { 0, beta, 0 };
    assert_int_equal(vpms_traj_add_rot(tr, a1, f_hz, PI / 2), VPMS_OK);
    assert_int_equal(vpms_traj_add_rot(tr, a2, f_hz, 0.0), VPMS_OK);
}

/* IMU2 at 9.6 m along the right wing (ACS Z): bending at 2 Hz, 0.065 m mainly
 * along Y and 3.5 deg mainly about X, smaller components on the other axes
 * and a second mode at 5.3 Hz so that coning and sculling are exercised. */
static void wing_traj(vpms_traj_t *tr)
{
    double r0[3], ab[3][3], d[3];
    site(r0, ab);
    const double tip[3] = { 0, 0, 9.6 };
    vpms_m3_mul_v(CM3(ab), tip, d);
    vpms_v3_add(r0, d, r0);
    assert_int_equal(vpms_traj_init(tr, r0, CM3(ab)), VPMS_OK);
    const double p1[3] = { 0.004, 0.065, 0.002 }, p2[3] = { 0.001, 0.012, 0.003 };
    const double e1[3] = { 3.5 * D2R, 0.2 * D2R, 0.3 * D2R }, e2[3] = { 0.1 * D2R, 0.4 * D2R, 0.6 * D2R };
    assert_int_equal(vpms_traj_add_pos(tr, p1, 2.0, 0.3), VPMS_OK);
    assert_int_equal(vpms_traj_add_pos(tr, p2, 5.3, 1.1), VPMS_OK);
    assert_int_equal(vpms_traj_add_rot(tr, e1, 2.0, 1.3), VPMS_OK);
    assert_int_equal(vpms_traj_add_rot(tr, e2, 5.3, 0.2), VPMS_OK);
}

static void start(vpms_mech_t *m, const vpms_traj_t *tr, vpms_traj_sample_t *s)
{
    vpms_mech_config_t cfg;
    assert_int_equal(vpms_mech_config_default(&cfg), VPMS_OK);
    assert_int_equal(vpms_traj_eval(tr, 0.0, s), VPMS_OK);
    assert_int_equal(vpms_mech_init(m, &cfg, s->r_ecef, s->u_ecef, CM3(s->a_body_to_ecef)), VPMS_OK);
    assert_int_equal(vpms_mech_step(m, s->omega_body, s->n_body), VPMS_OK);
}

typedef struct {
    double pos, vel, att;
} errs_t;

static void measure(const vpms_mech_t *m, const vpms_traj_sample_t *s, errs_t *e)
{
    double d[3];
    vpms_v3_sub(m->r_ecef, s->r_ecef, d);
    e->pos = fmax(e->pos, vpms_v3_norm(d));
    vpms_v3_sub(m->u_ecef, s->u_ecef, d);
    e->vel = fmax(e->vel, vpms_v3_norm(d));
    e->att = fmax(e->att, vpms_m3_angle_between(CM3(m->a_body_to_ecef), CM3(s->a_body_to_ecef)));
}

/* Mechanise a trajectory for n steps with perfect point samples. */
static errs_t run_mech(const vpms_traj_t *tr, long n, vpms_mech_t *m)
{
    vpms_traj_sample_t s;
    errs_t e = { 0, 0, 0 };
    start(m, tr, &s);
    for (long k = 1; k <= n; ++k) {
        assert_int_equal(vpms_traj_eval(tr, (double)k * m->dt_s, &s), VPMS_OK);
        assert_int_equal(vpms_mech_step(m, s.omega_body, s.n_body), VPMS_OK);
        assert_true(m->tick == (uint64_t)k);
        measure(m, &s, &e);
    }
    return e;
}

/* ---- trajectory generator ------------------------------------------------ */

/* 4-point central difference of a vector-valued sample field */
#define D4(fm2, fm1, fp1, fp2, h) (((fm2) - 8.0 * (fm1) + 8.0 * (fp1) - (fp2)) / (12.0 * (h)))

static void test_traj_vs_numerical(void **state)
{
    (void)state;
    vpms_traj_t tr;
    wing_traj(&tr);
    const double vel[3] = { 0.3, -0.1, 0.2 };
    vpms_v3_copy(vel, tr.vel_base);
    const double h1 = 1e-3; /* for R: R's rounding (1e-9 m) / h must stay small */
    const double h = 2e-4;  /* for the rest: truncation h^4/30 x^(5) */
    const double ts[] = { 0.0, 0.137, 1.0, 2.71, 9.99 };
    double u[3];
    vpms_geo_earth_rate_ecef(u);
    double worst_u = 0, worst_du = 0, worst_a = 0, worst_q = 0;
    for (size_t n = 0; n < sizeof ts / sizeof ts[0]; ++n) {
        vpms_traj_sample_t s, sm2, sm1, sp1, sp2;
        const double t = ts[n];
        assert_int_equal(vpms_traj_eval(&tr, t, &s), VPMS_OK);
        assert_int_equal(vpms_traj_eval(&tr, t - 2 * h1, &sm2), VPMS_OK);
        assert_int_equal(vpms_traj_eval(&tr, t - h1, &sm1), VPMS_OK);
        assert_int_equal(vpms_traj_eval(&tr, t + h1, &sp1), VPMS_OK);
        assert_int_equal(vpms_traj_eval(&tr, t + 2 * h1, &sp2), VPMS_OK);
        for (int i = 0; i < 3; ++i) {
            /* differentiate R - R0 to keep rounding out of the difference */
            const double du = D4(sm2.r_ecef[i] - tr.r0_ecef[i], sm1.r_ecef[i] - tr.r0_ecef[i],
                                 sp1.r_ecef[i] - tr.r0_ecef[i], sp2.r_ecef[i] - tr.r0_ecef[i], h1);
            worst_u = fmax(worst_u, fabs(du - s.u_ecef[i]));
        }
        assert_int_equal(vpms_traj_eval(&tr, t - 2 * h, &sm2), VPMS_OK);
        assert_int_equal(vpms_traj_eval(&tr, t - h, &sm1), VPMS_OK);
        assert_int_equal(vpms_traj_eval(&tr, t + h, &sp1), VPMS_OK);
        assert_int_equal(vpms_traj_eval(&tr, t + 2 * h, &sp2), VPMS_OK);
        for (int i = 0; i < 3; ++i) {
            const double ddu = D4(sm2.u_ecef[i], sm1.u_ecef[i], sp1.u_ecef[i], sp2.u_ecef[i], h);
            worst_du = fmax(worst_du, fabs(ddu - s.du_ecef[i]));
        }
        /* dA/dt = A K_{omega_rel} */
        double ak[3][3], k[3][3];
        vpms_m3_skew(s.omega_rel_body, k);
        vpms_m3_mul(CM3(s.a_body_to_ecef), CM3(k), ak);
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                const double da = D4(sm2.a_body_to_ecef[i][j], sm1.a_body_to_ecef[i][j],
                                     sp1.a_body_to_ecef[i][j], sp2.a_body_to_ecef[i][j], h);
                worst_a = fmax(worst_a, fabs(da - ak[i][j]));
            }
        }
        /* dLambda/dt = 0.5 M_omega Lambda with the ABSOLUTE rate */
        double m4[4][4];
        vpms_q_rate_m4(s.omega_body, m4);
        for (int i = 0; i < 4; ++i) {
            const double dq = D4(sm2.q_inertial[i], sm1.q_inertial[i], sp1.q_inertial[i], sp2.q_inertial[i], h);
            double ana = 0.0;
            for (int j = 0; j < 4; ++j) {
                ana += 0.5 * m4[i][j] * s.q_inertial[j];
            }
            worst_q = fmax(worst_q, fabs(dq - ana));
        }
        /* C(Lambda) = R3(u0 t)^T A and A n + g - 2 u x U = U' */
        double r3[3][3], c[3][3], ar[3][3], an[3], cu[3];
        vpms_m3_r3(VPMS_EARTH_RATE_RAD_S * t, r3);
        vpms_q_to_m3(s.q_inertial, c);
        vpms_m3_mul(CM3(r3), CM3(c), ar);
        assert_true(vpms_m3_angle_between(CM3(ar), CM3(s.a_body_to_ecef)) < 1e-15);
        vpms_m3_mul_v(CM3(s.a_body_to_ecef), s.n_body, an);
        vpms_v3_cross(u, s.u_ecef, cu);
        for (int i = 0; i < 3; ++i) {
            assert_true(fabs(an[i] + s.g_ecef[i] - 2 * cu[i] - s.du_ecef[i]) < 1e-13);
        }
    }
    printf("  traj vs central differences: U %.1e, U' %.1e, A' %.1e, Lambda' %.1e\n",
           worst_u, worst_du, worst_a, worst_q);
    assert_true(worst_u < 2e-6);
    assert_true(worst_du < 1e-8);
    assert_true(worst_a < 1e-10);
    assert_true(worst_q < 1e-10);
}

static void test_traj_base_frame(void **state)
{
    (void)state;
    double r0[3], ab[3][3], c[3][3];
    const double lat = 55.97 * D2R, lon = 37.41 * D2R;
    assert_int_equal(vpms_geo_ned_to_ecef(lat, lon, c), VPMS_OK);
    const double north[3] = { c[0][0], c[1][0], c[2][0] }, east[3] = { c[0][1], c[1][1], c[2][1] };
    const double up[3] = { -c[0][2], -c[1][2], -c[2][2] };
    /* level, heading north: X = N, Y = up, Z = E (right wing) */
    assert_int_equal(vpms_traj_base_from_geodetic(lat, lon, 190.0, 0, 0, 0, r0, ab), VPMS_OK);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(ab[i][0] - north[i]) < 1e-15);
        assert_true(fabs(ab[i][1] - up[i]) < 1e-15);
        assert_true(fabs(ab[i][2] - east[i]) < 1e-15);
    }
    assert_true(fabs(vpms_m3_det(CM3(ab)) - 1.0) < 1e-15);
    /* heading east: X = E, Z = S */
    assert_int_equal(vpms_traj_base_from_geodetic(lat, lon, 190.0, PI / 2, 0, 0, r0, ab), VPMS_OK);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(ab[i][0] - east[i]) < 1e-15 && fabs(ab[i][2] + north[i]) < 1e-15);
    }
    /* nose up 10 deg: X.up = sin 10; right wing down 10 deg: Z.up = -sin 10 */
    assert_int_equal(vpms_traj_base_from_geodetic(lat, lon, 190.0, 0.4, 10 * D2R, 0, r0, ab), VPMS_OK);
    const double x[3] = { ab[0][0], ab[1][0], ab[2][0] };
    assert_true(fabs(vpms_v3_dot(x, up) - sin(10 * D2R)) < 1e-15);
    assert_int_equal(vpms_traj_base_from_geodetic(lat, lon, 190.0, 0.4, 0, 10 * D2R, r0, ab), VPMS_OK);
    const double z[3] = { ab[0][2], ab[1][2], ab[2][2] };
    assert_true(fabs(vpms_v3_dot(z, up) + sin(10 * D2R)) < 1e-15);
    /* stationary IMU: omega_O = A^T u, n_O = -A^T g (specific force points up) */
    vpms_traj_t tr;
    vpms_traj_sample_t s;
    assert_int_equal(vpms_traj_init(&tr, r0, CM3(ab)), VPMS_OK);
    assert_int_equal(vpms_traj_eval(&tr, 5.0, &s), VPMS_OK);
    assert_true(fabs(vpms_v3_norm(s.omega_body) - VPMS_EARTH_RATE_RAD_S) < 1e-19);
    double gb[3];
    vpms_m3_tmul_v(CM3(ab), s.g_ecef, gb);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(s.n_body[i] + gb[i]) < 1e-14);
    }
    /* g is along the ellipsoidal normal, so n . Y = |g| cos(roll) exactly */
    assert_true(fabs(s.n_body[1] - vpms_v3_norm(s.g_ecef) * cos(10 * D2R)) < 1e-13);
}

/* ---- test 2: stationary on the rotating Earth, 1 h ------------------------ */

static void test_stationary_one_hour(void **state)
{
    (void)state;
    vpms_traj_t tr;
    double r0[3], ab[3][3];
    site(r0, ab);
    assert_int_equal(vpms_traj_init(&tr, r0, CM3(ab)), VPMS_OK);
    static vpms_mech_t m;
    vpms_traj_sample_t s0, s;
    start(&m, &tr, &s0);
    errs_t e = { 0, 0, 0 };
    const long n = 3600L * 1000L;
    for (long k = 1; k <= n; ++k) {
        /* the exact signals are constant: omega = A^T u, n = -A^T g(R0) */
        assert_true(vpms_mech_step(&m, s0.omega_body, s0.n_body) == VPMS_OK);
        if (k % 10000 == 0) {
            assert_int_equal(vpms_traj_eval(&tr, (double)k * m.dt_s, &s), VPMS_OK);
            measure(&m, &s, &e);
        }
    }
    assert_true(fabs(vpms_mech_time_s(&m) - 3600.0) < 1e-9);
    /* perfect stationary inputs give U' = 0 to rounding */
    assert_true(vpms_v3_norm(m.du_ecef) < 1e-12);
    printf("  stationary 1 h: pos %.2e m, vel %.2e m/s, att %.2e rad\n", e.pos, e.vel, e.att);
    assert_true(e.pos <= 1e-3);
    assert_true(e.att <= 1e-8);
}

/* ---- test 3: classic coning ---------------------------------------------- */

/* Reference attitude-only integrators for comparison, from the same point
 * samples: 0 = first order (rectangle, no coning term); 1 = piecewise-linear
 * rate (trapezoid + T^2/12 w_k x w_k+1). Returns the max attitude error. */
static double ref_attitude_run(const vpms_traj_t *tr, long n, double T, int scheme)
{
    vpms_traj_sample_t s;
    assert_int_equal(vpms_traj_eval(tr, 0.0, &s), VPMS_OK);
    double q[4], w0[3], err = 0.0;
    memcpy(q, s.q_inertial, sizeof q);
    vpms_v3_copy(s.omega_body, w0);
    for (long k = 1; k <= n; ++k) {
        assert_int_equal(vpms_traj_eval(tr, (double)k * T, &s), VPMS_OK);
        double phi[3], dq[4], c[3][3], cw[3];
        if (scheme == 0) {
            vpms_v3_scale(s.omega_body, T, phi);
        } else {
            vpms_v3_cross(w0, s.omega_body, cw);
            for (int i = 0; i < 3; ++i) {
                phi[i] = 0.5 * T * (w0[i] + s.omega_body[i]) + T * T / 12.0 * cw[i];
            }
        }
        vpms_q_exp(phi, dq);
        vpms_q_conj(dq, dq);
        vpms_q_mul(dq, q, q);
        vpms_q_normalize(q, q);
        vpms_v3_copy(s.omega_body, w0);
        double ct[3][3];
        vpms_q_to_m3(q, c);
        vpms_q_to_m3(s.q_inertial, ct);
        err = fmax(err, vpms_m3_angle_between(CM3(c), CM3(ct)));
    }
    return err;
}

static void test_coning(void **state)
{
    (void)state;
    vpms_traj_t tr;
    const double beta = 1.0 * D2R, f = 5.0;
    coning_traj(&tr, beta, f);
    static vpms_mech_t m;
    const long n = 100L * 1000L;
    const errs_t e = run_mech(&tr, n, &m);
    const double e_first = ref_attitude_run(&tr, n, 1e-3, 0);
    const double e_lin = ref_attitude_run(&tr, n, 1e-3, 1);
    const double om = 2 * PI * f, wt = om * 1e-3;
    printf("  coning 1 deg 5 Hz 100 s: mech att %.2e rad; first order %.2e; "
           "linear+coning %.2e (estimate Omega beta^2 (Omega T)^2/12 * 100 s = %.2e)\n",
           e.att, e_first, e_lin, om * beta * beta * wt * wt / 12.0 * 100.0);
    assert_true(e.att <= 1e-5);
    assert_true(e_first > 1e-5);  /* the uncompensated first-order integrator fails */
    assert_true(e_lin > 1e-5);    /* so does the linear model of point samples */
    assert_true(e.att < e_lin / 100.0);
}

/* ---- test 4: wing-tip vibration, 10 s unaided ----------------------------- */

static void test_wing_tip(void **state)
{
    (void)state;
    vpms_traj_t tr;
    wing_traj(&tr);
    static vpms_mech_t m;
    const errs_t e = run_mech(&tr, 10L * 1000L, &m);
    printf("  wing tip 10 s: pos %.2e m, vel %.2e m/s, att %.2e rad\n", e.pos, e.vel, e.att);
    assert_true(e.pos <= 1e-3);
    assert_true(e.att <= 1e-6);

    /* same at 500 Hz: errors grow as the truncation order says (T^3 in
     * attitude: ~8x), but stay within the test-4 bounds */
    vpms_mech_config_t cfg;
    vpms_traj_sample_t s;
    vpms_mech_config_default(&cfg);
    cfg.rate_hz = 500.0;
    assert_int_equal(vpms_traj_eval(&tr, 0.0, &s), VPMS_OK);
    assert_int_equal(vpms_mech_init(&m, &cfg, s.r_ecef, s.u_ecef, CM3(s.a_body_to_ecef)), VPMS_OK);
    errs_t e2 = { 0, 0, 0 };
    for (long k = 0; k <= 5000; ++k) {
        assert_int_equal(vpms_traj_eval(&tr, (double)k * m.dt_s, &s), VPMS_OK);
        assert_int_equal(vpms_mech_step(&m, s.omega_body, s.n_body), VPMS_OK);
        measure(&m, &s, &e2);
    }
    printf("  wing tip 10 s at 500 Hz: pos %.2e m, att %.2e rad (ratio %.1f)\n", e2.pos, e2.att, e2.att / e.att);
    assert_true(e2.att > 4.0 * e.att && e2.att < 16.0 * e.att);
    assert_true(e2.pos <= 1e-3 && e2.att <= 1e-6);
}

/* ---- test 5: bad input ----------------------------------------------------- */

static void test_bad_input(void **state)
{
    (void)state;
    vpms_traj_t tr;
    wing_traj(&tr);
    static vpms_mech_t m, snap;
    run_mech(&tr, 50, &m);
    memcpy(&snap, &m, sizeof m);
    const double ok_w[3] = { 0.1, 0.2, 0.3 }, ok_n[3] = { 0.0, 9.8, 0.0 };
    const double bad[][3] = {
        { NAN, 0, 0 }, { 0, INFINITY, 0 }, { 0, 0, -INFINITY }, { 0, -NAN, 0 },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        assert_int_equal(vpms_mech_step(&m, bad[i], ok_n), VPMS_E_NONFINITE);
        assert_int_equal(vpms_mech_step(&m, ok_w, bad[i]), VPMS_E_NONFINITE);
        assert_memory_equal(&m, &snap, sizeof m);
    }
    const double w_big[3] = { 0, 0, 35.0001 }, n_big[3] = { -160.0001, 0, 0 };
    assert_int_equal(vpms_mech_step(&m, w_big, ok_n), VPMS_E_RANGE);
    assert_int_equal(vpms_mech_step(&m, ok_w, n_big), VPMS_E_RANGE);
    assert_int_equal(vpms_mech_step(NULL, ok_w, ok_n), VPMS_E_NULL);
    assert_int_equal(vpms_mech_step(&m, NULL, ok_n), VPMS_E_NULL);
    assert_int_equal(vpms_mech_step(&m, ok_w, NULL), VPMS_E_NULL);
    assert_memory_equal(&m, &snap, sizeof m);
    /* limits themselves are accepted */
    const double w_lim[3] = { 35.0, -35.0, 0 };
    assert_int_equal(vpms_mech_step(&m, w_lim, ok_n), VPMS_OK);
    memcpy(&m, &snap, sizeof m);

    /* correction */
    const double z[3] = { 0, 0, 0 }, big[3] = { 0, 1.5, 0 }, nan3[3] = { 0, NAN, 0 };
    const double into_earth[3] = { m.r_ecef[0], m.r_ecef[1], m.r_ecef[2] };
    assert_int_equal(vpms_mech_correct(&m, big, z, z), VPMS_E_RANGE);
    assert_int_equal(vpms_mech_correct(&m, nan3, z, z), VPMS_E_NONFINITE);
    assert_int_equal(vpms_mech_correct(&m, z, nan3, z), VPMS_E_NONFINITE);
    assert_int_equal(vpms_mech_correct(&m, z, z, nan3), VPMS_E_NONFINITE);
    assert_int_equal(vpms_mech_correct(&m, z, z, into_earth), VPMS_E_RANGE);
    assert_int_equal(vpms_mech_correct(&m, NULL, z, z), VPMS_E_NULL);
    assert_memory_equal(&m, &snap, sizeof m);

    /* uninitialised object */
    static vpms_mech_t u;
    memset(&u, 0, sizeof u);
    assert_int_equal(vpms_mech_step(&u, ok_w, ok_n), VPMS_E_STATE);
    assert_int_equal(vpms_mech_correct(&u, z, z, z), VPMS_E_STATE);

    /* init and configuration */
    vpms_mech_config_t cfg;
    vpms_mech_config_default(&cfg);
    assert_true(cfg.rate_hz == 1000.0);
    double a[3][3];
    vpms_m3_identity(a);
    const double r[3] = { VPMS_WGS84_A, 0, 0 };
    static vpms_mech_t m2, m2snap;
    memset(&m2, 0x5a, sizeof m2);
    memcpy(&m2snap, &m2, sizeof m2);
    vpms_mech_config_t bc = cfg;
    bc.rate_hz = 20.0;
    assert_int_equal(vpms_mech_init(&m2, &bc, r, z, CM3(a)), VPMS_E_CONFIG);
    bc = cfg;
    bc.omega_max_rad_s = NAN;
    assert_int_equal(vpms_mech_init(&m2, &bc, r, z, CM3(a)), VPMS_E_CONFIG);
    bc = cfg;
    bc.accel_max_m_s2 = 0.0;
    assert_int_equal(vpms_mech_init(&m2, &bc, r, z, CM3(a)), VPMS_E_CONFIG);
    assert_int_equal(vpms_mech_init(&m2, &cfg, nan3, z, CM3(a)), VPMS_E_NONFINITE);
    assert_int_equal(vpms_mech_init(&m2, &cfg, z, z, CM3(a)), VPMS_E_RANGE);
    a[0][0] = -1.0; /* reflection */
    assert_int_equal(vpms_mech_init(&m2, &cfg, r, z, CM3(a)), VPMS_E_RANGE);
    a[0][0] = 1.001; /* not orthonormal */
    assert_int_equal(vpms_mech_init(&m2, &cfg, r, z, CM3(a)), VPMS_E_RANGE);
    a[0][0] = NAN;
    assert_int_equal(vpms_mech_init(&m2, &cfg, r, z, CM3(a)), VPMS_E_NONFINITE);
    const double q2[4] = { 1.01, 0, 0, 0 };
    assert_int_equal(vpms_mech_init_q(&m2, &cfg, r, z, q2), VPMS_E_RANGE);
    assert_int_equal(vpms_mech_init(NULL, &cfg, r, z, CM3(a)), VPMS_E_NULL);
    assert_int_equal(vpms_mech_init(&m2, NULL, r, z, CM3(a)), VPMS_E_NULL);
    assert_memory_equal(&m2, &m2snap, sizeof m2);
    assert_int_equal(vpms_mech_config_default(NULL), VPMS_E_NULL);
    assert_true(vpms_mech_time_s(NULL) == 0.0);
}

/* ---- closed-loop correction (eq. 7.9) -------------------------------------- */

static void test_correct(void **state)
{
    (void)state;
    vpms_traj_t tr;
    wing_traj(&tr);
    vpms_mech_config_t cfg;
    vpms_mech_config_default(&cfg);
    vpms_traj_sample_t s;
    assert_int_equal(vpms_traj_eval(&tr, 0.0, &s), VPMS_OK);

    /* Start with computed A_C = exp(-K_theta) A, U_C = U + dU, R_C = R + dR:
     * the correction must restore the truth, and the run must then be as
     * good as an exact start. */
    const double th[3] = { 2e-3, -1e-3, 3e-3 }, du[3] = { 0.1, -0.2, 0.05 }, dr[3] = { 3.0, -1.0, 2.0 };
    double mth[3], e[3][3], ac[3][3], uc[3], rc[3];
    vpms_v3_scale(th, -1.0, mth);
    vpms_m3_exp(mth, e);
    vpms_m3_mul(CM3(e), CM3(s.a_body_to_ecef), ac);
    vpms_v3_add(s.u_ecef, du, uc);
    vpms_v3_add(s.r_ecef, dr, rc);
    static vpms_mech_t m;
    assert_int_equal(vpms_mech_init(&m, &cfg, rc, uc, CM3(ac)), VPMS_OK);
    assert_int_equal(vpms_mech_correct(&m, th, du, dr), VPMS_OK);
    assert_true(vpms_m3_angle_between(CM3(m.a_body_to_ecef), CM3(s.a_body_to_ecef)) < 1e-15);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(m.u_ecef[i] - s.u_ecef[i]) < 1e-15);
        assert_true(fabs(m.r_ecef[i] - s.r_ecef[i]) < 2e-9);
    }
    errs_t er = { 0, 0, 0 };
    assert_int_equal(vpms_mech_step(&m, s.omega_body, s.n_body), VPMS_OK);
    for (long k = 1; k <= 2000; ++k) {
        assert_int_equal(vpms_traj_eval(&tr, (double)k * m.dt_s, &s), VPMS_OK);
        assert_int_equal(vpms_mech_step(&m, s.omega_body, s.n_body), VPMS_OK);
        measure(&m, &s, &er);
    }
    assert_true(er.pos < 1e-5 && er.att < 1e-7);

    /* Mid-run: a correction theta is a left rotation in ECS. With the same
     * body rates afterwards, A2(t) = exp(K_{R3(u0 (t - tc)) theta}) A1(t). */
    static vpms_mech_t m1, m2;
    run_mech(&tr, 3000, &m1);
    memcpy(&m2, &m1, sizeof m1);
    assert_int_equal(vpms_mech_correct(&m2, th, du, dr), VPMS_OK);
    double want[3][3];
    vpms_m3_exp(th, e);
    vpms_m3_mul(CM3(e), CM3(m1.a_body_to_ecef), want);
    assert_true(vpms_m3_angle_between(CM3(want), CM3(m2.a_body_to_ecef)) < 1e-15);
    assert_true(fabs(m2.u_ecef[1] - (m1.u_ecef[1] - du[1])) < 1e-15);
    const double tc = vpms_mech_time_s(&m1);
    double dv_want[3] = { 0, 0, 0 };
    for (long k = 3001; k <= 4000; ++k) {
        assert_int_equal(vpms_traj_eval(&tr, (double)k * m1.dt_s, &s), VPMS_OK);
        assert_int_equal(vpms_mech_step(&m1, s.omega_body, s.n_body), VPMS_OK);
        assert_int_equal(vpms_mech_step(&m2, s.omega_body, s.n_body), VPMS_OK);
        /* expected velocity parting: int (exp(K_theta(t)) - E) f1 dt */
        double r3k[3][3], thk[3], ek[3][3], rf[3];
        vpms_m3_r3(VPMS_EARTH_RATE_RAD_S * (vpms_mech_time_s(&m1) - tc), r3k);
        vpms_m3_mul_v(CM3(r3k), th, thk);
        vpms_m3_exp(thk, ek);
        vpms_m3_mul_v(CM3(ek), m1.f_ecef, rf);
        for (int i = 0; i < 3; ++i) {
            dv_want[i] += m1.dt_s * (rf[i] - m1.f_ecef[i]);
        }
    }
    double r3[3][3], thr[3];
    vpms_m3_r3(VPMS_EARTH_RATE_RAD_S * (vpms_mech_time_s(&m1) - tc), r3);
    vpms_m3_mul_v(CM3(r3), th, thr);
    vpms_m3_exp(thr, e);
    vpms_m3_mul(CM3(e), CM3(m1.a_body_to_ecef), want);
    assert_true(vpms_m3_angle_between(CM3(want), CM3(m2.a_body_to_ecef)) < 1e-13);
    /* the tilted specific force makes the velocities part; the remainder is
     * Coriolis of dU and the gravity gradient over dR (~1e-5 m/s each) */
    double dv[3], dd[3];
    vpms_v3_sub(m2.u_ecef, m1.u_ecef, dv);
    vpms_v3_add(dv, du, dv);
    vpms_v3_sub(dv, dv_want, dd);
    printf("  correction: velocity parting %.3e m/s, vs tilted-force integral %.1e\n",
           vpms_v3_norm(dv), vpms_v3_norm(dd));
    assert_true(vpms_v3_norm(dv_want) > 1e-2);
    assert_true(vpms_v3_norm(dd) < 1e-4);
}

/* Start-up sequence and determinism. */
static void test_startup_and_repeatability(void **state)
{
    (void)state;
    vpms_traj_t tr;
    wing_traj(&tr);
    vpms_mech_config_t cfg;
    vpms_mech_config_default(&cfg);
    vpms_traj_sample_t s;
    static vpms_mech_t a, b;
    assert_int_equal(vpms_traj_eval(&tr, 0.0, &s), VPMS_OK);
    assert_int_equal(vpms_mech_init(&a, &cfg, s.r_ecef, s.u_ecef, CM3(s.a_body_to_ecef)), VPMS_OK);
    assert_true(a.tick == 0 && a.n_samples == 0);
    assert_int_equal(vpms_mech_step(&a, s.omega_body, s.n_body), VPMS_OK);
    assert_true(a.tick == 0 && a.n_samples == 1); /* the t = 0 sample only primes */
    /* U' at t = 0 is the exact relative acceleration */
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(a.du_ecef[i] - s.du_ecef[i]) < 1e-13);
    }
    assert_int_equal(vpms_traj_eval(&tr, 1e-3, &s), VPMS_OK);
    assert_int_equal(vpms_mech_step(&a, s.omega_body, s.n_body), VPMS_OK);
    assert_true(a.tick == 1 && fabs(vpms_mech_time_s(&a) - 1e-3) < 1e-18);
    /* init from the quaternion gives the same object as from the matrix */
    assert_int_equal(vpms_traj_eval(&tr, 0.0, &s), VPMS_OK);
    assert_int_equal(vpms_mech_init_q(&b, &cfg, s.r_ecef, s.u_ecef, s.q_inertial), VPMS_OK);
    assert_true(vpms_m3_angle_between(CM3(b.a_body_to_ecef), CM3(s.a_body_to_ecef)) < 1e-15);
    /* bit-for-bit repeatable */
    run_mech(&tr, 500, &a);
    run_mech(&tr, 500, &b);
    assert_memory_equal(&a, &b, sizeof a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_traj_vs_numerical),
        cmocka_unit_test(test_traj_base_frame),
        cmocka_unit_test(test_stationary_one_hour),
        cmocka_unit_test(test_coning),
        cmocka_unit_test(test_wing_tip),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_correct),
        cmocka_unit_test(test_startup_and_repeatability),
    };
    return cmocka_run_group_tests_name("mech", tests, NULL, NULL);
}
