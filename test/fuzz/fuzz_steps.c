/* libFuzzer target: push/step call sequences (the system layer, src/vpms.c).
 * The paper scenario is set up once, run 2 s, and snapshotted; its samples for
 * the next FZ_TICKS ticks are recorded. Each input replays up to FZ_TICKS ticks
 * from the snapshot; each input byte is one tick: push that tick's samples
 * (IMU1, IMU2, and the DS and NS when due) and step, with the byte choosing a
 * corruption: drop a sample, NaN/Inf/huge values, stamp shifts (past, future,
 * duplicate), pushes without a step, steps without pushes, a held (stuck)
 * sample, extra pushes into a full queue, NULL arguments, the wrong IMU index.
 * Oracle: every status in the documented set for its call; outputs finite on
 * every step (disp, vel, acc, dynamic displacement, sigmas, covariance); the
 * tick advances by one per step; health and integrity counters never
 * decrease; every counted push rejection shows in the sensor's counters;
 * valid == (integrity == 0), ds_age_s finite and >= 0; misuse (NULL, a bad
 * IMU index) leaves the state bit for bit as it was; and the integrity rule of
 * issue 10 against the scenario's truth: while no wrong-but-plausible input
 * has been accepted (a corrupted value, a shifted or future stamp or a stuck
 * repeat that a push took: the library cannot know those), an output flagged
 * valid is within 5 of its sigmas of the truth on every axis. Gaps, NaN/Inf,
 * out-of-range values, duplicates, missing steps and extra steps are checked
 * against it. ASan + UBSan report memory and UB. */
#include <math.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sim/scenario.h"
#include "vpms/vpms.h"

#define REQUIRE(c) do { if (!(c)) { abort(); } } while (0)
#define FZ_TICKS 96
#define WARM_TICKS 2000

static sim_scenario_t g_sc;
static vpms_t g_sys0, g_sys;
static vpms_imu_sample_t g_imu[FZ_TICKS][2];
static vpms_ds_sample_t g_ds[FZ_TICKS];
static vpms_ns_sample_t g_ns[FZ_TICKS];
static int g_has_ds[FZ_TICKS], g_has_ns[FZ_TICKS];
/* truth of the outputs at the ticks an input can reach (2 steps per byte at most) */
#define TRUTH_TICKS (2 * FZ_TICKS + 2)
static double g_truth[TRUTH_TICKS][3];
static int g_ready;

static void push_tick_samples(vpms_t *s, int k)
{
    REQUIRE(vpms_push_imu(s, VPMS_IMU1, &g_imu[k][0]) == VPMS_OK);
    REQUIRE(vpms_push_imu(s, VPMS_IMU2, &g_imu[k][1]) == VPMS_OK);
    if (g_has_ds[k]) {
        REQUIRE(vpms_push_ds(s, &g_ds[k]) == VPMS_OK);
    }
    if (g_has_ns[k]) {
        REQUIRE(vpms_push_ns(s, &g_ns[k]) == VPMS_OK);
    }
}

static void setup(void)
{
    vpms_config_t cfg;
    REQUIRE(sim_scenario_setup(&g_sc, &sim_preset_paper, 1u, 0.1, VPMS_CLOSED_LOOP, &cfg, &g_sys0) ==
            VPMS_OK);
    vpms_output_t out;
    for (int k = 0; k < WARM_TICKS + FZ_TICKS; ++k) {
        const int64_t t = (int64_t)k * 1000;
        const int j = k - WARM_TICKS;
        vpms_imu_sample_t a, b;
        vpms_ds_sample_t d;
        vpms_ns_sample_t n;
        REQUIRE(sim_imu_sample(&g_sc, VPMS_IMU1, t, &a) == VPMS_OK);
        REQUIRE(sim_imu_sample(&g_sc, VPMS_IMU2, t, &b) == VPMS_OK);
        const int hd = k % 10 == 0, hn = k % 100 == 0;
        if (hd) {
            REQUIRE(sim_ds_sample(&g_sc, t, &d) == VPMS_OK);
        }
        if (hn) {
            REQUIRE(sim_ns_sample(&g_sc, t, &n) == VPMS_OK);
        }
        if (j >= 0) {
            g_imu[j][0] = a;
            g_imu[j][1] = b;
            g_ds[j] = d;
            g_ns[j] = n;
            g_has_ds[j] = hd;
            g_has_ns[j] = hn;
            continue;
        }
        REQUIRE(vpms_push_imu(&g_sys0, VPMS_IMU1, &a) == VPMS_OK);
        REQUIRE(vpms_push_imu(&g_sys0, VPMS_IMU2, &b) == VPMS_OK);
        if (hd) {
            REQUIRE(vpms_push_ds(&g_sys0, &d) == VPMS_OK);
        }
        if (hn) {
            REQUIRE(vpms_push_ns(&g_sys0, &n) == VPMS_OK);
        }
        REQUIRE(vpms_step(&g_sys0, &out) == VPMS_OK);
    }
    for (int j = 0; j < TRUTH_TICKS; ++j) {
        sim_truth_t tr;
        REQUIRE(sim_truth_eval(&g_sc, (int64_t)(WARM_TICKS + j) * 1000, &tr) == VPMS_OK);
        memcpy(g_truth[j], tr.disp_body1_m, sizeof g_truth[j]);
    }
    g_ready = 1;
}

static int push_ok(vpms_status_t st)
{
    return st == VPMS_OK || st == VPMS_E_NONFINITE || st == VPMS_E_RANGE || st == VPMS_E_TIME ||
           st == VPMS_E_FULL;
}

static void check_out(const vpms_output_t *o)
{
    for (int i = 0; i < 3; ++i) {
        REQUIRE(isfinite(o->disp_body1_m[i]) && isfinite(o->vel_body1_mps[i]));
        REQUIRE(isfinite(o->acc_body1_mps2[i]) && isfinite(o->dyn_disp_body1_m[i]));
        REQUIRE(isfinite(o->disp_sigma_m[i]) && o->disp_sigma_m[i] >= 0.0);
        REQUIRE(isfinite(o->vel_sigma_mps[i]) && isfinite(o->acc_sigma_mps2[i]));
    }
    for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) {
            REQUIRE(isfinite(o->dispvel_cov[i][j]));
        }
    }
}

static uint32_t push_rejections(const vpms_sensor_health_t *h)
{
    return h->rejected_nonfinite + h->rejected_range + h->rejected_time + h->rejected_late +
           h->rejected_full + h->rejected_stuck;
}

static double corrupt_value(double v, uint8_t c)
{
    switch (c % 6u) {
    case 0: return NAN;
    case 1: return (c & 8u) ? INFINITY : -INFINITY;
    case 2: return v * 1e6;
    case 3: return -v;
    case 4: return v + ((double)(c >> 3) - 16.0) * 0.5;
    default: return 1e300;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!g_ready) {
        setup();
    }
    memcpy(&g_sys, &g_sys0, sizeof g_sys);
    vpms_output_t out, prev;
    memset(&prev, 0, sizeof prev);
    int have_prev = 0;
    uint32_t rejected[VPMS_N_SENSORS] = { 0, 0, 0, 0 };
    int64_t shift_us = 0;
    vpms_imu_sample_t held[2];
    int have_held = 0;
    int tainted = 0; /* a wrong but plausible input was accepted: no truth check from here */
    size_t pos = 0;
    for (int k = 0; k < FZ_TICKS && pos < size; ++k) {
        const uint8_t op = data[pos++];
        const uint8_t arg = pos < size ? data[pos] : 0u;
        vpms_imu_sample_t imu[2] = { g_imu[k][0], g_imu[k][1] };
        vpms_ds_sample_t ds = g_ds[k];
        vpms_ns_sample_t ns = g_ns[k];
        int push_imu[2] = { 1, 1 }, push_ds = g_has_ds[k], push_ns = g_has_ns[k];
        int steps = 1, repeat = 1;
        int bent[4] = { 0, 0, 0, 0 }; /* sample carries a wrong value or stamp: IMU1, IMU2, DS, NS */
        switch (op & 0x0Fu) {
        case 0: case 1: case 2: break;              /* a clean tick */
        case 3: push_imu[op >> 7] = 0; break;        /* IMU gap */
        case 4: {                                    /* corrupt one IMU value */
            const int w = (arg >> 7) & 1, c = (arg >> 4) & 7;
            double *v = c < 3 ? &imu[w].w_body_rad_s[c] : &imu[w].f_body_mps2[c % 3];
            *v = corrupt_value(*v, (uint8_t)(op >> 4));
            bent[w] = 1;
            ++pos;
            break;
        }
        case 5: ds.r_k2_ns_m[arg % 3] = corrupt_value(ds.r_k2_ns_m[arg % 3], (uint8_t)(op >> 4)); bent[2] = 1; ++pos; break;
        case 6: {                                    /* corrupt the NS */
            double *v = (arg & 1u) ? &ns.u_ecef_mps[arg % 3] : &ns.r_ecef_m[(arg >> 1) % 3];
            if (arg & 0x80u) {
                v = &ns.a_ns_to_ecef[arg % 3][(arg >> 2) % 3];
            }
            *v = corrupt_value(*v, (uint8_t)(op >> 4));
            bent[3] = 1;
            ++pos;
            break;
        }
        case 7: shift_us += ((int64_t)(int8_t)arg) * (int64_t)((op >> 4) + 1) * 100; ++pos; break;
        case 8: steps = 0; break;                    /* pushes without a step */
        case 9: push_imu[0] = push_imu[1] = push_ds = push_ns = 0; break; /* step, no samples */
        case 10: repeat = 2 + (op >> 4); break;       /* duplicate pushes: E_TIME */
        case 11:                                     /* stuck: the held sample, fresh stamp */
            if (have_held) {
                for (int w = 0; w < 2; ++w) {
                    memcpy(imu[w].w_body_rad_s, held[w].w_body_rad_s, sizeof imu[w].w_body_rad_s);
                    memcpy(imu[w].f_body_mps2, held[w].f_body_mps2, sizeof imu[w].f_body_mps2);
                    bent[w] = 1;
                }
            }
            break;
        case 12:                                     /* one sample far in the future */
            imu[(op >> 4) & 1].t_us += (int64_t)(arg + 1) * 10000;
            bent[(op >> 4) & 1] = 1;
            ++pos;
            break;
        case 13: {                                   /* API misuse: rejected, state untouched */
            static vpms_t before;
            memcpy(&before, &g_sys, sizeof before);
            REQUIRE(vpms_push_imu(&g_sys, 2 + (op >> 4), &imu[0]) == VPMS_E_RANGE);
            REQUIRE(vpms_push_imu(&g_sys, -1 - (op >> 4), &imu[0]) == VPMS_E_RANGE);
            REQUIRE(vpms_push_imu(&g_sys, VPMS_IMU1, NULL) == VPMS_E_NULL);
            REQUIRE(vpms_push_ds(NULL, &ds) == VPMS_E_NULL);
            REQUIRE(vpms_push_ns(&g_sys, NULL) == VPMS_E_NULL);
            REQUIRE(vpms_step(NULL, &out) == VPMS_E_NULL);
            REQUIRE(memcmp(&before, &g_sys, sizeof before) == 0);
            break;
        }
        case 14: steps = 2; break;                   /* a tick without samples after this one */
        default: push_ds = push_ns = 0; break;       /* aiding lost this tick */
        }
        if (!have_held) {
            held[0] = g_imu[k][0];
            held[1] = g_imu[k][1];
            have_held = 1;
        }
        if (shift_us != 0) {
            bent[0] = bent[1] = bent[2] = bent[3] = 1; /* stamps off the truth's clock */
        }
        for (int w = 0; w < 2; ++w) {
            imu[w].t_us += shift_us;
        }
        ds.t_us += shift_us;
        ns.t_us += shift_us;
        for (int r = 0; r < repeat; ++r) {
            for (int w = 0; w < 2; ++w) {
                if (push_imu[w]) {
                    const vpms_status_t st = vpms_push_imu(&g_sys, w, &imu[w]);
                    REQUIRE(push_ok(st));
                    rejected[w] += st != VPMS_OK;
                    tainted |= st == VPMS_OK && bent[w];
                }
            }
            if (push_ds) {
                const vpms_status_t st = vpms_push_ds(&g_sys, &ds);
                REQUIRE(push_ok(st));
                rejected[VPMS_SENSOR_DS] += st != VPMS_OK;
                tainted |= st == VPMS_OK && bent[2];
            }
            if (push_ns) {
                const vpms_status_t st = vpms_push_ns(&g_sys, &ns);
                REQUIRE(push_ok(st));
                rejected[VPMS_SENSOR_NS] += st != VPMS_OK;
                tainted |= st == VPMS_OK && bent[3];
            }
        }
        for (int s = 0; s < steps; ++s) {
            const int64_t next = vpms_next_tick_us(&g_sys);
            const vpms_status_t st = vpms_step(&g_sys, &out);
            REQUIRE(st == VPMS_OK || st == VPMS_E_NOT_POSDEF || st == VPMS_E_RANGE ||
                    st == VPMS_E_NONFINITE || st == VPMS_E_SIZE || st == VPMS_E_GATE);
            REQUIRE(out.t_us == next);
            check_out(&out);
            REQUIRE(out.valid == (out.integrity == 0u));
            REQUIRE(isfinite(out.ds_age_s) && out.ds_age_s >= 0.0);
            const int64_t j = out.t_us / 1000 - WARM_TICKS;
            if (!tainted && out.valid && j >= 0 && j < TRUTH_TICKS) {
                for (int i = 0; i < 3; ++i) {
                    const double e = fabs(out.disp_body1_m[i] - g_truth[j][i]);
                    if (!(e <= 5.0 * out.disp_sigma_m[i])) {
                        fprintf(stderr, "valid but wrong: axis %d error %.6g m, sigma %.6g m (tick %lld)\n", i, e,
                                out.disp_sigma_m[i], (long long)j);
                        abort();
                    }
                }
            }
            for (int j = 0; j < VPMS_N_SENSORS; ++j) {
                if (push_rejections(&out.health[j]) < rejected[j]) { fprintf(stderr, "sensor %d: %u push rejections returned, counters %u (tick %d)\n", j, rejected[j], push_rejections(&out.health[j]), k); abort(); }
                if (have_prev) {
                    const uint32_t *a = (const uint32_t *)(const void *)&out.health[j];
                    const uint32_t *b = (const uint32_t *)(const void *)&prev.health[j];
                    for (size_t f = 0; f < sizeof out.health[j] / sizeof(uint32_t); ++f) {
                        REQUIRE(a[f] >= b[f]);
                    }
                    REQUIRE(out.tick == prev.tick + 1u);
                }
            }
            if (have_prev) {
                const uint32_t *a = (const uint32_t *)(const void *)&out.counters;
                const uint32_t *b = (const uint32_t *)(const void *)&prev.counters;
                for (size_t f = 0; f < sizeof out.counters / sizeof(uint32_t); ++f) {
                    REQUIRE(a[f] >= b[f]);
                }
            }
            prev = out;
            have_prev = 1;
        }
    }
    return 0;
}
