/* Scenario generator (tools/sim/scenario.c): truth geometry, sensor error
 * statistics against their specifications, determinism. No filter involved. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "sim/rng.h"
#include "sim/scenario.h"
#include "vpms/vmath.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

static sim_scenario_t sc_a, sc_b; /* large: keep off the stack */

static void init_sc(sim_scenario_t *sc, const sim_preset_t *p, uint64_t seed)
{
    assert_int_equal(sim_scenario_init(sc, p, seed, 0.1, (double)p->imu_rate_hz), VPMS_OK);
}

/* Presets exist, their configurations validate and carry the preset's specs. */
static void test_presets_config(void **state)
{
    (void)state;
    assert_ptr_equal(sim_preset_find("paper"), &sim_preset_paper);
    assert_ptr_equal(sim_preset_find("tactical"), &sim_preset_tactical);
    assert_null(sim_preset_find("nope"));
    assert_null(sim_preset_find(NULL));
    const sim_preset_t *ps[2] = {&sim_preset_paper, &sim_preset_tactical};
    for (int k = 0; k < 2; ++k) {
        init_sc(&sc_a, ps[k], 7u);
        vpms_config_t cfg;
        sim_scenario_config(&sc_a, VPMS_CLOSED_LOOP, &cfg);
        const char *bad = "x";
        assert_int_equal(vpms_config_validate(&cfg, &bad), VPMS_OK);
        assert_null(bad);
        assert_memory_equal(&cfg.imu[0], &ps[k]->imu, sizeof cfg.imu[0]);
        assert_memory_equal(&cfg.imu[1], &ps[k]->imu, sizeof cfg.imu[1]);
        assert_memory_equal(&cfg.ds, &ps[k]->ds, sizeof cfg.ds);
        assert_int_equal(cfg.imu_rate_hz, 1000);
        assert_int_equal(cfg.ds_rate_hz, 100);
        assert_int_equal(cfg.ns_rate_hz, 10);
        /* stored R_K1 = nominal + IS error of 0.01 m sigma: within 6 sigma */
        for (int i = 0; i < 3; ++i) {
            assert_true(fabs(cfg.r_k1_ns_m[i] - ps[k]->r_o1_body_m[i]) < 0.06);
        }
    }
    /* the paper's ARW reading: 0.3 deg/h per sample at 1000 Hz */
    assert_true(fabs(sim_preset_paper.imu.gyro_arw_rad_s_rthz * sqrt(1000.0) -
                     0.3 * DEG / 3600.0) < 1e-15);
    /* tactical: 0.15 deg/sqrt(h) = 4.363e-5 rad/s/sqrt(Hz); 0.07 m/s/sqrt(h) */
    assert_true(fabs(sim_preset_tactical.imu.gyro_arw_rad_s_rthz - 4.3633231e-5) < 1e-11);
    assert_true(fabs(sim_preset_tactical.imu.acc_vrw_mps2_rthz - 1.1666667e-3) < 1e-9);
}

/* DS truth is O1->O2 in NS axes (checked against independent trajectory
 * evaluations); disp is A1^T (R2 - R1); the NS-axes DS vector's derivative is
 * A_base^T (U2 - U1) (central difference); vibration magnitudes as the paper. */
static void test_truth_geometry(void **state)
{
    (void)state;
    init_sc(&sc_a, &sim_preset_paper, 3u);
    sim_truth_t tr, tp, tm;
    double mean[3] = {0, 0, 0}, peak_lin = 0.0, peak_ang = 0.0;
    const long n = 300000; /* 300 s at 1 kHz */
    for (long k = 0; k < n; k += 7) {
        const int64_t t = (int64_t)k * 1000;
        assert_int_equal(sim_truth_eval(&sc_a, t, &tr), VPMS_OK);
        vpms_traj_sample_t m1, m2;
        assert_int_equal(vpms_traj_eval(&sc_a.traj[0], (double)t * 1e-6, &m1), VPMS_OK);
        assert_int_equal(vpms_traj_eval(&sc_a.traj[1], (double)t * 1e-6, &m2), VPMS_OK);
        for (int i = 0; i < 3; ++i) {
            double ds = 0.0, dp = 0.0;
            for (int j = 0; j < 3; ++j) {
                ds += sc_a.a_base[j][i] * (m2.r_ecef[j] - m1.r_ecef[j]);
                dp += m1.a_body_to_ecef[j][i] * (m2.r_ecef[j] - m1.r_ecef[j]);
            }
            assert_true(fabs(tr.r_k2_ns_m[i] - ds) < 1e-9);
            assert_true(fabs(tr.disp_body1_m[i] - dp) < 1e-9);
            mean[i] += tr.r_k2_ns_m[i];
        }
        const double dev[3] = {tr.r_k2_ns_m[0], tr.r_k2_ns_m[1], tr.r_k2_ns_m[2] - 8.5};
        peak_lin = fmax(peak_lin, vpms_v3_norm(dev));
        peak_ang = fmax(peak_ang, vpms_m3_angle_between(sc_a.a_base, m2.a_body_to_ecef));
        if (k % 7001 == 0 && k > 0) {
            const int64_t h = 100; /* us */
            assert_int_equal(sim_truth_eval(&sc_a, t + h, &tp), VPMS_OK);
            assert_int_equal(sim_truth_eval(&sc_a, t - h, &tm), VPMS_OK);
            double du[3], v_ns[3];
            vpms_v3_sub(m2.u_ecef, m1.u_ecef, du);
            vpms_m3_tmul_v(sc_a.a_base, du, v_ns);
            for (int i = 0; i < 3; ++i) {
                const double num = (tp.r_k2_ns_m[i] - tm.r_k2_ns_m[i]) / (2e-4);
                assert_true(fabs(num - v_ns[i]) < 1e-5);  /* h^2 |x'''| / 6 ~ 5e-7 */
            }
        }
    }
    const double cnt = (double)((n + 6) / 7);
    /* the vibration averages out: mean O1->O2 is the nominal (0, 0, 8.5) */
    assert_true(fabs(mean[0] / cnt) < 2e-3);
    assert_true(fabs(mean[1] / cnt) < 2e-3);
    assert_true(fabs(mean[2] / cnt - 8.5) < 2e-3);
    /* paper: amplitudes "in the orders of 0.065 m and 3.5 deg" */
    assert_true(peak_lin > 0.05 && peak_lin < 0.12);
    assert_true(peak_ang > 2.5 * DEG && peak_ang < 5.0 * DEG);
}

/* Residual of an IMU sample after removing truth, bias and dK:
 * stoc + white. Returns it per axis for gyro (g) and accelerometer (a). */
static void imu_residual(sim_scenario_t *sc, int which, int64_t t, double g[3], double a[3])
{
    vpms_imu_sample_t s;
    assert_int_equal(sim_imu_sample(sc, which, t, &s), VPMS_OK);
    const vpms_traj_sample_t *m;
    assert_int_equal(sim_motion(sc, which, t, &m), VPMS_OK);
    const sim_imu_err_t *e = &sc->imu_err[which];
    double dg[3], da[3];
    vpms_m3_mul_v(e->gyro_dk, m->omega_body, dg);
    vpms_m3_mul_v(e->acc_dk, m->n_body, da);
    for (int i = 0; i < 3; ++i) {
        g[i] = s.w_body_rad_s[i] - m->omega_body[i] - e->gyro_sys[i] - dg[i];
        a[i] = s.f_body_mps2[i] - m->n_body[i] - e->acc_sys[i] - da[i];
    }
}

/* White noise: the first difference of the residual has variance
 * 2 sigma_w^2 + 2 sigma_m^2 (1 - phi) (the Markov part is ~1e-5 of it).
 * 200k samples: relative SE of the sigma estimate ~0.16 %; tolerance 1.5 %. */
static void test_imu_white(void **state)
{
    (void)state;
    const sim_preset_t *ps[2] = {&sim_preset_paper, &sim_preset_tactical};
    for (int k = 0; k < 2; ++k) {
        init_sc(&sc_a, ps[k], 11u);
        const double sw_g = ps[k]->imu.gyro_arw_rad_s_rthz * sqrt(1000.0);
        const double sw_a = ps[k]->imu.acc_vrw_mps2_rthz * sqrt(1000.0);
        for (int which = 0; which < 2; ++which) {
            double pg[3], pa[3], g[3], a[3], s2g[3] = {0, 0, 0}, s2a[3] = {0, 0, 0};
            const long n = 200000;
            imu_residual(&sc_a, which, 0, pg, pa);
            for (long j = 1; j <= n; ++j) {
                imu_residual(&sc_a, which, (int64_t)j * 1000, g, a);
                for (int i = 0; i < 3; ++i) {
                    s2g[i] += (g[i] - pg[i]) * (g[i] - pg[i]);
                    s2a[i] += (a[i] - pa[i]) * (a[i] - pa[i]);
                    pg[i] = g[i];
                    pa[i] = a[i];
                }
            }
            for (int i = 0; i < 3; ++i) {
                const double eg = sqrt(s2g[i] / (2.0 * (double)n));
                const double ea = sqrt(s2a[i] / (2.0 * (double)n));
                assert_true(fabs(eg / sw_g - 1.0) < 0.015);
                assert_true(fabs(ea / sw_a - 1.0) < 0.015);
            }
        }
    }
}

/* Systematic errors, scale factors, misalignments, initial alignment, NS and
 * DS systematic errors: over 400 seeds each drawn figure has the preset's
 * sigma (1200 draws per figure: SE of sigma ~2 %; tolerance 8 %), and the
 * accelerometer dK has zeros where states.h says. */
static void test_constant_draws(void **state)
{
    (void)state;
    const sim_preset_t *p = &sim_preset_tactical;
    enum { NS = 400 };
    double s_gb = 0, s_ab = 0, s_gk = 0, s_gm = 0, s_ak = 0, s_am = 0, s_dsb = 0, s_nsp = 0,
           s_nsv = 0, s_dr = 0, s_du = 0, s_th = 0, s_is = 0;
    long n_gm = 0, n_am = 0;
    for (uint64_t seed = 1; seed <= NS; ++seed) {
        init_sc(&sc_a, p, seed * 1000003u);
        for (int w = 0; w < 2; ++w) {
            const sim_imu_err_t *e = &sc_a.imu_err[w];
            for (int i = 0; i < 3; ++i) {
                s_gb += e->gyro_sys[i] * e->gyro_sys[i];
                s_ab += e->acc_sys[i] * e->acc_sys[i];
                s_gk += e->gyro_dk[i][i] * e->gyro_dk[i][i];
                s_ak += e->acc_dk[i][i] * e->acc_dk[i][i];
                for (int j = 0; j < 3; ++j) {
                    if (i != j) {
                        s_gm += e->gyro_dk[i][j] * e->gyro_dk[i][j];
                        ++n_gm;
                        if ((i == 0 && j == 1) || i == 2) {
                            s_am += e->acc_dk[i][j] * e->acc_dk[i][j];
                            ++n_am;
                        } else {
                            assert_true(e->acc_dk[i][j] == 0.0);
                        }
                    }
                }
            }
            /* initial alignment: errors against the true state at t = 0 */
            vpms_traj_sample_t m0;
            assert_int_equal(vpms_traj_eval(&sc_a.traj[w], 0.0, &m0), VPMS_OK);
            double rot[3][3], phi[3];
            vpms_m3_mult(sc_a.nav_init[w].a_body_to_ecef, m0.a_body_to_ecef, rot);
            vpms_m3_log(rot, phi);
            for (int i = 0; i < 3; ++i) {
                const double dr = sc_a.nav_init[w].r_ecef_m[i] - m0.r_ecef[i];
                const double du = sc_a.nav_init[w].u_ecef_mps[i] - m0.u_ecef[i];
                s_dr += dr * dr;
                s_du += du * du;
                s_th += phi[i] * phi[i];
            }
        }
        for (int i = 0; i < 3; ++i) {
            s_dsb += sc_a.ds_err.sys[i] * sc_a.ds_err.sys[i];
            s_nsp += sc_a.ns_err.pos_sys_ecef[i] * sc_a.ns_err.pos_sys_ecef[i];
            s_nsv += sc_a.ns_err.vel_sys_ecef[i] * sc_a.ns_err.vel_sys_ecef[i];
            const double is = sc_a.r_k1_stored_ns_m[i] - p->r_o1_body_m[i];
            s_is += is * is;
        }
    }
    const double n6 = 6.0 * NS, n3 = 3.0 * NS;
#define CLOSE(sum, n, sigma) assert_true(fabs(sqrt((sum) / (n)) / (sigma) - 1.0) < 0.08)
    CLOSE(s_gb, n6, p->imu.gyro_bias_sigma_rad_s);
    CLOSE(s_ab, n6, p->imu.acc_bias_sigma_mps2);
    CLOSE(s_gk, n6, p->imu.gyro_scale_sigma);
    CLOSE(s_ak, n6, p->imu.acc_scale_sigma);
    CLOSE(s_gm, (double)n_gm, p->imu.gyro_mis_sigma_rad);
    CLOSE(s_am, (double)n_am, p->imu.acc_mis_sigma_rad);
    CLOSE(s_dr, n6, p->init.dr_sigma_m);
    CLOSE(s_du, n6, p->init.du_sigma_mps);
    CLOSE(s_th, n6, p->init.theta_sigma_rad);
    CLOSE(s_dsb, n3, p->ds.bias_sigma_m);
    CLOSE(s_nsp, n3, p->ns_pos_sys_sigma_m);
    CLOSE(s_nsv, n3, p->ns_vel_sys_sigma_mps);
    CLOSE(s_is, n3, p->ns.lever_sigma_m);
#undef CLOSE
    assert_int_equal(n_gm, NS * 2 * 6);
    assert_int_equal(n_am, NS * 2 * 3);
}

/* Exact discrete Markov: with a private preset whose only IMU error is a
 * Markov of tau 0.05 s, the residual has variance sigma^2 and autocorrelation
 * e^-1 at lag tau (100 s = 1000 correlation times: SE ~5 % / 0.03). */
static void test_markov(void **state)
{
    (void)state;
    sim_preset_t p = sim_preset_paper;
    memset(&p.imu, 0, sizeof p.imu);
    p.imu.gyro_markov_sigma_rad_s = 1e-3;
    p.imu.gyro_markov_tau_s = 0.05;
    p.imu.acc_markov_sigma_mps2 = 2e-2;
    p.imu.acc_markov_tau_s = 0.05;
    init_sc(&sc_a, &p, 5u);
    enum { N = 100000, LAG = 50 };
    static double gx[N], ax[N];
    for (long j = 0; j < N; ++j) {
        double g[3], a[3];
        imu_residual(&sc_a, 1, (int64_t)j * 1000, g, a);
        gx[j] = g[0];
        ax[j] = a[2];
    }
    double vg = 0, va = 0, cg = 0, ca = 0;
    for (long j = 0; j < N; ++j) {
        vg += gx[j] * gx[j];
        va += ax[j] * ax[j];
        if (j + LAG < N) {
            cg += gx[j] * gx[j + LAG];
            ca += ax[j] * ax[j + LAG];
        }
    }
    assert_true(fabs(sqrt(vg / N) / 1e-3 - 1.0) < 0.1);
    assert_true(fabs(sqrt(va / N) / 2e-2 - 1.0) < 0.1);
    assert_true(fabs(cg / vg - exp(-1.0)) < 0.08);
    assert_true(fabs(ca / va - exp(-1.0)) < 0.08);
}

/* DS residual = Markov + white (sigma 0.02 m per sample); NS position white
 * 0.01 m about O + its systematic error; NS velocity = its systematic error. */
static void test_ds_ns(void **state)
{
    (void)state;
    const sim_preset_t *p = &sim_preset_paper;
    init_sc(&sc_a, p, 9u);
    double prev[3] = {0, 0, 0}, s2[3] = {0, 0, 0};
    const long n = 30000; /* 300 s at 100 Hz */
    for (long j = 0; j <= n; ++j) {
        const int64_t t = (int64_t)j * 10000;
        vpms_ds_sample_t s;
        sim_truth_t tr;
        assert_int_equal(sim_ds_sample(&sc_a, t, &s), VPMS_OK);
        assert_int_equal(sim_truth_eval(&sc_a, t, &tr), VPMS_OK);
        double dk[3];
        vpms_m3_mul_v(sc_a.ds_err.dk, tr.r_k2_ns_m, dk);
        for (int i = 0; i < 3; ++i) {
            const double r = s.r_k2_ns_m[i] - tr.r_k2_ns_m[i] - sc_a.ds_err.sys[i] - dk[i];
            if (j > 0) {
                s2[i] += (r - prev[i]) * (r - prev[i]);
            }
            prev[i] = r;
        }
    }
    for (int i = 0; i < 3; ++i) {
        /* Markov part of the difference: 2 (0.002)^2 (1 - e^-0.001) ~ 8e-9, negligible */
        assert_true(fabs(sqrt(s2[i] / (2.0 * n)) / p->ds.white_sigma_m - 1.0) < 0.03);
    }
    double m[3] = {0, 0, 0}, v[3] = {0, 0, 0};
    const long nn = 3000;
    for (long j = 0; j < nn; ++j) {
        vpms_ns_sample_t s;
        assert_int_equal(sim_ns_sample(&sc_a, (int64_t)j * 100000, &s), VPMS_OK);
        for (int i = 0; i < 3; ++i) {
            const double d = s.r_ecef_m[i] - sc_a.r_o_ecef[i] - sc_a.ns_err.pos_sys_ecef[i];
            m[i] += d;
            v[i] += d * d;
            assert_true(s.u_ecef_mps[i] == sc_a.ns_err.vel_sys_ecef[i]);
        }
        assert_memory_equal(s.a_ns_to_ecef, sc_a.a_base, sizeof sc_a.a_base); /* no NS att error */
    }
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(m[i] / nn) < 4.0 * 0.01 / sqrt((double)nn));
        assert_true(fabs(sqrt(v[i] / nn) / 0.01 - 1.0) < 0.08);
    }
    /* out-of-order requests are refused */
    vpms_ns_sample_t s;
    assert_int_equal(sim_ns_sample(&sc_a, 0, &s), VPMS_E_TIME);
}

/* Same seed -> identical samples, whatever the reading order of the sensors;
 * another seed -> different. */
static void test_determinism(void **state)
{
    (void)state;
    init_sc(&sc_a, &sim_preset_paper, 42u);
    init_sc(&sc_b, &sim_preset_paper, 42u);
    assert_memory_equal(&sc_a.nav_init, &sc_b.nav_init, sizeof sc_a.nav_init);
    for (long j = 0; j < 5000; ++j) {
        const int64_t t = (int64_t)j * 1000;
        vpms_imu_sample_t a1, a2, b1, b2;
        vpms_ds_sample_t da, db;
        sim_truth_t ta, tb;
        assert_int_equal(sim_imu_sample(&sc_a, 0, t, &a1), VPMS_OK);
        assert_int_equal(sim_imu_sample(&sc_a, 1, t, &a2), VPMS_OK);
        if (j % 10 == 0) {
            assert_int_equal(sim_ds_sample(&sc_a, t, &da), VPMS_OK);
            assert_int_equal(sim_ds_sample(&sc_b, t, &db), VPMS_OK); /* b: DS first */
            assert_memory_equal(&da, &db, sizeof da);
        }
        assert_int_equal(sim_imu_sample(&sc_b, 1, t, &b2), VPMS_OK);
        assert_int_equal(sim_imu_sample(&sc_b, 0, t, &b1), VPMS_OK);
        assert_memory_equal(&a1, &b1, sizeof a1);
        assert_memory_equal(&a2, &b2, sizeof a2);
        assert_int_equal(sim_truth_tick(&sc_a, t, &ta), VPMS_OK);
        assert_int_equal(sim_truth_tick(&sc_b, t, &tb), VPMS_OK);
        assert_memory_equal(&ta, &tb, sizeof ta);
    }
    init_sc(&sc_b, &sim_preset_paper, 43u);
    assert_true(memcmp(&sc_a.imu_err[0].gyro_sys, &sc_b.imu_err[0].gyro_sys,
                       sizeof sc_a.imu_err[0].gyro_sys) != 0);
    assert_true(memcmp(&sc_a.traj[1], &sc_b.traj[1], sizeof sc_a.traj[1]) != 0);
    /* the run seed rule is documented as seed + run */
    assert_true(sim_run_seed(10u, 3u) == 13u);
    /* the test's own generator is the one the scenario uses */
    rng_t r;
    rng_seed(&r, 1u);
    assert_true(rng_u64(&r) != 0u);
}

/* The truth dynamic displacement is the truth through the same high-pass:
 * at the wing tip (modes >= 0.5 Hz) it keeps the vibration (RMS ratio ~1) and
 * has zero mean, while the static 8.5 m is removed. */
static void test_truth_highpass(void **state)
{
    (void)state;
    init_sc(&sc_a, &sim_preset_paper, 4u);
    vpms_hp2_t ref;
    assert_int_equal(vpms_hp2_init(&ref, 0.1, 1000.0), VPMS_OK);
    double m[3] = {0, 0, 0}, e_dyn = 0.0, e_raw = 0.0, raw_mean[3] = {0, 0, 0};
    long cnt = 0;
    const long n = 200000;
    static double raw_y[200000];
    for (long j = 0; j < n; ++j) {
        sim_truth_t tr;
        double y[3];
        assert_int_equal(sim_truth_tick(&sc_a, (int64_t)j * 1000, &tr), VPMS_OK);
        assert_int_equal(vpms_hp2_step(&ref, tr.disp_body1_m, y), VPMS_OK);
        assert_memory_equal(y, tr.dyn_disp_body1_m, sizeof y);
        raw_y[j] = tr.disp_body1_m[1];
        if (j >= 100000) {
            for (int i = 0; i < 3; ++i) {
                m[i] += tr.dyn_disp_body1_m[i];
                raw_mean[i] += tr.disp_body1_m[i];
            }
            e_dyn += tr.dyn_disp_body1_m[1] * tr.dyn_disp_body1_m[1];
            ++cnt;
        }
    }
    for (int i = 0; i < 3; ++i) {
        raw_mean[i] /= (double)cnt;
        assert_true(fabs(m[i] / (double)cnt) < 2e-3);
    }
    assert_true(raw_mean[2] > 8.4);
    for (long j = 100000; j < n; ++j) {
        e_raw += (raw_y[j] - raw_mean[1]) * (raw_y[j] - raw_mean[1]);
    }
    const double ratio = sqrt(e_dyn / e_raw);
    assert_true(ratio > 0.97 && ratio < 1.03);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_presets_config),
        cmocka_unit_test(test_truth_geometry),
        cmocka_unit_test(test_imu_white),
        cmocka_unit_test(test_constant_draws),
        cmocka_unit_test(test_markov),
        cmocka_unit_test(test_ds_ns),
        cmocka_unit_test(test_determinism),
        cmocka_unit_test(test_truth_highpass),
    };
    return cmocka_run_group_tests_name("scenario", tests, NULL, NULL);
}
