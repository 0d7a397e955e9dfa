/*
 * Split scheduling (vpms_tick in the 1 kHz context, vpms_epoch in a filter
 * task): outputs independent of when the filter task runs before its
 * hand-off tick (bit for bit), late and skipped epochs counted, accuracy equal
 * to vpms_step's within noise, bad uses refused.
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

#define TICKS 4000 /* 4 s: 400 epochs */

static sim_scenario_t g_sc;
static sim_port_t g_port;
static vpms_t g_sys;
static vpms_output_t g_out[TICKS];

/* When the filter task runs: at each tick right after vpms_tick, only at the
 * tick before the hand-off, only every other tick, not before tick 2000 (then
 * at each tick); or vpms_step instead. */
enum { EP_EVERY, EP_LAST_MOMENT, EP_ODD, EP_LATE_START, EP_STEP };

static void run(int mode, uint64_t seed)
{
    vpms_config_t cfg;
    assert_int_equal(sim_scenario_setup(&g_sc, sim_preset_find("paper"), seed, 0.1, VPMS_CLOSED_LOOP,
                                        &cfg, &g_sys),
                     VPMS_OK);
    vpms_hal_t hal;
    assert_int_equal(sim_port_init(&g_port, &g_sc, (int64_t)TICKS * 1000, &hal), VPMS_OK);
    for (int k = 0; k < TICKS; ++k) {
        sim_port_set_time(&g_port, (int64_t)k * 1000);
        vpms_status_t st;
        if (mode == EP_STEP) {
            st = vpms_run_tick(&g_sys, &hal, &g_out[k]);
        } else {
            st = vpms_run_tick_split(&g_sys, &hal, &g_out[k]);
            /* D = 5 (auto, filter_divisor 10): epochs at k % 10 == 0, hand-off at +5 */
            const int phase = k % 10;
            if (mode == EP_EVERY || (mode == EP_LAST_MOMENT && phase == 4) ||
                (mode == EP_ODD && (k & 1) == 1) || (mode == EP_LATE_START && k >= 2000)) {
                assert_int_equal(vpms_epoch(&g_sys), VPMS_OK);
            }
        }
        assert_int_equal(st, VPMS_OK);
    }
}

/* Any filter-task timing that meets the hand-off gives the same outputs. */
static void test_timing_independent(void **state)
{
    (void)state;
    static vpms_output_t ref[TICKS];
    run(EP_EVERY, 3u);
    memcpy(ref, g_out, sizeof ref);
    assert_int_equal(ref[TICKS - 1].sched.epochs_applied, TICKS / 10);
    assert_int_equal(ref[TICKS - 1].sched.epochs_late, 0);
    assert_int_equal(ref[TICKS - 1].sched.epochs_skipped, 0);
    run(EP_LAST_MOMENT, 3u);
    assert_memory_equal(ref, g_out, sizeof ref);
    run(EP_ODD, 3u);
    assert_memory_equal(ref, g_out, sizeof ref);
    /* corrections land at the hand-off tick, never before */
    for (int k = 1; k < 60; ++k) {
        assert_int_equal(ref[k].filter_updated, k % 10 == 5);
    }
}

/* A filter task that does not run for 2 s: the first epoch is late (counted
 * once), every later epoch tick skipped, nothing applied. When it comes back
 * the pending epoch is applied at the next tick and the next capture's time
 * update covers the whole gap (no interval lost): the filters run on, the
 * outputs settle back within their sigma. */
static void test_late_and_skipped(void **state)
{
    (void)state;
    run(EP_LATE_START, 3u);
    const vpms_output_t *mid = &g_out[1999], *end = &g_out[TICKS - 1];
    assert_int_equal(mid->sched.epochs_applied, 0);
    assert_int_equal(mid->sched.epochs_late, 1);
    assert_int_equal(mid->sched.epochs_skipped, 199);
    /* the task runs after vpms_tick: tick 2000's epoch is skipped too */
    assert_int_equal(g_out[2000].sched.epochs_applied, 0);
    assert_int_equal(g_out[2001].sched.epochs_applied, 1);   /* the stale one, at once */
    assert_int_equal(end->sched.epochs_late, 1);
    assert_int_equal(end->sched.epochs_skipped, 200);
    assert_int_equal(end->sched.epochs_applied, 1 + (TICKS - 2000) / 10 - 1);
    for (int i = 0; i < 3; ++i) {
        assert_true(isfinite(end->disp_body1_m[i]) && end->disp_sigma_m[i] < 1.0);
    }
}

/* Accuracy: split (corrections 5 ms late) against vpms_step on the same seed. */
static void test_same_accuracy(void **state)
{
    (void)state;
    static vpms_output_t step_out[TICKS];
    run(EP_STEP, 5u);
    memcpy(step_out, g_out, sizeof step_out);
    run(EP_EVERY, 5u);
    /* the same data, corrections 5 ticks later: the outputs differ by a small
     * part of their sigma (measured, 2-4 s: rms 0.019, worst 0.12 sigma,
     * while the filter still converges; 300 s runs: README) */
    double worst = 0.0, ss = 0.0;
    int n = 0;
    for (int k = 2000; k < TICKS; ++k) {
        for (int i = 0; i < 3; ++i) {
            const double d = fabs(g_out[k].disp_body1_m[i] - step_out[k].disp_body1_m[i]) /
                             step_out[k].disp_sigma_m[i];
            worst = d > worst ? d : worst;
            ss += d * d;
            ++n;
        }
    }
    const double rms = sqrt(ss / n);
    printf("split vs step, |d disp| / sigma: rms %.3g, worst %.3g\n", rms, worst);
    assert_true(rms < 0.1);
    assert_true(worst < 0.3);
    assert_true(worst > 0.0); /* it is a different schedule, not a copy */
}

/* The hand-off tick: a configured D (3) instead of the automatic
 * filter_divisor / 2, and the automatic 1 with an epoch at every tick. */
static void test_apply_ticks(void **state)
{
    (void)state;
    const uint32_t div[2] = { 10u, 1u }, d[2] = { 3u, 0u };
    for (int c = 0; c < 2; ++c) {
        vpms_config_t cfg;
        assert_int_equal(sim_scenario_setup(&g_sc, sim_preset_find("paper"), 3u, 0.1, VPMS_CLOSED_LOOP,
                                            &cfg, &g_sys), VPMS_OK);
        cfg.filter_divisor = div[c];
        cfg.epoch_apply_ticks = d[c];
        assert_int_equal(vpms_init(&g_sys, &cfg, &g_sc.nav_init[0], &g_sc.nav_init[1]), VPMS_OK);
        vpms_hal_t hal;
        assert_int_equal(sim_port_init(&g_port, &g_sc, 200000, &hal), VPMS_OK);
        for (int k = 0; k < 200; ++k) {
            sim_port_set_time(&g_port, (int64_t)k * 1000);
            assert_int_equal(vpms_run_tick_split(&g_sys, &hal, &g_out[k]), VPMS_OK);
            assert_int_equal(vpms_epoch(&g_sys), VPMS_OK);
            const int due = c == 0 ? (k % 10 == 3) : (k >= 1);
            assert_int_equal(g_out[k].filter_updated, due);
        }
        assert_int_equal(g_out[199].sched.epochs_late, 0);
        assert_int_equal(g_out[199].sched.epochs_skipped, 0);
        assert_int_equal(g_out[199].sched.epochs_applied, c == 0 ? 20 : 199);
    }
}

static void test_refused(void **state)
{
    (void)state;
    vpms_config_t cfg;
    assert_int_equal(sim_scenario_setup(&g_sc, sim_preset_find("paper"), 1u, 0.1, VPMS_OPEN_LOOP, &cfg,
                                        &g_sys),
                     VPMS_OK);
    vpms_output_t out;
    assert_int_equal(vpms_tick(&g_sys, &out), VPMS_E_CONFIG);
    assert_int_equal(vpms_epoch(&g_sys), VPMS_E_CONFIG);
    assert_int_equal(vpms_tick(NULL, &out), VPMS_E_NULL);
    assert_int_equal(vpms_epoch(NULL), VPMS_E_NULL);
    const char *bad = NULL;
    cfg.correction = VPMS_CLOSED_LOOP;
    cfg.epoch_apply_ticks = cfg.filter_divisor + 1u;
    assert_int_equal(vpms_config_validate(&cfg, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad, "epoch_apply_ticks");
    cfg.epoch_apply_ticks = cfg.filter_divisor;
    assert_int_equal(vpms_config_validate(&cfg, &bad), VPMS_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_timing_independent),
        cmocka_unit_test(test_late_and_skipped),
        cmocka_unit_test(test_same_accuracy),
        cmocka_unit_test(test_refused),
        cmocka_unit_test(test_apply_ticks),
    };
    return cmocka_run_group_tests_name("sched", tests, NULL, NULL);
}
