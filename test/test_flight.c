/* Issue 12 simulator: composed frames, the flight trajectory and the
 * airframe-relative truth against finite differences of the exact truth; NS
 * rates, latency and stamp jitter. No filter involved. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "sim/flight.h"
#include "sim/scenario.h"
#include "sim/traj.h"
#include "vpms/vmath.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

static sim_scenario_t g_sc;
static sim_preset_t g_p;

typedef int (*eval_fn)(void *ctx, double t, vpms_traj_sample_t *s);

/* 4th-order central difference of the 3-vector field selected by off */
static void fd5(const vpms_traj_sample_t s[5], size_t off, double h, double out[3])
{
    for (int i = 0; i < 3; ++i) {
        const double *a = (const double *)((const char *)&s[0] + off);
        const double *b = (const double *)((const char *)&s[1] + off);
        const double *d = (const double *)((const char *)&s[3] + off);
        const double *e = (const double *)((const char *)&s[4] + off);
        out[i] = (a[i] - 8.0 * b[i] + 8.0 * d[i] - e[i]) / (12.0 * h);
    }
}

/* Checks R' = U, U' = du, A' = A K_w, w' = dw at t by finite differences. */
static void check_sample_fd(eval_fn f, void *ctx, double t, double h, double tol_u,
                            double tol_du, double tol_w, double tol_dw)
{
    vpms_traj_sample_t s[5];
    for (int k = 0; k < 5; ++k) {
        assert_int_equal(f(ctx, t + (double)(k - 2) * h, &s[k]), 0);
    }
    double d[3];
    fd5(s, offsetof(vpms_traj_sample_t, r_ecef), h, d);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(d[i] - s[2].u_ecef[i]) < tol_u);
    }
    fd5(s, offsetof(vpms_traj_sample_t, u_ecef), h, d);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(d[i] - s[2].du_ecef[i]) < tol_du);
    }
    fd5(s, offsetof(vpms_traj_sample_t, omega_rel_body), h, d);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(d[i] - s[2].domega_rel_body[i]) < tol_dw);
    }
    /* A^T A' = K_w */
    double da[3][3], k[3][3];
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            da[r][c] = (s[0].a_body_to_ecef[r][c] - 8.0 * s[1].a_body_to_ecef[r][c] +
                        8.0 * s[3].a_body_to_ecef[r][c] - s[4].a_body_to_ecef[r][c]) /
                       (12.0 * h);
        }
    }
    vpms_m3_tmul((const double (*)[3])s[2].a_body_to_ecef, (const double (*)[3])da, k);
    const double w[3] = {k[2][1], k[0][2], k[1][0]};
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(w[i] - s[2].omega_rel_body[i]) < tol_w);
    }
}

/* a parent with large rotations and a child mounted on it */
typedef struct {
    vpms_traj_t parent, child;
} two_t;

static int eval_child(void *ctx, double t, vpms_traj_sample_t *s)
{
    two_t *c = ctx;
    vpms_traj_sample_t p;
    vpms_status_t st = vpms_traj_eval(&c->parent, t, &p);
    if (st == VPMS_OK) {
        st = vpms_traj_eval_child(&p, &c->child, t, s);
    }
    return (int)st;
}

static int eval_parent(void *ctx, double t, vpms_traj_sample_t *s)
{
    return (int)vpms_traj_eval(&((two_t *)ctx)->parent, t, s);
}

static void test_compose_fd(void **state)
{
    (void)state;
    static two_t c;
    double r0[3], a0[3][3], eye[3][3];
    assert_int_equal(vpms_traj_base_from_geodetic(55.0 * DEG, 37.0 * DEG, 200.0, 1.0, 0.1, -0.2, r0, a0), 0);
    assert_int_equal(vpms_traj_init(&c.parent, r0, (const double (*)[3])a0), 0);
    const double pa[3] = {0.3, -0.2, 0.5}, pb[3] = {0.02, 0.5, -0.1};
    const double ra[3] = {0.4, 0.3, -0.5}, rb[3] = {-0.2, 0.6, 0.1};
    assert_int_equal(vpms_traj_add_pos(&c.parent, pa, 1.3, 0.2), 0);
    assert_int_equal(vpms_traj_add_pos(&c.parent, pb, 0.0, 1.0), 0);
    assert_int_equal(vpms_traj_add_rot(&c.parent, ra, 0.7, 0.4), 0);
    assert_int_equal(vpms_traj_add_rot(&c.parent, rb, 2.1, -1.0), 0);
    c.parent.vel_base[0] = 3.0;
    const double off[3] = {1.5, -0.7, 9.6};
    vpms_m3_identity(eye);
    assert_int_equal(vpms_traj_init(&c.child, off, (const double (*)[3])eye), 0);
    const double ca[3] = {0.01, 0.05, 0.002}, cr[3] = {0.2, -0.1, 0.3};
    assert_int_equal(vpms_traj_add_pos(&c.child, ca, 3.3, 0.5), 0);
    assert_int_equal(vpms_traj_add_rot(&c.child, cr, 4.1, 0.9), 0);
    /* the rotation is large (|eps| up to ~1 rad): the closed-form angular
     * acceleration (dJ_r/dt) is exercised away from its small-angle series */
    for (double t = 0.1; t < 3.0; t += 0.37) {
        check_sample_fd(eval_parent, &c, t, 1e-3, 1e-5, 1e-4, 1e-6, 1e-5);
        check_sample_fd(eval_child, &c, t, 1e-3, 1e-5, 1e-4, 1e-6, 1e-5);
    }
    /* a child with no motion of its own moves rigidly with the parent */
    vpms_traj_sample_t p, s;
    static vpms_traj_t still;
    assert_int_equal(vpms_traj_init(&still, off, (const double (*)[3])eye), 0);
    assert_int_equal(vpms_traj_eval(&c.parent, 1.7, &p), 0);
    assert_int_equal(vpms_traj_eval_child(&p, &still, 1.7, &s), 0);
    double lever[3], wx[3], du[3];
    vpms_m3_mul_v((const double (*)[3])p.a_body_to_ecef, off, lever);
    vpms_v3_cross(p.omega_rel_body, off, wx);
    vpms_m3_mul_v((const double (*)[3])p.a_body_to_ecef, wx, du);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(s.r_ecef[i] - p.r_ecef[i] - lever[i]) < 1e-8);
        assert_true(fabs(s.u_ecef[i] - p.u_ecef[i] - du[i]) < 1e-12);
        assert_true(fabs(s.omega_rel_body[i] - p.omega_rel_body[i]) < 1e-15);
    }
}

static int eval_flight(void *ctx, double t, vpms_traj_sample_t *s)
{
    return (int)sim_flight_eval(ctx, t, s);
}

/* The flight trajectory: derivatives consistent at times in every manoeuvre
 * (turn, pull-up, push-over, roll), the turn's heading change, the pull-up's
 * load factor, the roll back to wings level. */
static void test_flight_fd(void **state)
{
    (void)state;
    static sim_flight_state_t fs;
    assert_int_equal(sim_flight_init(&fs, &sim_flight_default), 0);
    const double ts[] = {1.0, 42.0, 45.3, 60.0, 78.1, 111.0, 114.0, 117.2, 125.0, 151.0, 154.0, 157.5, 200.0, 251.0};
    for (size_t k = 0; k < sizeof ts / sizeof ts[0]; ++k) {
        /* position from the quadrature: its FD vs the closed-form velocity */
        check_sample_fd(eval_flight, &fs, ts[k], 1e-3, 2e-6, 2e-5, 1e-8, 1e-6);
    }
    /* going back in time (older than the knot ring) integrates again */
    vpms_traj_sample_t a, b;
    assert_int_equal(sim_flight_eval(&fs, 250.0, &a), 0);
    assert_int_equal(sim_flight_eval(&fs, 3.0, &b), 0);
    assert_int_equal(sim_flight_eval(&fs, 250.0, &b), 0);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(a.r_ecef[i] - b.r_ecef[i]) < 1e-6);
    }
    /* straight and level at 1 s: speed 200 m/s, specific force ~ g up (ACS Y) */
    assert_int_equal(sim_flight_eval(&fs, 1.0, &a), 0);
    assert_true(fabs(vpms_v3_norm(a.u_ecef) - 200.0) < 1e-9);
    assert_true(fabs(a.n_body[1] - 9.81) < 0.05 && fabs(a.n_body[0]) < 0.05 && fabs(a.n_body[2]) < 0.05);
    /* mid-turn: bank 30 deg, load factor 1/cos 30 = 1.155 along body Y */
    assert_int_equal(sim_flight_eval(&fs, 60.0, &a), 0);
    assert_true(fabs(a.n_body[1] / 9.80 - 1.0 / cos(30.0 * DEG)) < 0.01);
    assert_true(fabs(a.n_body[2]) < 0.05); /* coordinated */
    /* mid pull-up: 2 g */
    assert_int_equal(sim_flight_eval(&fs, 113.0, &a), 0);
    assert_true(fabs(a.n_body[1] / 9.80 - 2.0) < 0.05);
    double n1, dn1, ddn1;
    sim_flight_load(&sim_flight_default, 113.0, &n1, &dn1, &ddn1);
    assert_true(fabs(n1 - 1.0) < 1e-9);
    /* mid-roll: rolling at > 1 rad/s about body X */
    assert_int_equal(sim_flight_eval(&fs, 154.0, &a), 0);
    assert_true(fabs(a.omega_rel_body[0]) > 1.0);
}

/* Fuselage vibration + flex: the NS is the fuselage point O; the truth's
 * airframe-relative rate and acceleration are the derivatives of disp_body1
 * and vel_rel (FD), and differ from eq. 8.2's. */
static void test_rel_truth_fd(void **state)
{
    (void)state;
    g_p = sim_preset_paper;
    g_p.fus.n_sines = 1u;
    g_p.fus.sines[0].freq_hz = 9.0;
    for (int k = 0; k < 3; ++k) {
        g_p.fus.sines[0].ang_amp_rad[k] = 0.5 * DEG;
        g_p.fus.sines[0].lin_amp_m[k] = 1e-3;
        g_p.fus.bb_rot_rms_rad[k] = 0.1 * DEG;
    }
    g_p.fus.bb_terms = 8u;
    g_p.fus.bb_lo_hz = 0.5;
    g_p.fus.bb_hi_hz = 30.0;
    g_p.flex.freq_hz = 5.0;
    g_p.flex.ang_amp_rad[2] = 0.05 * DEG;
    assert_int_equal(sim_scenario_init(&g_sc, &g_p, 3u, 0.1, 1000.0), 0);
    assert_true(g_sc.fus_moving);
    const double h_us = 400.0;
    double max_gap = 0.0;
    for (int64_t t0 = 100000; t0 < 3000000; t0 += 237000) {
        sim_truth_t tr[5];
        for (int k = 0; k < 5; ++k) {
            assert_int_equal(sim_truth_eval(&g_sc, t0 + (int64_t)((k - 2) * h_us), &tr[k]), 0);
        }
        const double h = h_us * 1e-6;
        for (int i = 0; i < 3; ++i) {
            const double dv = (tr[0].disp_body1_m[i] - 8.0 * tr[1].disp_body1_m[i] +
                               8.0 * tr[3].disp_body1_m[i] - tr[4].disp_body1_m[i]) / (12.0 * h);
            const double da = (tr[0].vel_rel_body1_mps[i] - 8.0 * tr[1].vel_rel_body1_mps[i] +
                               8.0 * tr[3].vel_rel_body1_mps[i] - tr[4].vel_rel_body1_mps[i]) /
                              (12.0 * h);
            assert_true(fabs(dv - tr[2].vel_rel_body1_mps[i]) < 3e-5); /* ECS rounding ~1e-9 m / h */
            assert_true(fabs(da - tr[2].acc_rel_body1_mps2[i]) < 1e-4);
            max_gap = fmax(max_gap, fabs(tr[2].vel_rel_body1_mps[i] - tr[2].vel_body1_mps[i]));
        }
        /* the DS measures O1->O2 in the (moving) NS axes */
        const vpms_traj_sample_t *mo, *m1, *m2;
        assert_int_equal(sim_motion(&g_sc, SIM_FUS, t0, &mo), 0);
        assert_int_equal(sim_motion(&g_sc, VPMS_IMU1, t0, &m1), 0);
        assert_int_equal(sim_motion(&g_sc, VPMS_IMU2, t0, &m2), 0);
        double d[3], dn[3];
        vpms_v3_sub(m2->r_ecef, m1->r_ecef, d);
        vpms_m3_tmul_v((const double (*)[3])mo->a_body_to_ecef, d, dn);
        for (int i = 0; i < 3; ++i) {
            assert_true(fabs(dn[i] - tr[2].r_k2_ns_m[i]) < 1e-9);
        }
    }
    /* 0.5 deg at 9 Hz times ~8.5 m: the eq. 8.2 rate differs by > 0.1 m/s */
    assert_true(max_gap > 0.1);
}

/* NS: position fixes at ns_pos_rate_hz (dead-reckoned between), attitude of
 * the vibrating fuselage, stamps with bounded jitter. */
static void test_ns_rates_jitter(void **state)
{
    (void)state;
    g_p = sim_preset_paper;
    g_p.ns_rate_hz = 50u;
    g_p.ns_pos_rate_hz = 10u;
    g_p.ns_jitter_us = 300.0;
    g_p.fus.n_sines = 1u;
    g_p.fus.sines[0].freq_hz = 9.0;
    g_p.fus.sines[0].ang_amp_rad[0] = 0.02 * DEG;
    assert_int_equal(sim_scenario_init(&g_sc, &g_p, 5u, 0.1, 1000.0), 0);
    vpms_ns_sample_t s[10];
    double max_j = 0.0, sum_j2 = 0.0;
    for (int k = 0; k < 10; ++k) {
        const int64_t t = (int64_t)k * 20000;
        assert_int_equal(sim_ns_sample(&g_sc, t, &s[k]), 0);
        const double j = (double)(s[k].t_us - t);
        max_j = fmax(max_j, fabs(j));
        sum_j2 += j * j;
        const vpms_traj_sample_t *mo;
        assert_int_equal(sim_motion(&g_sc, SIM_FUS, t, &mo), 0);
        /* attitude: the fuselage's (no NS attitude error in the paper preset) */
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) {
                assert_true(fabs(s[k].a_ns_to_ecef[r][c] - mo->a_body_to_ecef[r][c]) < 1e-15);
            }
        }
    }
    assert_true(max_j <= 900.0 + 1e-9 && sum_j2 > 0.0);
    /* samples 1-4 repeat fix 0 moved on with its velocity; 5 is a new fix */
    for (int k = 1; k < 5; ++k) {
        for (int i = 0; i < 3; ++i) {
            const double dr = s[0].r_ecef_m[i] + 0.02 * (double)k * s[0].u_ecef_mps[i];
            assert_true(fabs(s[k].r_ecef_m[i] - dr) < 1e-7);
        }
    }
    double d5 = 0.0;
    for (int i = 0; i < 3; ++i) {
        d5 += fabs(s[5].r_ecef_m[i] - s[4].r_ecef_m[i]);
    }
    assert_true(d5 > 1e-4); /* a fresh 1 cm noise draw */
}

/* The parked presets keep their still fuselage: no issue-12 motion. */
static void test_parked_unchanged(void **state)
{
    (void)state;
    assert_int_equal(sim_scenario_init(&g_sc, &sim_preset_paper, 1u, 0.1, 1000.0), 0);
    assert_false(g_sc.fus_moving);
    const vpms_traj_sample_t *mo;
    assert_int_equal(sim_motion(&g_sc, SIM_FUS, 123000, &mo), 0);
    for (int i = 0; i < 3; ++i) {
        assert_true(mo->r_ecef[i] == g_sc.r_o_ecef[i]);
        assert_true(mo->u_ecef[i] == 0.0);
    }
    assert_ptr_equal(sim_preset_find("flight"), &sim_preset_flight);
    vpms_config_t cfg;
    assert_int_equal(sim_scenario_init(&g_sc, &sim_preset_flight, 1u, 0.1, 1000.0), 0);
    sim_scenario_config(&g_sc, VPMS_CLOSED_LOOP, &cfg);
    assert_int_equal(vpms_config_validate(&cfg, NULL), VPMS_OK);
    assert_int_equal(cfg.ns_rate_hz, 50);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_compose_fd),
        cmocka_unit_test(test_flight_fd),
        cmocka_unit_test(test_rel_truth_fd),
        cmocka_unit_test(test_ns_rates_jitter),
        cmocka_unit_test(test_parked_unchanged),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
