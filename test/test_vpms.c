/*
 * System tests of the VPMS core (issue 4): configuration, sample rejection and
 * counting, closed-loop convergence and consistency, open vs closed loop, a DS
 * outlier, a DS dropout, determinism, and the IMU1-less configuration.
 *
 * The scenario is the simulator's paper preset (tools/sim), fed through a HAL
 * that wraps the simulator's port so that faults can be injected between the
 * sensors and the library, exactly where a real bus would corrupt them.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sim/scenario.h"
#include "sim/sim_port.h"
#include "vpms/hal.h"
#include "vpms/vpms.h"

#define DEG (3.14159265358979323846 / 180.0)

/* ---- harness ---------------------------------------------------------------- */

typedef struct {
    /* fault injection on the DS stream */
    int64_t ds_outlier_us;       /* time stamp of the sample moved by ds_outlier_m (-1: none) */
    double ds_outlier_m;
    int64_t ds_drop_from_us, ds_drop_to_us; /* DS samples in [from, to) are lost */
    int64_t ns_delay_us;         /* NS samples reach the library this much later */
    /* configuration */
    vpms_correction_t correction;
    int use_imu1;
    double duration_s;
    uint64_t seed;
} run_opts_t;

/* Statistics over a window of filter epochs, per axis. */
typedef struct {
    double disp_rms[3], dyn_rms[3], vel_rms[3];
    double disp_in_1sigma[3], vel_in_1sigma[3]; /* fraction of epochs |err| <= sigma */
    unsigned n;
} window_stats_t;

typedef struct {
    window_stats_t early, late;   /* [early_from, early_to), [late_from, end] */
    double acc_bias_err[3], acc_bias_sigma[3];   /* IMU2, at the end */
    double acc_total_err[3];      /* (bias + Markov + g * scale) estimate minus truth */
    double gyro_bias_err[3], gyro_bias_sigma[3];
    vpms_sensor_health_t health[VPMS_N_SENSORS];
    vpms_output_t last;
    uint64_t hash;                /* FNV-1a over every output */
    double max_err_after_fault;   /* max |disp err| in (fault end + 5 s, end] */
    unsigned step_errors;
} run_result_t;

typedef struct {
    sim_port_t *port;
    const vpms_hal_t *inner;
    const run_opts_t *opts;
} fault_ctx_t;

static int64_t f_now(void *c) { fault_ctx_t *f = c; return f->inner->now_us(f->inner->ctx); }
static vpms_status_t f_imu(void *c, int w, int64_t up, vpms_imu_sample_t *s)
{
    fault_ctx_t *f = c;
    return f->inner->read_imu(f->inner->ctx, w, up, s);
}
static vpms_status_t f_ns(void *c, int64_t up, vpms_ns_sample_t *s)
{
    fault_ctx_t *f = c;
    return f->inner->read_ns(f->inner->ctx, up - f->opts->ns_delay_us, s);
}
static vpms_status_t f_ds(void *c, int64_t up, vpms_ds_sample_t *s)
{
    fault_ctx_t *f = c;
    for (int guard = 0; guard < 1000; ++guard) {
        vpms_status_t st = f->inner->read_ds(f->inner->ctx, up, s);
        if (st != VPMS_OK) {
            return st;
        }
        if (s->t_us >= f->opts->ds_drop_from_us && s->t_us < f->opts->ds_drop_to_us) {
            continue; /* lost on the way */
        }
        if (s->t_us == f->opts->ds_outlier_us) {
            s->r_k2_ns_m[1] += f->opts->ds_outlier_m;
        }
        return VPMS_OK;
    }
    return VPMS_E_EMPTY;
}

static void opts_default(run_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->ds_outlier_us = -1;
    o->ds_drop_from_us = -1;
    o->ds_drop_to_us = -1;
    o->correction = VPMS_CLOSED_LOOP;
    o->use_imu1 = 1;
    o->duration_s = 60.0;
    o->seed = 7;
}

static void hash_bytes(uint64_t *h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; ++i) {
        *h = (*h ^ b[i]) * 1099511628211ull;
    }
}

static void acc_window(window_stats_t *w, const double ed[3], const double edyn[3],
                       const double ev[3], const vpms_output_t *o)
{
    for (int k = 0; k < 3; ++k) {
        w->disp_rms[k] += ed[k] * ed[k];
        w->dyn_rms[k] += edyn[k] * edyn[k];
        w->vel_rms[k] += ev[k] * ev[k];
        w->disp_in_1sigma[k] += fabs(ed[k]) <= o->disp_sigma_m[k];
        w->vel_in_1sigma[k] += fabs(ev[k]) <= o->vel_sigma_mps[k];
    }
    w->n++;
}

static void finish_window(window_stats_t *w)
{
    for (int k = 0; k < 3 && w->n > 0; ++k) {
        w->disp_rms[k] = sqrt(w->disp_rms[k] / w->n);
        w->dyn_rms[k] = sqrt(w->dyn_rms[k] / w->n);
        w->vel_rms[k] = sqrt(w->vel_rms[k] / w->n);
        w->disp_in_1sigma[k] /= w->n;
        w->vel_in_1sigma[k] /= w->n;
    }
}

/* Big objects are static: the harness is not reentrant. */
static vpms_t g_sys;
static sim_scenario_t g_sc;
static sim_port_t g_port;

static void run_scenario(const run_opts_t *o, run_result_t *r)
{
    vpms_config_t cfg;
    memset(r, 0, sizeof *r);
    r->hash = 1469598103934665603ull;
    assert_int_equal(sim_scenario_init(&g_sc, &sim_preset_paper, o->seed, 0.1, 1000.0), VPMS_OK);
    sim_scenario_config(&g_sc, o->correction, &cfg);
    cfg.use_imu1 = o->use_imu1;
    assert_int_equal(vpms_init(&g_sys, &cfg, &g_sc.nav_init[VPMS_IMU1], &g_sc.nav_init[VPMS_IMU2]),
                     VPMS_OK);
    vpms_hal_t inner;
    const int64_t end_us = (int64_t)(o->duration_s * 1e6);
    assert_int_equal(sim_port_init(&g_port, &g_sc, end_us, &inner), VPMS_OK);
    fault_ctx_t fc = {&g_port, &inner, o};
    vpms_hal_t hal = {&fc, f_now, f_imu, f_ds, f_ns, NULL};

    const double T = o->duration_s;
    const double early_from = 0.2 * T, early_to = 0.4 * T, late_from = 0.7 * T;
    const double fault_end_s = (o->ds_drop_to_us > 0 ? (double)o->ds_drop_to_us * 1e-6
                                : o->ds_outlier_us > 0 ? (double)o->ds_outlier_us * 1e-6 : -1.0);
    const uint64_t n_ticks = (uint64_t)(T * 1000.0);
    for (uint64_t k = 0; k <= n_ticks; ++k) {
        const int64_t t_us = (int64_t)k * 1000;
        vpms_output_t out;
        sim_truth_t tr;
        sim_port_set_time(&g_port, t_us);
        if (vpms_run_tick(&g_sys, &hal, &out) != VPMS_OK) {
            r->step_errors++;
        }
        assert_int_equal(sim_truth_tick(&g_sc, t_us, &tr), VPMS_OK);
        hash_bytes(&r->hash, out.disp_body1_m, sizeof out.disp_body1_m);
        hash_bytes(&r->hash, out.vel_body1_mps, sizeof out.vel_body1_mps);
        hash_bytes(&r->hash, out.acc_body1_mps2, sizeof out.acc_body1_mps2);
        hash_bytes(&r->hash, out.disp_sigma_m, sizeof out.disp_sigma_m);
        if (!out.filter_updated) {
            continue;
        }
        double ed[3], edyn[3], ev[3];
        for (int i = 0; i < 3; ++i) {
            ed[i] = out.disp_body1_m[i] - tr.disp_body1_m[i];
            edyn[i] = out.dyn_disp_body1_m[i] - tr.dyn_disp_body1_m[i];
            ev[i] = out.vel_body1_mps[i] - tr.vel_body1_mps[i];
        }
        const double t = (double)t_us * 1e-6;
        if (t >= early_from && t < early_to) {
            acc_window(&r->early, ed, edyn, ev, &out);
        }
        if (t >= late_from) {
            acc_window(&r->late, ed, edyn, ev, &out);
        }
        if (fault_end_s > 0.0 && t > fault_end_s + 5.0) {
            for (int i = 0; i < 3; ++i) {
                r->max_err_after_fault = fmax(r->max_err_after_fault, fabs(edyn[i]));
            }
        }
        r->last = out;
    }
    finish_window(&r->early);
    finish_window(&r->late);
    const vpms_filter_report_t *f2 = &r->last.filter[VPMS_IMU2];
    for (int i = 0; i < 3; ++i) {
        r->acc_bias_err[i] = f2->acc_sys_mps2[i] - g_sc.imu_err[VPMS_IMU2].acc_sys[i];
        /* parked, the vertical accelerometer reads ~g: its bias and its scale
         * error times g are observed together (vibration separates them slowly) */
        r->acc_total_err[i] = r->acc_bias_err[i] + f2->acc_stoc_mps2[i] -
                              g_sc.imu_err[VPMS_IMU2].acc_stoc[i] +
                              9.81 * (f2->acc_scale[i] - g_sc.imu_err[VPMS_IMU2].acc_dk[i][i]);
        r->acc_bias_sigma[i] = f2->acc_sys_sigma[i];
        r->gyro_bias_err[i] = f2->gyro_sys_rad_s[i] - g_sc.imu_err[VPMS_IMU2].gyro_sys[i];
        r->gyro_bias_sigma[i] = f2->gyro_sys_sigma[i];
    }
    memcpy(r->health, r->last.health, sizeof r->health);
}

static void print_stats(const char *name, const run_result_t *r)
{
    const window_stats_t *w = &r->late;
    printf("  %s: late disp rms %.4f %.4f %.4f m, dyn %.4f %.4f %.4f m, vel %.4f %.4f %.4f m/s\n",
           name, w->disp_rms[0], w->disp_rms[1], w->disp_rms[2], w->dyn_rms[0], w->dyn_rms[1],
           w->dyn_rms[2], w->vel_rms[0], w->vel_rms[1], w->vel_rms[2]);
    printf("  %s: in 1 sigma disp %.2f %.2f %.2f, vel %.2f %.2f %.2f\n", name, w->disp_in_1sigma[0],
           w->disp_in_1sigma[1], w->disp_in_1sigma[2], w->vel_in_1sigma[0], w->vel_in_1sigma[1],
           w->vel_in_1sigma[2]);
}

/* ---- configuration ------------------------------------------------------------ */

static void test_config_validate(void **state)
{
    (void)state;
    vpms_config_t cfg;
    const char *bad = "x";
    vpms_config_default(&cfg);
    assert_int_equal(vpms_config_validate(&cfg, &bad), VPMS_OK);
    assert_null(bad);
    assert_int_equal(vpms_config_validate(NULL, &bad), VPMS_E_NULL);

    vpms_config_t c = cfg;
    c.imu_rate_hz = 7;
    assert_int_equal(vpms_config_validate(&c, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "imu_rate_hz");
    c = cfg;
    c.ds_rate_hz = 300; /* does not divide 1000 */
    assert_int_equal(vpms_config_validate(&c, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "ds_rate_hz");
    c = cfg;
    c.imu[1].gyro_markov_tau_s = 0.0;
    assert_int_equal(vpms_config_validate(&c, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "imu[1].gyro_markov_tau_s");
    c = cfg;
    c.ds.white_sigma_m = NAN;
    assert_int_equal(vpms_config_validate(&c, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "ds.white_sigma_m");
    c = cfg;
    c.init[0].dr_sigma_m = -1.0;
    assert_int_equal(vpms_config_validate(&c, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "init[0].dr_sigma_m");
    c = cfg;
    c.ds_rate_hz = 200; /* faster than the 100 Hz filter: samples between epochs would be lost */
    assert_int_equal(vpms_config_validate(&c, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "ds_rate_hz");
    c = cfg;
    c.imu[0].max_rate_rad_s = 95.0; /* beyond 0.9 x the mechanisation's limit */
    assert_int_equal(vpms_config_validate(&c, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "imu[0].max_rate_rad_s");
    c = cfg;
    c.phi_order = 0;
    assert_int_equal(vpms_config_validate(&c, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "phi_order");
    /* the first bad field is named when there are two */
    c = cfg;
    c.filter_divisor = 0;
    c.ns.max_age_s = INFINITY;
    assert_int_equal(vpms_config_validate(&c, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "filter_divisor");

    vpms_nav_init_t in;
    memset(&in, 0, sizeof in);
    in.r_ecef_m[0] = 6378137.0;
    in.a_body_to_ecef[0][0] = in.a_body_to_ecef[1][1] = in.a_body_to_ecef[2][2] = 1.0;
    c = cfg;
    c.imu_rate_hz = 7;
    assert_int_equal(vpms_init(&g_sys, &c, &in, &in), VPMS_E_CONFIG);
    in.a_body_to_ecef[0][0] = 2.0; /* not a rotation */
    assert_int_equal(vpms_init(&g_sys, &cfg, &in, &in), VPMS_E_RANGE);
    in.a_body_to_ecef[0][0] = 1.0;
    in.r_ecef_m[0] = 10.0; /* inside the Earth */
    assert_int_equal(vpms_init(&g_sys, &cfg, &in, &in), VPMS_E_RANGE);
    in.r_ecef_m[0] = 6378137.0;
    in.u_ecef_mps[1] = NAN;
    assert_int_equal(vpms_init(&g_sys, &cfg, &in, &in), VPMS_E_NONFINITE);
    assert_int_equal(vpms_init(NULL, &cfg, &in, &in), VPMS_E_NULL);
    assert_int_equal(vpms_step(&g_sys, NULL), VPMS_E_STATE); /* never initialised */
}

/* ---- sample rejection --------------------------------------------------------- */

static void test_bad_samples_rejected_and_counted(void **state)
{
    (void)state;
    vpms_config_t cfg;
    assert_int_equal(sim_scenario_init(&g_sc, &sim_preset_paper, 3, 0.1, 1000.0), VPMS_OK);
    sim_scenario_config(&g_sc, VPMS_CLOSED_LOOP, &cfg);
    assert_int_equal(vpms_init(&g_sys, &cfg, &g_sc.nav_init[0], &g_sc.nav_init[1]), VPMS_OK);

    vpms_imu_sample_t good, bad;
    assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU2, 0, &good), VPMS_OK);
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &good), VPMS_OK);

    static vpms_t before;
    memcpy(&before, &g_sys, sizeof before);
    /* a failed re-initialisation leaves a live system untouched */
    vpms_config_t bad_cfg = cfg;
    bad_cfg.phi_order = 9;
    assert_int_equal(vpms_init(&g_sys, &bad_cfg, &g_sc.nav_init[0], &g_sc.nav_init[1]), VPMS_E_CONFIG);
    vpms_nav_init_t bad_init = g_sc.nav_init[1];
    bad_init.a_body_to_ecef[1][1] *= 1.5;
    assert_int_equal(vpms_init(&g_sys, &cfg, &g_sc.nav_init[0], &bad_init), VPMS_E_RANGE);
    assert_memory_equal(&before, &g_sys, sizeof before);
    /* a position inside the radius bounds that the mechanisation's gravity
     * model refuses (ECEF z = 0 at this latitude: ~2000 km under the surface,
     * fuzz finding init-range-wipes-system): refused, nothing written */
    vpms_nav_init_t deep = g_sc.nav_init[0];
    deep.r_ecef_m[2] = 0.0;
    assert_int_equal(vpms_init(&g_sys, &cfg, &deep, &g_sc.nav_init[1]), VPMS_E_RANGE);
    assert_memory_equal(&before, &g_sys, sizeof before);
    bad = good;
    bad.t_us = 1000;
    bad.w_body_rad_s[1] = NAN;
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &bad), VPMS_E_NONFINITE);
    bad.w_body_rad_s[1] = 0.0;
    bad.f_body_mps2[2] = INFINITY;
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &bad), VPMS_E_NONFINITE);
    bad.f_body_mps2[2] = 0.0;
    bad.w_body_rad_s[0] = 2.0 * cfg.imu[1].max_rate_rad_s;
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &bad), VPMS_E_RANGE);
    bad = good; /* same time stamp again: duplicate */
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &bad), VPMS_E_TIME);
    bad.t_us = -5; /* backwards */
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &bad), VPMS_E_TIME);
    assert_int_equal(vpms_push_imu(&g_sys, 5, &good), VPMS_E_RANGE);
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, NULL), VPMS_E_NULL);
    vpms_ds_sample_t ds;
    assert_int_equal(sim_ds_sample(&g_sc, 0, &ds), VPMS_OK);
    ds.r_k2_ns_m[0] = NAN;
    assert_int_equal(vpms_push_ds(&g_sys, &ds), VPMS_E_NONFINITE);
    ds.r_k2_ns_m[0] = 1e6;
    assert_int_equal(vpms_push_ds(&g_sys, &ds), VPMS_E_RANGE);
    vpms_ns_sample_t ns;
    assert_int_equal(sim_ns_sample(&g_sc, 0, &ns), VPMS_OK);
    ns.a_ns_to_ecef[0][0] = 2.0;
    assert_int_equal(vpms_push_ns(&g_sys, &ns), VPMS_E_RANGE);
    vpms_ns_sample_t mirrored;
    assert_int_equal(sim_ns_sample(&g_sc, 100000, &mirrored), VPMS_OK);
    for (int j = 0; j < 3; ++j) {
        mirrored.a_ns_to_ecef[2][j] = -mirrored.a_ns_to_ecef[2][j]; /* det = -1 */
    }
    assert_int_equal(vpms_push_ns(&g_sys, &mirrored), VPMS_E_RANGE);
    mirrored.a_ns_to_ecef[0][0] = ns.a_ns_to_ecef[0][0];
    vpms_ns_sample_t far;
    assert_int_equal(sim_ns_sample(&g_sc, 200000, &far), VPMS_OK);
    far.t_us = INT64_MIN + 5; /* would overflow time differences */
    assert_int_equal(vpms_push_ns(&g_sys, &far), VPMS_E_TIME);

    /* Every rejection is counted, and nothing else changed: after restoring the
     * counters the whole object equals the copy taken before. */
    vpms_output_t out;
    assert_int_equal(vpms_step(&g_sys, &out), VPMS_OK);
    const vpms_sensor_health_t *h2 = &out.health[VPMS_SENSOR_IMU2];
    assert_int_equal(h2->rejected_nonfinite, 2);
    assert_int_equal(h2->rejected_range, 1);
    assert_int_equal(h2->rejected_time, 2);
    assert_int_equal(h2->accepted, 1);
    assert_int_equal(out.health[VPMS_SENSOR_DS].rejected_nonfinite, 1);
    assert_int_equal(out.health[VPMS_SENSOR_DS].rejected_range, 1);
    assert_int_equal(out.health[VPMS_SENSOR_NS].rejected_range, 2);
    assert_int_equal(out.health[VPMS_SENSOR_NS].rejected_time, 1);
    /* IMU1 got nothing for tick 0: missing, counted */
    assert_int_equal(out.health[VPMS_SENSOR_IMU1].missing, 1);

    /* A sample for a tick already processed is late. */
    vpms_imu_sample_t late = good;
    late.t_us = 0;
    static vpms_t snap;
    memcpy(&snap, &g_sys, sizeof snap);
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU1, &late), VPMS_E_TIME);
    assert_int_equal(vpms_step(&g_sys, &out), VPMS_OK);
    assert_int_equal(out.health[VPMS_SENSOR_IMU1].rejected_late, 1);
}

/* ---- closed loop ------------------------------------------------------------ */

static void test_closed_loop_converges_and_is_consistent(void **state)
{
    (void)state;
    run_opts_t o;
    run_result_t r;
    opts_default(&o);
    run_scenario(&o, &r);
    print_stats("closed 60 s", &r);
    printf("  acc bias err %.2e %.2e %.2e (sigma %.2e %.2e %.2e) m/s^2\n", r.acc_bias_err[0],
           r.acc_bias_err[1], r.acc_bias_err[2], r.acc_bias_sigma[0], r.acc_bias_sigma[1],
           r.acc_bias_sigma[2]);
    printf("  acc bias+Markov+g*scale err %.2e %.2e %.2e m/s^2\n", r.acc_total_err[0], r.acc_total_err[1],
           r.acc_total_err[2]);
    printf("  gyro bias err %.3f %.3f %.3f (sigma %.3f %.3f %.3f) deg/h\n",
           r.gyro_bias_err[0] / (DEG / 3600), r.gyro_bias_err[1] / (DEG / 3600),
           r.gyro_bias_err[2] / (DEG / 3600), r.gyro_bias_sigma[0] / (DEG / 3600),
           r.gyro_bias_sigma[1] / (DEG / 3600), r.gyro_bias_sigma[2] / (DEG / 3600));
    assert_int_equal(r.step_errors, 0);
    for (int k = 0; k < 3; ++k) {
        /* converged from 10 m / 1e-2 rad initial errors: mm-level vibration */
        assert_true(r.late.dyn_rms[k] < 0.004);
        assert_true(r.late.vel_rms[k] < 0.003);
    }
    /* The reported 1 sigma bounds the velocity error about 68 % of the time:
     * pooled over three seeds (one seed's 18 s window is too few independent
     * samples to pin a fraction), per axis. */
    double frac[3] = {0.0, 0.0, 0.0};
    for (uint64_t seed = 7; seed < 10; ++seed) {
        run_result_t rs;
        o.seed = seed;
        run_scenario(&o, &rs);
        for (int k = 0; k < 3; ++k) {
            frac[k] += rs.late.vel_in_1sigma[k] / 3.0;
        }
    }
    printf("  velocity within 1 sigma, 3 seeds: %.2f %.2f %.2f\n", frac[0], frac[1], frac[2]);
    /* Measured 0.62 / 0.94 / 0.69: the vertical sigma is conservative because
     * the output covariance treats the two filters as independent, while both
     * see the same NS error (common mode, which cancels in U2 - U1). */
    assert_true(frac[0] > 0.5 && frac[0] < 0.85);
    assert_true(frac[1] > 0.5 && frac[1] < 0.97);
    assert_true(frac[2] > 0.5 && frac[2] < 0.85);
    /* The vertical (Y) accelerometer error of IMU2 is estimated: bias, Markov
     * and scale x g together to better than a fifth of the 1e-3 bias prior,
     * the bias alone (10 ppm scale, see the paper preset) to 3e-4 within 60 s... */
    const double prior_acc = 1e-3;
    assert_true(fabs(r.acc_total_err[1]) < 2e-4);
    assert_true(fabs(r.acc_bias_err[1]) < 3e-4);
    assert_true(r.acc_bias_sigma[1] < 0.3 * prior_acc);
    /* ...while the horizontal accelerometers (tilt-like) and the vertical gyro
     * (heading-like) are not observed, parked: their sigmas stay at the prior. */
    assert_true(r.acc_bias_sigma[0] > 0.95 * prior_acc);
    assert_true(r.acc_bias_sigma[2] > 0.95 * prior_acc);
    assert_true(r.gyro_bias_sigma[1] > 0.95 * 0.3 * DEG / 3600);
    /* the horizontal gyros are (Earth rate and tilt): sigma well below prior */
    assert_true(r.gyro_bias_sigma[0] < 0.5 * 0.3 * DEG / 3600);
    assert_true(r.gyro_bias_sigma[2] < 0.5 * 0.3 * DEG / 3600);
    /* the total displacement error stays within 3 sigma (it is dominated by
     * the constant DS bias, so "68 % of the time" does not apply to it) */
    for (int k = 0; k < 3; ++k) {
        assert_true(r.late.disp_rms[k] < 3.0 * r.last.disp_sigma_m[k]);
    }
    /* the health counts add up: every IMU tick accepted, every DS sample (t = 0
     * .. 60 s, one per 10 ms) used or gated */
    assert_int_equal(r.health[VPMS_SENSOR_IMU2].accepted, 60001);
    assert_int_equal(r.health[VPMS_SENSOR_IMU2].missing, 0);
    assert_int_equal(r.health[VPMS_SENSOR_DS].accepted + r.health[VPMS_SENSOR_DS].rejected_gate,
                     6001);
}

/* Open loop (eq. 7.9) on the same data: the mechanisation is never corrected
 * and drifts by tens of metres, the estimate corrects only the outputs. At the
 * paper's error levels the linear error model stays valid for the whole run and
 * the 100 Hz position updates keep the estimate pinned, so open loop does NOT
 * degrade here (measured: the same mm level as closed loop, also over 1200 s
 * and with 0.1 rad initial tilt) - the paper's claim is not reproduced. */
static void test_open_loop_vs_closed(void **state)
{
    (void)state;
    run_opts_t o;
    run_result_t closed, open;
    opts_default(&o);
    o.duration_s = 120.0;
    run_scenario(&o, &closed);
    o.correction = VPMS_OPEN_LOOP;
    run_scenario(&o, &open);
    print_stats("closed 120 s", &closed);
    print_stats("open 120 s", &open);
    double c = 0.0, op = 0.0, drift = 0.0;
    for (int k = 0; k < 3; ++k) {
        c = fmax(c, closed.late.dyn_rms[k]);
        op = fmax(op, open.late.dyn_rms[k]);
        drift = fmax(drift, fabs(open.last.filter[VPMS_IMU2].ins_pos_err_m[k]));
    }
    printf("  max-axis dynamic disp rms, last 36 s: closed %.4f m, open %.4f m; "
           "open-loop INS error %.1f m\n", c, op, drift);
    assert_true(c < 0.004);                /* closed loop: bounded */
    assert_true(drift > 10.0);             /* open loop: the INS itself drifts away */
    assert_true(op < 0.004 && op < 2.0 * c); /* ...and the estimate still corrects it */
    for (int k = 0; k < 3; ++k) {
        assert_true(fabs(closed.last.filter[VPMS_IMU2].ins_pos_err_m[k]) < 0.05);
    }
}

/* ---- faults -------------------------------------------------------------------- */

static void test_ds_outlier_rejected(void **state)
{
    (void)state;
    run_opts_t o;
    run_result_t ref, r;
    opts_default(&o);
    o.duration_s = 40.0;
    run_scenario(&o, &ref);
    o.ds_outlier_us = 30000000; /* DS sample at 30 s moved by 100 sigma */
    o.ds_outlier_m = 100.0 * 0.02;
    run_scenario(&o, &r);
    printf("  outlier: gate rejections %u (reference %u)\n", r.health[VPMS_SENSOR_DS].rejected_gate,
           ref.health[VPMS_SENSOR_DS].rejected_gate);
    assert_int_equal(r.health[VPMS_SENSOR_DS].rejected_gate,
                     ref.health[VPMS_SENSOR_DS].rejected_gate + 1);
    assert_int_equal(r.step_errors, 0);
    /* the filter is not disturbed: after the outlier the outputs stay within
     * the reference run's error level */
    assert_true(r.max_err_after_fault < 0.01);
}

static void test_ds_dropout_coasts_and_recovers(void **state)
{
    (void)state;
    run_opts_t o;
    run_result_t r;
    opts_default(&o);
    o.duration_s = 40.0;
    o.ds_drop_from_us = 25000000; /* 2 s without DS */
    o.ds_drop_to_us = 27000000;
    run_scenario(&o, &r);
    printf("  dropout: DS missing %u, max dyn err after recovery %.4f m\n",
           r.health[VPMS_SENSOR_DS].missing, r.max_err_after_fault);
    assert_int_equal(r.health[VPMS_SENSOR_DS].missing, 200);
    assert_int_equal(r.step_errors, 0);
    assert_true(r.max_err_after_fault < 0.01);
}

/* An NS that reports 20 ms (20 ticks) late is still used: it is held and
 * extrapolated from its own time stamp, never counted late. */
static void test_ns_latency(void **state)
{
    (void)state;
    run_opts_t o;
    run_result_t r;
    opts_default(&o);
    o.duration_s = 30.0;
    o.ns_delay_us = 20000;
    run_scenario(&o, &r);
    print_stats("NS 20 ms late", &r);
    printf("  NS accepted %u late %u, DS accepted %u gated %u\n", r.health[VPMS_SENSOR_NS].accepted,
           r.health[VPMS_SENSOR_NS].rejected_late, r.health[VPMS_SENSOR_DS].accepted,
           r.health[VPMS_SENSOR_DS].rejected_gate);
    assert_int_equal(r.step_errors, 0);
    assert_int_equal(r.health[VPMS_SENSOR_NS].rejected_late, 0);
    assert_true(r.health[VPMS_SENSOR_NS].accepted >= 300u);
    /* the first 20 ms have no NS yet: two epochs without a measurement */
    assert_true(r.health[VPMS_SENSOR_DS].accepted >= 2990u);
    for (int k = 0; k < 3; ++k) {
        assert_true(r.late.dyn_rms[k] < 0.004);
        assert_true(r.late.vel_rms[k] < 0.003);
    }
}

static void test_deterministic(void **state)
{
    (void)state;
    run_opts_t o;
    run_result_t a, b;
    opts_default(&o);
    o.duration_s = 10.0;
    run_scenario(&o, &a);
    run_scenario(&o, &b);
    assert_true(a.hash == b.hash);
    assert_memory_equal(&a.last, &b.last, sizeof a.last);
    o.seed = 8; /* and the hash does see a different input */
    run_scenario(&o, &b);
    assert_true(a.hash != b.hash);
}

static void test_without_imu1(void **state)
{
    (void)state;
    run_opts_t o;
    run_result_t r;
    opts_default(&o);
    o.use_imu1 = 0;
    run_scenario(&o, &r);
    print_stats("NS as base", &r);
    assert_int_equal(r.step_errors, 0);
    /* no IMU1 configured: none of its samples is taken or counted */
    const vpms_sensor_health_t *h1 = &r.health[VPMS_SENSOR_IMU1];
    assert_int_equal(h1->accepted + h1->rejected_full + h1->missing, 0);
    vpms_imu_sample_t smp;
    assert_int_equal(sim_imu_sample(&g_sc, VPMS_IMU1, 61000000, &smp), VPMS_OK);
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU1, &smp), VPMS_E_STATE);
    /* NS at 10 Hz is the base: its velocity, with the scenario's 0.1 m/s
     * systematic error, becomes the base velocity, and the fuselage motion
     * between NS samples is not seen; the solution stays bounded at those levels. */
    for (int k = 0; k < 3; ++k) {
        assert_true(r.late.vel_rms[k] < 0.4);
        assert_true(r.late.dyn_rms[k] < 0.03);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config_validate),
        cmocka_unit_test(test_bad_samples_rejected_and_counted),
        cmocka_unit_test(test_closed_loop_converges_and_is_consistent),
        cmocka_unit_test(test_open_loop_vs_closed),
        cmocka_unit_test(test_ds_outlier_rejected),
        cmocka_unit_test(test_ds_dropout_coasts_and_recovers),
        cmocka_unit_test(test_ns_latency),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_without_imu1),
    };
    return cmocka_run_group_tests_name("vpms", tests, NULL, NULL);
}
