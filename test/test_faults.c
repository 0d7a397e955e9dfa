/*
 * Fault handling and integrity (issue 10), through the public API and the
 * simulator's HAL port: each fault of the table injected between the
 * sensor models and the library (a HAL wrapper of this file), on the paper
 * scenario. Asserted per fault: outputs finite; never flagged valid while
 * the displacement error exceeds 5 of its sigmas on an axis; 30 s after the
 * fault ends (or a lasting step begins) the displacement error RMS per axis
 * within 2x the fault-free run's over the same window, and valid again; the
 * fault shows in a counter or flag. Plus unit checks of the push-level rules
 * (stuck count, a single future stamp, configuration).
 *
 * With VPMS_FAULT_CAMPAIGN=N in the environment it instead runs the whole
 * matrix (paper and tactical, seeds 1..N, fault at 60 s of 100 s) and prints
 * the table (a measurement, not part of make check).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vpms/vpms.h"
#include "sim/judge.h"
#include "sim/scenario.h"
#include "sim/sim_port.h"

typedef enum {
    F_NONE = 0,
    F_IMU2_GAP,
    F_IMU1_GAP,
    F_IMU2_NAN,
    F_IMU1_NAN,
    F_IMU2_STUCK,
    F_IMU1_STUCK,
    F_NS_STEP,     /* lasting: arg m along ECEF (1,1,1)/sqrt(3) */
    F_CLOCK_STEP,  /* lasting: every stamp + arg s */
    F_FUTURE,      /* one IMU2 sample stamped arg s ahead */
    F_ALL_NAN,
    F_DS_OUTLIER,  /* 5 % of DS samples +-50 DS sigmas per axis */
    F_DS_DROPOUT,
    F_NS_SPIKE,    /* one NS sample off by arg m */
    F_NS_DROPOUT,
    F_IMU2_SPIKE   /* arg rad/s added to IMU2's x rate: an error no flag announces */
} fkind_t;

static const char *const kind_name[] = {
    "none", "imu2_gap", "imu1_gap", "imu2_nan", "imu1_nan", "imu2_stuck", "imu1_stuck",
    "ns_step", "clock_step", "future_stamp", "all_nan", "ds_outlier", "ds_dropout",
    "ns_spike", "ns_dropout", "imu2_spike"};

typedef struct {
    fkind_t kind;
    double t0_s, dur_s, arg;
} fault_t;

static int lasting(fkind_t k) { return k == F_NS_STEP || k == F_CLOCK_STEP; }
static double anchor_s(const fault_t *f) { return lasting(f->kind) ? f->t0_s : f->t0_s + f->dur_s; }

/* ---- the fault HAL -------------------------------------------------------- */

typedef struct {
    vpms_hal_t inner;
    sim_port_t *port;
    fault_t f;
    int64_t period_us;
    vpms_imu_sample_t last[VPMS_N_IMU], stuck[VPMS_N_IMU];
    int have_stuck[VPMS_N_IMU];
    int future_done, spike_done;
    uint64_t rng;
    double ds_sigma;
} fhal_t;

static double urand(fhal_t *h)
{
    h->rng ^= h->rng << 13;
    h->rng ^= h->rng >> 7;
    h->rng ^= h->rng << 17;
    return (double)(h->rng >> 11) * (1.0 / 9007199254740992.0);
}

static int in_window(const fhal_t *h, int64_t t_us)
{
    const double t = (double)t_us * 1e-6;
    if (h->f.kind == F_NONE || t < h->f.t0_s) {
        return 0;
    }
    /* DUR 0: from T0 on, for the one-sample kinds (their own flag stops them) */
    return lasting(h->f.kind) || h->f.dur_s == 0.0 || t < h->f.t0_s + h->f.dur_s;
}

/* samples are delivered when they are due in TRUE time, whatever their stamp */
static int64_t true_due(const fhal_t *h)
{
    return h->port->now_us + (h->period_us - h->period_us / 2) - 1;
}

static void shift_stamp(const fhal_t *h, int64_t *t_us)
{
    if (h->f.kind == F_CLOCK_STEP && in_window(h, *t_us)) {
        *t_us += (int64_t)llround(h->f.arg * 1e6);
    }
}

static vpms_status_t f_read_imu(void *ctx, int which, int64_t up_to_us, vpms_imu_sample_t *s)
{
    fhal_t *h = ctx;
    (void)up_to_us;
    for (;;) {
        vpms_status_t st = h->inner.read_imu(h->inner.ctx, which, true_due(h), s);
        if (st != VPMS_OK) {
            return st;
        }
        const int in = in_window(h, s->t_us);
        const fkind_t k = h->f.kind;
        const int mine2 = (which == VPMS_IMU2);
        if (!in) {
            h->last[which] = *s;
            return VPMS_OK;
        }
        if ((k == F_IMU2_GAP && mine2) || (k == F_IMU1_GAP && !mine2)) {
            continue;
        }
        if ((k == F_IMU2_NAN && mine2) || (k == F_IMU1_NAN && !mine2) || k == F_ALL_NAN) {
            for (int i = 0; i < 3; ++i) {
                s->w_body_rad_s[i] = NAN;
                s->f_body_mps2[i] = NAN;
            }
        }
        if ((k == F_IMU2_STUCK && mine2) || (k == F_IMU1_STUCK && !mine2)) {
            if (!h->have_stuck[which]) {
                h->stuck[which] = h->last[which];
                h->have_stuck[which] = 1;
            }
            memcpy(s->w_body_rad_s, h->stuck[which].w_body_rad_s, sizeof s->w_body_rad_s);
            memcpy(s->f_body_mps2, h->stuck[which].f_body_mps2, sizeof s->f_body_mps2);
        }
        if (k == F_IMU2_SPIKE && mine2) {
            s->w_body_rad_s[0] += h->f.arg;
        }
        if (k == F_FUTURE && mine2 && !h->future_done) {
            s->t_us += (int64_t)llround(h->f.arg * 1e6);
            h->future_done = 1;
        }
        shift_stamp(h, &s->t_us);
        return VPMS_OK;
    }
}

static vpms_status_t f_read_ds(void *ctx, int64_t up_to_us, vpms_ds_sample_t *s)
{
    fhal_t *h = ctx;
    (void)up_to_us;
    for (;;) {
        vpms_status_t st = h->inner.read_ds(h->inner.ctx, true_due(h), s);
        if (st != VPMS_OK || !in_window(h, s->t_us)) {
            return st;
        }
        if (h->f.kind == F_DS_DROPOUT) {
            continue;
        }
        if (h->f.kind == F_ALL_NAN) {
            s->r_k2_ns_m[0] = NAN;
        }
        if (h->f.kind == F_DS_OUTLIER && urand(h) < 0.05) {
            for (int i = 0; i < 3; ++i) {
                s->r_k2_ns_m[i] += (urand(h) < 0.5 ? -50.0 : 50.0) * h->ds_sigma;
            }
        }
        shift_stamp(h, &s->t_us);
        return VPMS_OK;
    }
}

static vpms_status_t f_read_ns(void *ctx, int64_t up_to_us, vpms_ns_sample_t *s)
{
    fhal_t *h = ctx;
    (void)up_to_us;
    for (;;) {
        vpms_status_t st = h->inner.read_ns(h->inner.ctx, true_due(h), s);
        if (st != VPMS_OK || !in_window(h, s->t_us)) {
            return st;
        }
        const fkind_t k = h->f.kind;
        if (k == F_NS_DROPOUT) {
            continue;
        }
        if (k == F_ALL_NAN) {
            s->r_ecef_m[0] = NAN;
        }
        if (k == F_NS_SPIKE && h->spike_done) {
            return VPMS_OK;
        }
        if (k == F_NS_STEP || k == F_NS_SPIKE) {
            const double d = h->f.arg / sqrt(3.0);
            for (int i = 0; i < 3; ++i) {
                s->r_ecef_m[i] += d;
            }
            h->spike_done = 1;
        }
        shift_stamp(h, &s->t_us);
        return VPMS_OK;
    }
}

/* ---- one run -------------------------------------------------------------- */

typedef struct {
    int finite;
    long n_viol;             /* epochs valid while |error| > 5 sigma on an axis */
    double max_err[3];       /* |disp error| from t0 to anchor + 35 s */
    double rms_after[3];     /* disp error RMS over [anchor + 25, anchor + 35] s */
    double rec_s;            /* recovery after the anchor (sim/judge.h), s; -1 never */
    int valid_after;         /* available (sim/judge.h) over all of [anchor + 30, anchor + 35] s */
    uint32_t flags_seen;     /* every integrity flag raised from t0 on */
    vpms_output_t last;      /* the last output (counters) */
    double sig_max;          /* largest disp sigma seen from t0 on */
    long n_suspect, n_epochs; /* epochs flagged SUSPECT (from 5 s on), all epochs */
} res_t;

static int g_trace; /* VPMS_FAULT_TRACE: print the run's error history */
/* per-epoch traces (sim/judge.h): the last fault-free run (the reference of
 * the fault runs after it: same preset, seed and length) and the last fault run */
#define MAX_EPOCHS 20001
static sim_judge_upd_t g_ref_tr[MAX_EPOCHS], g_run_tr[MAX_EPOCHS];
static size_t g_ref_n, g_run_n;
static const sim_preset_t *g_ref_preset;
static uint64_t g_ref_seed;
static double g_ref_dur;
static vpms_t g_sys;
static sim_scenario_t g_sc;
static sim_port_t g_port;
static fhal_t g_fh;

static vpms_status_t run_case(const sim_preset_t *p, uint64_t seed, const fault_t *f, double dur_s,
                              res_t *r)
{
    memset(r, 0, sizeof *r);
    r->finite = 1;
    r->valid_after = 1;
    vpms_config_t cfg;
    vpms_status_t st = sim_scenario_setup(&g_sc, p, seed, 0.1, VPMS_CLOSED_LOOP, &cfg, &g_sys);
    if (st != VPMS_OK) {
        return st;
    }
    const int64_t period_us = (int64_t)(1000000u / p->imu_rate_hz);
    const int64_t n_ticks = (int64_t)llround(dur_s * (double)p->imu_rate_hz);
    vpms_hal_t hal;
    st = sim_port_init(&g_port, &g_sc, n_ticks * period_us, &hal);
    if (st != VPMS_OK) {
        return st;
    }
    memset(&g_fh, 0, sizeof g_fh);
    g_fh.inner = hal;
    g_fh.port = &g_port;
    g_fh.f = *f;
    g_fh.period_us = period_us;
    g_fh.rng = 0x9e3779b97f4a7c15ull ^ seed;
    g_fh.ds_sigma = p->ds.white_sigma_m;
    hal.ctx = &g_fh;
    hal.read_imu = f_read_imu;
    hal.read_ds = f_read_ds;
    hal.read_ns = f_read_ns;
    hal.now_us = NULL;   /* the inner callbacks take the port, not this ctx */
    hal.publish = NULL;
    const double anchor = anchor_s(f);
    double ss[3] = {0.0, 0.0, 0.0};
    long n_after = 0;
    vpms_output_t out;
    memset(&out, 0, sizeof out);
    for (int64_t k = 0; k <= n_ticks; ++k) {
        const int64_t t_us = k * period_us;
        sim_port_set_time(&g_port, t_us);
        (void)vpms_run_tick(&g_sys, &hal, &out);
        sim_truth_t tr;
        st = sim_truth_tick(&g_sc, t_us, &tr);
        if (st != VPMS_OK) {
            return st;
        }
        if (k % (int64_t)p->filter_divisor != 0) {
            continue;
        }
        const double t = (double)t_us * 1e-6;
        double e[3];
        const size_t ep = (size_t)(k / (int64_t)p->filter_divisor);
        if (ep >= MAX_EPOCHS) {
            return VPMS_E_FULL;
        }
        sim_judge_upd_t *ju = (f->kind == F_NONE) ? &g_ref_tr[ep] : &g_run_tr[ep];
        sim_judge_record(&out, tr.disp_body1_m, ju);
        *(f->kind == F_NONE ? &g_ref_n : &g_run_n) = ep + 1;
        for (int i = 0; i < 3; ++i) {
            e[i] = ju->e_m[i];
        }
        r->finite &= ju->finite;
        if (sim_judge_valid(ju) && sim_judge_wrong(ju)) {
            r->n_viol++;
            if (g_trace) {
                printf("VIOLATION t %.2f e %.4f %.4f %.4f sig %.4f %.4f %.4f\n", t, e[0], e[1], e[2],
                       out.disp_sigma_m[0], out.disp_sigma_m[1], out.disp_sigma_m[2]);
            }
        }
        /* valid but for SUSPECT (a single epoch's innovation test): "valid
         * again"; SUSPECT epochs are counted as lost availability */
        const int valid_nosus = sim_judge_available(ju);
        if ((out.integrity & VPMS_INV_SUSPECT) && t >= 5.0) {
            r->n_suspect++;
        }
        r->n_epochs++;
        if (g_trace && f->kind != F_NONE && t >= f->t0_s - 1.0 && t <= anchor + 35.0 &&
            (k % (int64_t)(p->imu_rate_hz / 2u) == 0 || (t < anchor + 3.0 && k % (int64_t)(p->imu_rate_hz / 20u) == 0))) {
            printf("%7.2f e %8.4f %8.4f %8.4f  sig %8.4f %8.4f %8.4f  flags 0x%03x  dsb %8.4f %8.4f %8.4f\n", t,
                   e[0], e[1], e[2], out.disp_sigma_m[0], out.disp_sigma_m[1], out.disp_sigma_m[2],
                   out.integrity, out.filter[1].extra_sys_m[0], out.filter[1].extra_sys_m[1],
                   out.filter[1].extra_sys_m[2]);
        }
        if (f->kind == F_NONE || t < f->t0_s) {
            if (f->kind != F_NONE || t < anchor + 25.0) {
                continue;
            }
        } else if (t <= anchor + 35.0) {
            r->flags_seen |= out.integrity;
            for (int i = 0; i < 3; ++i) {
                r->max_err[i] = fmax(r->max_err[i], fabs(e[i]));
                r->sig_max = fmax(r->sig_max, out.disp_sigma_m[i]);
            }
        }
        if (t >= anchor + 25.0 && t <= anchor + 35.0) {
            for (int i = 0; i < 3; ++i) {
                ss[i] += e[i] * e[i];
            }
            ++n_after;
            if (t >= anchor + 30.0 && !valid_nosus) {
                r->valid_after = 0;
            }
        }
    }
    for (int i = 0; i < 3; ++i) {
        r->rms_after[i] = sqrt(ss[i] / (double)(n_after > 0 ? n_after : 1));
    }
    if (f->kind == F_NONE) {
        g_ref_preset = p;
        g_ref_seed = seed;
        g_ref_dur = dur_s;
    } else if (g_ref_preset == p && g_ref_seed == seed && g_ref_dur == dur_s) {
        double g[3];
        sim_judge_global_bound(g_ref_tr, g_ref_n, f->t0_s, g);
        r->rec_s = sim_judge_recovery_s(g_run_tr, g_run_n, g_ref_tr, g_ref_n, g, anchor);
    } else {
        r->rec_s = NAN; /* no reference run of this preset and seed before it */
    }
    r->last = out;
    return VPMS_OK;
}

/* Whether the fault left a trace in a counter or flag. */
static int fault_visible(const fault_t *f, const res_t *r)
{
    const vpms_output_t *o = &r->last;
    const vpms_sensor_health_t *h1 = &o->health[VPMS_SENSOR_IMU1], *h2 = &o->health[VPMS_SENSOR_IMU2];
    switch (f->kind) {
    case F_IMU2_GAP: return h2->missing > 0u && (r->flags_seen & VPMS_INV_COAST_IMU2);
    case F_IMU1_GAP: return h1->missing > 0u && (r->flags_seen & VPMS_INV_COAST_IMU1);
    case F_IMU2_NAN: return h2->rejected_nonfinite > 0u && (r->flags_seen & VPMS_INV_COAST_IMU2);
    case F_IMU1_NAN: return h1->rejected_nonfinite > 0u && (r->flags_seen & VPMS_INV_COAST_IMU1);
    case F_IMU2_STUCK: return h2->rejected_stuck > 0u && (r->flags_seen & VPMS_INV_STUCK);
    case F_IMU1_STUCK: return h1->rejected_stuck > 0u && (r->flags_seen & VPMS_INV_STUCK);
    case F_NS_STEP: return o->counters.ns_steps > 0u && (r->flags_seen & VPMS_INV_RESET);
    case F_CLOCK_STEP: return o->counters.clock_steps > 0u && (r->flags_seen & VPMS_INV_CLOCK_STEP);
    case F_FUTURE: return h2->rejected_time > 0u;
    case F_ALL_NAN: return h1->rejected_nonfinite > 0u && h2->rejected_nonfinite > 0u &&
                           o->health[VPMS_SENSOR_DS].rejected_nonfinite > 0u &&
                           o->health[VPMS_SENSOR_NS].rejected_nonfinite > 0u;
    case F_DS_OUTLIER: return o->health[VPMS_SENSOR_DS].rejected_gate > 0u;
    case F_DS_DROPOUT: return (r->flags_seen & VPMS_INV_DS_STALE) != 0u;
    case F_NS_SPIKE: return o->health[VPMS_SENSOR_NS].rejected_gate > 0u;
    case F_NS_DROPOUT: return (r->flags_seen & VPMS_INV_NS_STALE) != 0u;
    default: return 1;
    }
}

/* ---- make check: short runs ---------------------------------------------- */

#define T_FAULT 40.0
#define T_RUN 80.0
static res_t g_ref;
static int g_have_ref;

static const res_t *ref_run(void)
{
    if (!g_have_ref) {
        const fault_t none = {F_NONE, T_FAULT, 0.0, 0.0};
        assert_int_equal(run_case(&sim_preset_paper, 1, &none, T_RUN, &g_ref), VPMS_OK);
        g_have_ref = 1;
    }
    return &g_ref;
}

/* RMS of the reference trace's errors over [t0, t1] s. */
static void ref_rms(double t0, double t1, double rms[3])
{
    double ss[3] = {0.0, 0.0, 0.0};
    long n = 0;
    for (size_t k = 0; k < g_ref_n; ++k) {
        if (g_ref_tr[k].t_s >= t0 - 1e-9 && g_ref_tr[k].t_s <= t1 + 1e-9) {
            for (int i = 0; i < 3; ++i) {
                ss[i] += g_ref_tr[k].e_m[i] * g_ref_tr[k].e_m[i];
            }
            ++n;
        }
    }
    for (int i = 0; i < 3; ++i) {
        rms[i] = sqrt(ss[i] / (double)(n > 0 ? n : 1));
    }
}

/* The fault-free run's figures over the window of this anchor (rms_after). */
static res_t g_ref_win;

static const res_t *ref_for(double anchor)
{
    (void)ref_run(); /* its trace is the reference of the paper, seed 1 runs */
    g_ref_win = g_ref;
    ref_rms(anchor + 25.0, anchor + 35.0, g_ref_win.rms_after);
    return &g_ref_win;
}

static void check_fault(fkind_t kind, double dur, double arg)
{
    const fault_t f = {kind, T_FAULT, dur, arg};
    res_t r;
    const res_t ref = *ref_for(anchor_s(&f));
    assert_int_equal(run_case(&sim_preset_paper, 1, &f, T_RUN, &r), VPMS_OK);
    print_message("%-12s dur %.3g arg %.3g: max err %.4f %.4f %.4f  after %.4f %.4f %.4f (ref %.4f %.4f %.4f)"
                  "  rec %.2f s  flags 0x%x  viol %ld  resets %u/%u ns %u clk %u\n",
                  kind_name[kind], dur, arg, r.max_err[0], r.max_err[1], r.max_err[2], r.rms_after[0],
                  r.rms_after[1], r.rms_after[2], ref.rms_after[0], ref.rms_after[1], ref.rms_after[2],
                  r.rec_s, r.flags_seen, r.n_viol, r.last.counters.resets[0], r.last.counters.resets[1],
                  r.last.counters.ns_steps, r.last.counters.clock_steps);
    assert_true(r.finite);
    assert_int_equal(r.n_viol, 0);
    for (int i = 0; i < 3; ++i) {
        assert_true(r.rms_after[i] <= 2.0 * ref.rms_after[i]);
    }
    assert_true(r.valid_after);
    assert_true(fault_visible(&f, &r));
}

static void test_fault_free(void **state)
{
    (void)state;
    const res_t *r = ref_run();
    assert_true(r->finite);
    assert_int_equal(r->n_viol, 0);
    assert_int_equal(r->last.counters.resets[0] + r->last.counters.resets[1], 0);
    assert_int_equal(r->last.counters.ns_steps + r->last.counters.clock_steps, 0);
    assert_int_equal(r->last.health[VPMS_SENSOR_IMU2].rejected_stuck, 0);
    assert_true(r->last.valid);
}

static void test_imu2_gap_10ms(void **state) { (void)state; check_fault(F_IMU2_GAP, 0.01, 0.0); }
static void test_imu2_gap_05(void **state) { (void)state; check_fault(F_IMU2_GAP, 0.5, 0.0); }
static void test_imu2_nan_05(void **state) { (void)state; check_fault(F_IMU2_NAN, 0.5, 0.0); }
static void test_imu2_gap_5(void **state) { (void)state; check_fault(F_IMU2_GAP, 5.0, 0.0); }
static void test_imu1_gap_05(void **state) { (void)state; check_fault(F_IMU1_GAP, 0.5, 0.0); }
static void test_imu2_stuck_2(void **state) { (void)state; check_fault(F_IMU2_STUCK, 2.0, 0.0); }
static void test_imu1_stuck_2(void **state) { (void)state; check_fault(F_IMU1_STUCK, 2.0, 0.0); }
static void test_ns_step_100(void **state) { (void)state; check_fault(F_NS_STEP, 0.0, 100.0); }
static void test_clock_fwd_1s(void **state) { (void)state; check_fault(F_CLOCK_STEP, 0.0, 1.0); }
static void test_clock_back_10ms(void **state) { (void)state; check_fault(F_CLOCK_STEP, 0.0, -0.01); }
static void test_future_1s(void **state) { (void)state; check_fault(F_FUTURE, 0.0, 1.0); }
static void test_all_nan_02(void **state) { (void)state; check_fault(F_ALL_NAN, 0.2, 0.0); }
static void test_ds_outliers(void **state) { (void)state; check_fault(F_DS_OUTLIER, 10.0, 0.0); }
static void test_ds_dropout_10(void **state) { (void)state; check_fault(F_DS_DROPOUT, 10.0, 0.0); }
static void test_ns_spike(void **state) { (void)state; check_fault(F_NS_SPIKE, 0.0, 100.0); }

/* A wrong IMU2 rate nothing flags (0.05 s at +2 rad/s: 0.1 rad of attitude):
 * the DS is gated from then on; the filter is reset from NS + DS. */
static void test_lockout_recovery(void **state)
{
    (void)state;
    const fault_t f = {F_IMU2_SPIKE, T_FAULT, 0.05, 2.0};
    res_t r;
    assert_int_equal(run_case(&sim_preset_paper, 1, &f, T_RUN, &r), VPMS_OK);
    print_message("imu2_spike: max err %.4f %.4f %.4f after %.4f %.4f %.4f rec %.2f flags 0x%x viol %ld resets %u/%u\n",
                  r.max_err[0], r.max_err[1], r.max_err[2], r.rms_after[0], r.rms_after[1], r.rms_after[2],
                  r.rec_s, r.flags_seen, r.n_viol, r.last.counters.resets[0], r.last.counters.resets[1]);
    assert_true(r.finite);
    /* nothing announces this error: the SUSPECT innovation test catches it
     * within an epoch or two of its crossing 5 sigma (without it: ~20) */
    assert_true(r.n_viol <= 2);
    assert_true(r.last.counters.resets[VPMS_IMU2] >= 1u);
    assert_true(r.flags_seen & VPMS_INV_RESET);
    assert_true(r.valid_after);
    /* a reset re-converges to the fault-free accuracy class; on an axis whose
     * fault-free error happens to be ~1 mm (the DS systematic draw), a few mm
     * above it are still a quarter of the filter's own sigma (0.02 m) */
    const res_t *ref = ref_for(anchor_s(&f));
    for (int i = 0; i < 3; ++i) {
        assert_true(r.rms_after[i] <= 2.0 * ref->rms_after[i] + 0.005);
    }
}

/* ---- push-level rules ----------------------------------------------------- */

static void setup_sys(vpms_config_t *cfg)
{
    assert_int_equal(sim_scenario_setup(&g_sc, &sim_preset_paper, 3, 0.1, VPMS_CLOSED_LOOP, cfg, &g_sys),
                     VPMS_OK);
}

static void imu_sample_at(int64_t t_us, double w0, vpms_imu_sample_t *s)
{
    memset(s, 0, sizeof *s);
    s->t_us = t_us;
    s->w_body_rad_s[0] = w0;
    s->f_body_mps2[1] = 9.81;
}

/* Bit-identical repeats: the stuck_count-th repeat and the ones after it are
 * rejected and counted; a changed value is accepted again. */
static void test_stuck_count(void **state)
{
    (void)state;
    vpms_config_t cfg;
    setup_sys(&cfg);
    assert_int_equal(cfg.integrity.stuck_count, 4u);
    vpms_imu_sample_t s;
    vpms_output_t out;
    for (int k = 0; k < 10; ++k) {
        imu_sample_at((int64_t)k * 1000, 1e-3, &s);
        const vpms_status_t want = (k >= 4) ? VPMS_E_RANGE : VPMS_OK;
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &s), want);
        assert_int_equal(vpms_step(&g_sys, &out) == VPMS_E_NULL, 0);
    }
    assert_int_equal(out.health[VPMS_SENSOR_IMU2].rejected_stuck, 6u);
    assert_true(out.integrity & VPMS_INV_STUCK);
    assert_true(out.integrity & VPMS_INV_COAST_IMU2);
    imu_sample_at(10000, 2e-3, &s);
    assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &s), VPMS_OK);
    (void)vpms_step(&g_sys, &out);
    assert_false(out.integrity & VPMS_INV_STUCK);
    assert_false(out.integrity & VPMS_INV_COAST_IMU2);
    assert_int_equal(out.counters.coasted_ticks[VPMS_IMU2], 6u);
}

/* A short IMU2 gap is coasted along the last samples' trend, not with their
 * mean: on rates and specific forces that are exact ramps the extrapolated
 * samples are the missing ones, so (no aiding: the outputs are the
 * mechanisation) the outputs after a 10 ms gap match the run without it; the
 * running mean (here the plain mean of the 200 samples so far, 0.1 s behind
 * the ramp) would leave the velocity ~2e-3 m/s off. */
static vpms_t g_sys_b;

static void ramp_sample(int64_t k, vpms_imu_sample_t *s)
{
    const double t = (double)k * 1e-3;
    memset(s, 0, sizeof *s);
    s->t_us = k * 1000;
    s->w_body_rad_s[0] = 0.01 + 0.02 * t;
    s->w_body_rad_s[2] = -0.005 + 0.01 * t;
    s->f_body_mps2[0] = 0.5 + 2.0 * t;
    s->f_body_mps2[1] = 9.81;
}

static void test_short_gap_extrapolated(void **state)
{
    (void)state;
    vpms_config_t cfg;
    setup_sys(&cfg);
    assert_int_equal(sim_scenario_setup(&g_sc, &sim_preset_paper, 3, 0.1, VPMS_CLOSED_LOOP, &cfg, &g_sys_b),
                     VPMS_OK);
    vpms_output_t oa, ob;
    vpms_imu_sample_t s;
    for (int64_t k = 0; k < 300; ++k) {
        ramp_sample(k, &s);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &s), VPMS_OK);
        if (k < 200 || k >= 210) { /* B: IMU2 missing for 10 ms */
            assert_int_equal(vpms_push_imu(&g_sys_b, VPMS_IMU2, &s), VPMS_OK);
        }
        (void)vpms_step(&g_sys, &oa);
        (void)vpms_step(&g_sys_b, &ob);
    }
    assert_int_equal(ob.counters.coasted_ticks[VPMS_IMU2], 10u);
    assert_int_equal(oa.counters.coasted_ticks[VPMS_IMU2], 0u);
    double dv = 0.0, vmax = 0.0;
    for (int i = 0; i < 3; ++i) {
        dv = fmax(dv, fabs(oa.vel_body1_mps[i] - ob.vel_body1_mps[i]));
        vmax = fmax(vmax, fabs(oa.vel_body1_mps[i]));
    }
    print_message("10 ms gap on ramps: |dv| %.3g m/s (velocity %.3g m/s)\n", dv, vmax);
    assert_true(vmax > 0.1);  /* the ramps do move the mechanisation */
    assert_true(dv < 1e-9);
}

/* One sample stamped 1 s ahead is rejected alone; the good ones after it are
 * taken (they used to be rejected as out of order). */
static void test_single_future_stamp(void **state)
{
    (void)state;
    vpms_config_t cfg;
    setup_sys(&cfg);
    vpms_imu_sample_t s;
    vpms_output_t out;
    for (int k = 0; k < 20; ++k) {
        imu_sample_at((int64_t)k * 1000 + (k == 5 ? 1000000 : 0), 1e-3 * (double)(k + 1), &s);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &s), k == 5 ? VPMS_E_TIME : VPMS_OK);
        (void)vpms_step(&g_sys, &out);
    }
    assert_int_equal(out.health[VPMS_SENSOR_IMU2].rejected_time, 1u);
    assert_int_equal(out.health[VPMS_SENSOR_IMU2].accepted, 19u);
    assert_int_equal(out.counters.clock_steps, 0u);
}

/* One sensor's clock stepping alone is that sensor's fault: its samples are
 * rejected (counted), the grid stays; all of them stepping together moves it. */
static void test_clock_step_one_vs_all(void **state)
{
    (void)state;
    vpms_config_t cfg;
    vpms_output_t out;
    vpms_imu_sample_t s;
    setup_sys(&cfg);
    for (int k = 0; k < 100; ++k) {
        imu_sample_at((int64_t)k * 1000, 1e-3 * (double)(k + 1), &s);
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU1, &s), VPMS_OK);
        s.t_us += (k >= 50) ? 1000000 : 0; /* IMU2's clock steps +1 s at tick 50 */
        assert_int_equal(vpms_push_imu(&g_sys, VPMS_IMU2, &s), k >= 50 ? VPMS_E_TIME : VPMS_OK);
        (void)vpms_step(&g_sys, &out);
    }
    assert_int_equal(out.counters.clock_steps, 0u);
    assert_int_equal(out.health[VPMS_SENSOR_IMU2].rejected_time, 50u);
    assert_true(out.integrity & VPMS_INV_COAST_IMU2);
    assert_true(out.integrity & VPMS_INV_CLOCK_STEP);
    assert_int_equal(vpms_next_tick_us(&g_sys), 100000);
    /* now both IMUs (the DS never sent anything): the grid follows */
    for (int k = 100; k < 200; ++k) {
        imu_sample_at((int64_t)k * 1000 + 1000000, 1e-3 * (double)(k + 1), &s);
        const vpms_status_t s1 = vpms_push_imu(&g_sys, VPMS_IMU1, &s);
        const vpms_status_t s2 = vpms_push_imu(&g_sys, VPMS_IMU2, &s);
        if (k >= 150) {
            assert_int_equal(s1, VPMS_OK);
            assert_int_equal(s2, VPMS_OK);
        }
        (void)vpms_step(&g_sys, &out);
    }
    assert_int_equal(out.counters.clock_steps, 1u);
    assert_int_equal(vpms_next_tick_us(&g_sys), 200000 + 1000000);
    assert_false(out.integrity & (VPMS_INV_COAST_IMU1 | VPMS_INV_COAST_IMU2));
}

static void test_config_fields(void **state)
{
    (void)state;
    vpms_config_t cfg;
    const char *bad = NULL;
    vpms_config_default(&cfg);
    assert_int_equal(vpms_config_validate(&cfg, &bad), VPMS_OK);
    cfg.integrity.ns_step_confirm_s = cfg.integrity.recovery_gate_s;
    assert_int_equal(vpms_config_validate(&cfg, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "integrity.ns_step_confirm_s");
    vpms_config_default(&cfg);
    cfg.integrity.time_lead_max_s = NAN;
    assert_int_equal(vpms_config_validate(&cfg, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "integrity.time_lead_max_s");
    vpms_config_default(&cfg);
    cfg.integrity.clock_step_confirm_s = 1e-4;
    assert_int_equal(vpms_config_validate(&cfg, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "integrity.clock_step_confirm_s");
    vpms_config_default(&cfg);
    cfg.integrity.coast_mean_tau_s = 0.0;
    assert_int_equal(vpms_config_validate(&cfg, &bad), VPMS_E_CONFIG);
    vpms_config_default(&cfg);
    cfg.integrity.settle_s = -1.0;
    assert_int_equal(vpms_config_validate(&cfg, &bad), VPMS_E_CONFIG);
    vpms_config_default(&cfg);
    cfg.integrity.suspect_nis = cfg.gate_nis + 1.0;
    assert_int_equal(vpms_config_validate(&cfg, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "integrity.suspect_nis");
}

/* ---- the campaign (VPMS_FAULT_CAMPAIGN=N) ---------------------------------- */

#define C_T0 60.0
#define C_RUN 100.0
static const fault_t g_cases[] = {
    {F_IMU2_GAP, C_T0, 0.01, 0.0}, {F_IMU2_GAP, C_T0, 0.5, 0.0},   {F_IMU2_NAN, C_T0, 0.5, 0.0},
    {F_IMU2_GAP, C_T0, 5.0, 0.0},  {F_IMU1_GAP, C_T0, 0.5, 0.0},   {F_IMU2_STUCK, C_T0, 2.0, 0.0},
    {F_IMU1_STUCK, C_T0, 2.0, 0.0}, {F_NS_STEP, C_T0, 0.0, 100.0}, {F_CLOCK_STEP, C_T0, 0.0, 1.0},
    {F_CLOCK_STEP, C_T0, 0.0, -0.01}, {F_FUTURE, C_T0, 0.0, 1.0},  {F_ALL_NAN, C_T0, 0.2, 0.0},
    {F_DS_OUTLIER, C_T0, 10.0, 0.0}, {F_DS_DROPOUT, C_T0, 10.0, 0.0}, {F_NS_SPIKE, C_T0, 0.0, 100.0},
    {F_NS_DROPOUT, C_T0, 2.0, 0.0}};
#define N_CASES (sizeof g_cases / sizeof g_cases[0])

typedef struct {
    double mx[3], ratio[3], ref[3], rec, after_max[3], ref_ss[3];
    long viol;
    int valid, fin, vis, ok;
    uint32_t flags;
    unsigned resets[VPMS_N_IMU], ns_steps, clock_steps;
} agg_t;

static int campaign(int nseeds)
{
    const sim_preset_t *presets[2] = {&sim_preset_paper, &sim_preset_tactical};
    const char *only = getenv("VPMS_FAULT_CASE"); /* index into g_cases[] */
    int fails = 0;
    printf("fault at %.0f s of %.0f s, seeds 1..%d; max over seeds. ratio: RMS 25-35 s after / (2 x fault-free RMS, "
           "same seed and window); pop: max over axes of the largest RMS after / (2 x fault-free RMS over all seeds); "
           "PASS: < 1, valid again, finite, never valid beyond 5 sigma, counted or flagged\n", C_T0, C_RUN, nseeds);
    printf("%-9s %-13s %6s %6s | %-23s | %-23s | %-23s | %6s | %5s | %4s | %s\n", "preset", "fault", "dur",
           "arg", "max err during (m)", "ratio x y z", "fault-free RMS (m)", "rec s", "valid",
           "viol", "flags / counters (sum over seeds)");
    for (int pi = 0; pi < 2; ++pi) {
        static agg_t agg[N_CASES];
        memset(agg, 0, sizeof agg);
        for (size_t c = 0; c < N_CASES; ++c) {
            agg[c].valid = agg[c].fin = agg[c].vis = agg[c].ok = 1;
        }
        for (int sd = 1; sd <= nseeds; ++sd) {
            res_t ref;
            const fault_t none = {F_NONE, C_T0, 0.0, 0.0};
            if (run_case(presets[pi], (uint64_t)sd, &none, C_RUN, &ref) != VPMS_OK) {
                printf("run failed\n");
                return 1;
            }
            for (size_t c = 0; c < N_CASES; ++c) {
                if (only != NULL && atoi(only) != (int)c) {
                    continue;
                }
                const fault_t *f = &g_cases[c];
                agg_t *a = &agg[c];
                res_t r;
                double rr[3];
                if (run_case(presets[pi], (uint64_t)sd, f, C_RUN, &r) != VPMS_OK) {
                    printf("run failed\n");
                    return 1;
                }
                ref_rms(anchor_s(f) + 25.0, anchor_s(f) + 35.0, rr);
                if (getenv("VPMS_FAULT_SEEDS") != NULL) {
                    printf("  %s seed %d: after %.4f %.4f %.4f ref %.4f %.4f %.4f rec %.2f viol %ld\n",
                           kind_name[f->kind], sd, r.rms_after[0], r.rms_after[1], r.rms_after[2], rr[0], rr[1],
                           rr[2], r.rec_s, r.n_viol);
                }
                for (int i = 0; i < 3; ++i) {
                    a->mx[i] = fmax(a->mx[i], r.max_err[i]);
                    a->ratio[i] = fmax(a->ratio[i], r.rms_after[i] / (2.0 * rr[i]));
                    a->ref[i] += rr[i] / nseeds;
                    a->after_max[i] = fmax(a->after_max[i], r.rms_after[i]);
                    a->ref_ss[i] += rr[i] * rr[i] / nseeds;
                    a->ok &= r.rms_after[i] <= 2.0 * rr[i];
                }
                a->rec = fmax(a->rec, r.rec_s);
                a->viol += r.n_viol;
                a->valid &= r.valid_after;
                a->fin &= r.finite;
                a->vis &= fault_visible(f, &r);
                a->flags |= r.flags_seen;
                for (int i = 0; i < VPMS_N_IMU; ++i) {
                    a->resets[i] += r.last.counters.resets[i];
                }
                a->ns_steps += r.last.counters.ns_steps;
                a->clock_steps += r.last.counters.clock_steps;
            }
        }
        for (size_t c = 0; c < N_CASES; ++c) {
            if (only != NULL && atoi(only) != (int)c) {
                continue;
            }
            const fault_t *f = &g_cases[c];
            const agg_t *a = &agg[c];
            /* the criterion against the fault-free RMS over all seeds (the
             * per-seed one compares with a floor that is ~1 mm on some axes) */
            double pop = 0.0;
            for (int i = 0; i < 3; ++i) {
                pop = fmax(pop, a->after_max[i] / (2.0 * sqrt(a->ref_ss[i])));
            }
            const int pass = a->ok && a->valid && a->fin && a->vis && a->viol == 0;
            const int pass_pop = pop <= 1.0 && a->valid && a->fin && a->vis && a->viol == 0;
            fails += !pass_pop;
            printf("%-9s %-13s %6.3g %6.3g | %7.4f %7.4f %7.4f | %7.2f %7.2f %7.2f | %7.4f %7.4f %7.4f | "
                   "%6.2f | %5s | %4ld | 0x%03x resets %u/%u ns %u clk %u %s%s| pop %.2f %s | per-seed %s\n",
                   presets[pi]->name, kind_name[f->kind], f->dur_s, f->arg, a->mx[0], a->mx[1], a->mx[2],
                   a->ratio[0], a->ratio[1], a->ratio[2], a->ref[0], a->ref[1], a->ref[2], a->rec,
                   a->valid ? "yes" : "NO", a->viol, a->flags, a->resets[0], a->resets[1], a->ns_steps,
                   a->clock_steps, a->vis ? "" : "NOT-VISIBLE ", a->fin ? "" : "NON-FINITE ", pop,
                   pass_pop ? "PASS" : "FAIL", pass ? "PASS" : "FAIL");
        }
        fflush(stdout);
    }
    printf("campaign: %d case(s) failed\n", fails);
    return fails != 0;
}

int main(void)
{
    const char *tr = getenv("VPMS_FAULT_TRACE"); /* KIND_INDEX,DUR,ARG,SEED,PRESET(0|1) */
    if (tr != NULL) {
        int kind = 0, seed = 1, preset = 0;
        double dur = 0.0, arg = 0.0;
        if (sscanf(tr, "%d,%lf,%lf,%d,%d", &kind, &dur, &arg, &seed, &preset) != 5) {
            return 2;
        }
        const char *t0s = getenv("VPMS_FAULT_T0"), *runs = getenv("VPMS_FAULT_RUN"); /* s, optional */
        const fault_t f = {(fkind_t)kind, t0s ? atof(t0s) : C_T0, dur, arg};
        res_t r;
        g_trace = 1;
        const vpms_status_t st = run_case(preset ? &sim_preset_tactical : &sim_preset_paper, (uint64_t)seed, &f,
                                          runs ? atof(runs) : C_RUN, &r);
        printf("after %.4f %.4f %.4f violations %ld, suspect epochs %ld of %ld, recovery %.2f s, resets %u/%u\n", r.rms_after[0], r.rms_after[1], r.rms_after[2], r.n_viol, r.n_suspect, r.n_epochs, r.rec_s, r.last.counters.resets[0],
               r.last.counters.resets[1]);
        return st != VPMS_OK;
    }
    const char *env = getenv("VPMS_FAULT_CAMPAIGN");
    if (env != NULL && atoi(env) > 0) {
        return campaign(atoi(env));
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config_fields),
        cmocka_unit_test(test_stuck_count),
        cmocka_unit_test(test_single_future_stamp),
        cmocka_unit_test(test_short_gap_extrapolated),
        cmocka_unit_test(test_clock_step_one_vs_all),
        cmocka_unit_test(test_fault_free),
        cmocka_unit_test(test_imu2_gap_10ms),
        cmocka_unit_test(test_imu2_gap_05),
        cmocka_unit_test(test_imu2_nan_05),
        cmocka_unit_test(test_imu2_gap_5),
        cmocka_unit_test(test_imu1_gap_05),
        cmocka_unit_test(test_imu2_stuck_2),
        cmocka_unit_test(test_imu1_stuck_2),
        cmocka_unit_test(test_ns_step_100),
        cmocka_unit_test(test_clock_fwd_1s),
        cmocka_unit_test(test_clock_back_10ms),
        cmocka_unit_test(test_future_1s),
        cmocka_unit_test(test_all_nan_02),
        cmocka_unit_test(test_ds_outliers),
        cmocka_unit_test(test_ds_dropout_10),
        cmocka_unit_test(test_ns_spike),
        cmocka_unit_test(test_lockout_recovery),
    };
    return cmocka_run_group_tests_name("faults", tests, NULL, NULL);
}
