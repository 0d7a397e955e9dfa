/*
 * The LCM port (port/lcm/lcm_port.h) and streamer (lcm_stream.h), in process:
 *  - memq end to end: the streamed scenario through the port gives, tick by
 *    tick, the offline simulator's outputs bit for bit; every sample sent is
 *    received (sequence numbers);
 *  - malformed packets (truncated, wrong fingerprint, NaN/Inf fields, bad
 *    status, wrong sensor id, duplicate and old sequence numbers, garbage)
 *    are counted exactly and dropped; the outputs stay bit-for-bit those of
 *    the clean offline run;
 *  - a gap in the sequence is counted (port gaps, port timeouts, library
 *    "missing") and never hidden;
 *  - a recorded log (file:// provider) replayed twice at speed=0 gives the
 *    same outputs twice, bit for bit, equal to the offline run.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "lcm/lcm_port.h"
#include "lcm/lcm_ref.h"
#include "lcm/lcm_stream.h"

#define DURATION_S 2.0
#define SEED 11u

static vlcm_port_t g_port;
static vlcm_stream_t g_stream;
static vlcm_ref_t g_ref;
static vpms_t g_sys;
static sim_scenario_t g_sc;

typedef struct {
    lcm_t *lcm;
    vpms_config_t cfg;
    vpms_hal_t hal;
} rig_t;

static void rig_open(rig_t *r, const char *url, int with_stream)
{
    r->lcm = lcm_create(url);
    assert_non_null(r->lcm);
    assert_int_equal(sim_scenario_setup(&g_sc, &sim_preset_paper, SEED, 0.1, VPMS_CLOSED_LOOP,
                                         &r->cfg, &g_sys),
                     VPMS_OK);
    vlcm_channels_t ch;
    vlcm_channels_default(&ch, NULL);
    assert_int_equal(vlcm_port_init(&g_port, r->lcm, &ch, &r->cfg, &r->hal), VPMS_OK);
    assert_int_equal(vlcm_ref_init(&g_ref, &sim_preset_paper, SEED, DURATION_S, 0.1,
                                   VPMS_CLOSED_LOOP),
                     VPMS_OK);
    if (with_stream) {
        vlcm_stream_config_t sc;
        vlcm_stream_config_default(&sc);
        sc.seed = SEED;
        sc.duration_s = DURATION_S;
        sc.speed = 0.0;
        assert_int_equal(vlcm_stream_init(&g_stream, &sc), VPMS_OK);
    }
}

static void rig_close(rig_t *r)
{
    vlcm_port_close(&g_port);
    lcm_destroy(r->lcm);
}

/* One tick of the port-fed system; returns the output's diff against the
 * reference tick (NULL = equal). */
static const char *tick_and_compare(rig_t *r, vpms_status_t *wait_st)
{
    static vpms_output_t out, ref;
    *wait_st = vlcm_port_wait_tick(&g_port, vlcm_port_due_us(&g_sys, &r->cfg), 0);
    vlcm_port_tick_begin(&g_port);
    (void)vpms_run_tick(&g_sys, &r->hal, &out);
    assert_int_equal(vlcm_ref_step(&g_ref, &ref), VPMS_OK);
    return vlcm_output_diff(&out, &ref);
}

static void test_memq_end_to_end(void **state)
{
    (void)state;
    rig_t r;
    rig_open(&r, "memq://", 1);
    int64_t ticks = 0, equal = 0;
    while (vlcm_stream_tick(&g_stream, r.lcm) == VPMS_OK) {
        vpms_status_t ws;
        const char *diff = tick_and_compare(&r, &ws);
        assert_int_equal(ws, VPMS_OK);
        if (diff != NULL) {
            fail_msg("tick %lld differs in %s", (long long)ticks, diff);
        }
        ++equal;
        ++ticks;
    }
    assert_int_equal(ticks, 2001); /* ticks 0..2000 */
    assert_int_equal(equal, 2001);
    const uint64_t expect[4] = {2001, 2001, 201, 21};
    for (int k = 0; k < VLCM_N_SENSORS; ++k) {
        assert_int_equal(g_stream.res.sent[k], expect[k]);
        assert_int_equal(g_port.cnt[k].received, expect[k]);
        assert_int_equal(g_port.cnt[k].delivered, expect[k]);
        assert_int_equal(g_port.cnt[k].seq_gaps, 0);
        assert_int_equal(g_port.cnt[k].timeouts, 0);
        assert_int_equal(g_port.cnt[k].decode_errors + g_port.cnt[k].nonfinite +
                             g_port.cnt[k].seq_rejected + g_port.cnt[k].overflow,
                         0);
    }
    rig_close(&r);
}

/* Publish raw bytes on a channel. */
static void raw(lcm_t *lcm, const char *ch, const void *buf, int n)
{
    assert_int_equal(lcm_publish(lcm, ch, buf, (unsigned)n), 0);
}

static void test_malformed_dropped_and_counted(void **state)
{
    (void)state;
    rig_t r;
    rig_open(&r, "memq://", 1);
    uint64_t inj_trunc = 0, inj_fp = 0, inj_nan = 0, inj_status = 0, inj_dup = 0, inj_garbage = 0;
    uint8_t buf[1024];
    vpms_imu_msg_t last_imu1;
    memset(&last_imu1, 0, sizeof last_imu1);
    int have_last = 0;
    int64_t ticks = 0;
    for (;;) {
        const int64_t k = g_stream.k;
        /* before this tick's genuine data: bad packets of every kind */
        if (k % 7 == 3) { /* truncated IMU1 message */
            vpms_imu_msg_t m;
            memset(&m, 0, sizeof m);
            const int n = vpms_imu_msg_t_encode(buf, 0, (int)sizeof buf, &m);
            raw(r.lcm, "VPMS_IMU1", buf, n - 1 - (int)(k % 13));
            ++inj_trunc;
        }
        if (k % 11 == 5) { /* an NS message on the DS channel: wrong fingerprint */
            vpms_ns_msg_t m;
            memset(&m, 0, sizeof m);
            m.seq = k;
            const int n = vpms_ns_msg_t_encode(buf, 0, (int)sizeof buf, &m);
            raw(r.lcm, "VPMS_DS", buf, n);
            ++inj_fp;
        }
        if (k % 5 == 1) { /* NaN / Inf fields with a plausible seq and time */
            vpms_imu_msg_t m;
            memset(&m, 0, sizeof m);
            m.sensor_id = 1;
            m.seq = k;
            m.t_us = k * 1000;
            m.f_body_mps2[k % 3] = (k % 2) ? NAN : -INFINITY;
            assert_int_equal(vpms_imu_msg_t_publish(r.lcm, "VPMS_IMU2", &m), 0);
            vpms_ns_msg_t n;
            memset(&n, 0, sizeof n);
            n.seq = k / 100;
            n.a_ns_to_ecef[1][1] = NAN;
            assert_int_equal(vpms_ns_msg_t_publish(r.lcm, "VPMS_NS", &n), 0);
            inj_nan += 2;
        }
        if (k % 9 == 2) { /* self-flagged sample and a wrong sensor id */
            vpms_imu_msg_t m;
            memset(&m, 0, sizeof m);
            m.sensor_id = 0;
            m.seq = k;
            m.t_us = k * 1000;
            m.status = 4;
            assert_int_equal(vpms_imu_msg_t_publish(r.lcm, "VPMS_IMU1", &m), 0);
            m.status = 0;
            m.sensor_id = 0; /* IMU1's id on IMU2's channel */
            assert_int_equal(vpms_imu_msg_t_publish(r.lcm, "VPMS_IMU2", &m), 0);
            inj_status += 2;
        }
        if (k % 17 == 9 && have_last) { /* the previous IMU1 message again */
            assert_int_equal(vpms_imu_msg_t_publish(r.lcm, "VPMS_IMU1", &last_imu1), 0);
            ++inj_dup;
        }
        if (k % 23 == 0) { /* garbage */
            for (int i = 0; i < 40; ++i) {
                buf[i] = (uint8_t)(i * 37 + k);
            }
            raw(r.lcm, "VPMS_NS", buf, 40);
            raw(r.lcm, "VPMS_IMU2", buf, 0);
            inj_garbage += 2;
        }
        if (vlcm_stream_tick(&g_stream, r.lcm) != VPMS_OK) {
            break;
        }
        /* remember this tick's genuine IMU1 message for a later duplicate */
        vpms_imu_sample_t s;
        memset(&s, 0, sizeof s);
        s.t_us = k * 1000;
        vlcm_imu_to_msg(&s, 0, k, &last_imu1);
        have_last = 1;
        vpms_status_t ws;
        const char *diff = tick_and_compare(&r, &ws);
        assert_int_equal(ws, VPMS_OK);
        if (diff != NULL) {
            fail_msg("tick %lld differs in %s", (long long)ticks, diff);
        }
        ++ticks;
    }
    assert_int_equal(ticks, 2001);
    while (lcm_handle_timeout(r.lcm, 0) > 0) {
        /* the packets injected after the last tick */
    }
    const vlcm_counters_t *c = g_port.cnt;
    /* decode errors: truncated IMU1, NS-on-DS, garbage on NS and IMU2 */
    assert_int_equal(c[VLCM_IMU1].decode_errors, inj_trunc);
    assert_int_equal(c[VLCM_DS].decode_errors, inj_fp);
    assert_int_equal(c[VLCM_NS].decode_errors + c[VLCM_IMU2].decode_errors, inj_garbage);
    assert_int_equal(c[VLCM_IMU2].nonfinite + c[VLCM_NS].nonfinite, inj_nan);
    assert_int_equal(c[VLCM_IMU1].status_bad + c[VLCM_IMU2].status_bad, inj_status);
    assert_int_equal(c[VLCM_IMU1].seq_rejected, inj_dup);
    assert_true(inj_trunc > 200 && inj_fp > 100 && inj_nan > 700 && inj_dup > 100);
    const uint64_t expect[4] = {2001, 2001, 201, 21};
    for (int k = 0; k < VLCM_N_SENSORS; ++k) {
        assert_int_equal(c[k].delivered, expect[k]);
        assert_int_equal(c[k].seq_gaps, 0);
        assert_int_equal(c[k].timeouts, 0);
    }
    rig_close(&r);
}

static void test_gap_counted(void **state)
{
    (void)state;
    rig_t r;
    rig_open(&r, "memq://", 0);
    static vpms_output_t out;
    /* IMU1 samples 100, 101, 102 never arrive; the rest is complete */
    for (int64_t k = 0; k <= 300; ++k) {
        vpms_imu_sample_t s;
        vpms_imu_msg_t m;
        for (int i = 0; i < VPMS_N_IMU; ++i) {
            assert_int_equal(sim_imu_sample(&g_sc, i, k * 1000, &s), VPMS_OK);
            if (i == 0 && k >= 100 && k <= 102) {
                continue;
            }
            vlcm_imu_to_msg(&s, i, k, &m);
            assert_int_equal(vpms_imu_msg_t_publish(r.lcm, i == 0 ? "VPMS_IMU1" : "VPMS_IMU2", &m), 0);
        }
        if (k % 10 == 0) {
            vpms_ds_sample_t d;
            vpms_ds_msg_t dm;
            assert_int_equal(sim_ds_sample(&g_sc, k * 1000, &d), VPMS_OK);
            vlcm_ds_to_msg(&d, k / 10, &dm);
            assert_int_equal(vpms_ds_msg_t_publish(r.lcm, "VPMS_DS", &dm), 0);
        }
        if (k % 100 == 0) {
            vpms_ns_sample_t n;
            vpms_ns_msg_t nm;
            assert_int_equal(sim_ns_sample(&g_sc, k * 1000, &n), VPMS_OK);
            vlcm_ns_to_msg(&n, k / 100, &nm);
            assert_int_equal(vpms_ns_msg_t_publish(r.lcm, "VPMS_NS", &nm), 0);
        }
        const vpms_status_t ws = vlcm_port_wait_tick(&g_port, vlcm_port_due_us(&g_sys, &r.cfg), 0);
        assert_int_equal(ws, (k >= 100 && k <= 102) ? VPMS_E_TIME : VPMS_OK);
        (void)vpms_run_tick(&g_sys, &r.hal, &out);
    }
    assert_int_equal(g_port.cnt[VLCM_IMU1].seq_gaps, 3);
    assert_int_equal(g_port.cnt[VLCM_IMU1].timeouts, 3);
    assert_int_equal(g_port.cnt[VLCM_IMU1].delivered, 298);
    assert_int_equal(g_port.cnt[VLCM_IMU2].seq_gaps, 0);
    assert_int_equal(g_port.cnt[VLCM_IMU2].timeouts, 0);
    assert_int_equal(out.health[VPMS_SENSOR_IMU1].missing, 3);
    assert_int_equal(out.health[VPMS_SENSOR_IMU1].accepted, 298);
    assert_int_equal(out.health[VPMS_SENSOR_IMU2].missing, 0);
    /* the health message carries the port's counters */
    static vpms_health_msg_t hm;
    vlcm_health_to_msg(&out, g_port.cnt, 0, 0, &hm);
    assert_int_equal(hm.sensor[0].port_seq_gaps, 3);
    assert_int_equal(hm.sensor[0].port_timeouts, 3);
    assert_int_equal(hm.sensor[0].missing, 3);
    rig_close(&r);
}

/* Replay the log at path once; the outputs of every tick go to outs. */
static int64_t replay_once(const char *path, vpms_output_t *outs, int64_t max)
{
    char url[512];
    snprintf(url, sizeof url, "file://%s?speed=0", path);
    rig_t r;
    rig_open(&r, url, 0);
    int64_t n = 0;
    while (n < max) {
        const vpms_status_t ws = vlcm_port_wait_tick(&g_port, vlcm_port_due_us(&g_sys, &r.cfg), -1);
        if (ws == VPMS_E_EMPTY) {
            break;
        }
        assert_int_equal(ws, VPMS_OK);
        memset(&outs[n], 0, sizeof outs[n]);
        (void)vpms_run_tick(&g_sys, &r.hal, &outs[n]);
        static vpms_output_t ref;
        assert_int_equal(vlcm_ref_step(&g_ref, &ref), VPMS_OK);
        assert_null(vlcm_output_diff(&outs[n], &ref));
        ++n;
        if (n == 2001) {
            break; /* the last tick: the log holds no later data */
        }
    }
    rig_close(&r);
    return n;
}

static void test_replay_twice_bit_for_bit(void **state)
{
    (void)state;
    char path[] = "/tmp/vpms-lcm-replay-XXXXXX";
    const int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    char url[512];
    snprintf(url, sizeof url, "file://%s?mode=w", path);
    lcm_t *w = lcm_create(url);
    assert_non_null(w);
    vlcm_stream_config_t sc;
    vlcm_stream_config_default(&sc);
    sc.seed = SEED;
    sc.duration_s = DURATION_S;
    sc.speed = 0.0;
    vlcm_stream_result_t res;
    assert_int_equal(vlcm_stream_run(w, &sc, &res), VPMS_OK);
    lcm_destroy(w);
    assert_int_equal(res.sent[0], 2001);
    vpms_output_t *a = calloc(2001, sizeof *a), *b = calloc(2001, sizeof *b);
    assert_non_null(a);
    assert_non_null(b);
    assert_int_equal(replay_once(path, a, 2001), 2001);
    assert_int_equal(replay_once(path, b, 2001), 2001);
    for (int64_t i = 0; i < 2001; ++i) {
        assert_null(vlcm_output_diff(&a[i], &b[i]));
    }
    free(a);
    free(b);
    unlink(path);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_memq_end_to_end),
        cmocka_unit_test(test_malformed_dropped_and_counted),
        cmocka_unit_test(test_gap_counted),
        cmocka_unit_test(test_replay_twice_bit_for_bit),
    };
    return cmocka_run_group_tests_name("lcm_port", tests, NULL, NULL);
}
