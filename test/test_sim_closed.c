/* 30 s closed-loop paper scenario through the HAL (tools/sim/sim_port) with asserted
 * error bounds, and byte-identical summary.json for the same seed. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim/run.h"

static sim_run_result_t res_a, res_b;

static void cfg30(sim_run_config_t *rc, uint64_t seed)
{
    sim_run_config_default(rc);
    rc->seed = seed;
    rc->duration_s = 30.0;
    rc->stat_window_s = 10.0;  /* 20-30 s: after the start transient of the high-pass */
}

static char *summary_text(const sim_run_config_t *rc, const sim_run_result_t *r, size_t *len)
{
    char *buf = NULL;
    FILE *f = open_memstream(&buf, len);
    assert_non_null(f);
    assert_int_equal(sim_write_summary(f, rc, r), 1);
    assert_int_equal(fclose(f), 0);
    return buf;
}

static void print_res(const char *tag, const sim_run_result_t *r)
{
    printf("%s: disp %.4g %.4g %.4g dyn %.4g %.4g %.4g vel %.4g %.4g %.4g nees %.3g\n", tag,
           r->disp_rms_m[0], r->disp_rms_m[1], r->disp_rms_m[2], r->dyn_disp_rms_m[0],
           r->dyn_disp_rms_m[1], r->dyn_disp_rms_m[2], r->vel_rms_mps[0], r->vel_rms_mps[1],
           r->vel_rms_mps[2], r->nees_mean);
}

/* Bounds: the 300 s targets are 0.004 m / 0.002 m/s on the settled
 * filter; after 30 s the filter is still converging, so the bounds here are
 * looser (measured, seeds 1 and 2: dyn <= 0.0038 m, vel <= 0.0017 m/s) but still far below an unaided INS
 * (metres after 30 s with 1e-2 rad initial tilt). */
static void check_bounds(const sim_run_result_t *r)
{
    assert_int_equal(r->step_errors, 0);
    assert_int_equal(r->first_error, VPMS_OK);
    for (int i = 0; i < 3; ++i) {
        assert_true(r->dyn_disp_rms_m[i] < 0.008);
        assert_true(r->vel_rms_mps[i] < 0.005);
        assert_true(r->disp_rms_m[i] < 0.10);
        assert_true(r->disp_sigma_m[i] > 0.015 && r->disp_sigma_m[i] < 0.15);
    }
    assert_true(r->nees_mean > 0.5 && r->nees_mean < 30.0);
    assert_true(r->health[2].accepted >= 3000u);   /* DS: 100 Hz x 30 s */
    assert_true(r->health[3].accepted >= 300u);    /* NS: 10 Hz x 30 s */
}

static void test_closed_30s(void **state)
{
    (void)state;
    sim_run_config_t rc;
    cfg30(&rc, 1u);
    assert_int_equal(sim_run(&rc, &res_a), VPMS_OK);
    print_res("seed 1", &res_a);
    check_bounds(&res_a);
    cfg30(&rc, 2u);
    assert_int_equal(sim_run(&rc, &res_b), VPMS_OK);
    print_res("seed 2", &res_b);
    check_bounds(&res_b);
}

/* Same seed -> byte-identical summary.json; another seed -> different. */
static void test_summary_identical(void **state)
{
    (void)state;
    sim_run_config_t rc;
    cfg30(&rc, 7u);
    rc.duration_s = 12.0;
    assert_int_equal(sim_run(&rc, &res_a), VPMS_OK);
    assert_int_equal(sim_run(&rc, &res_b), VPMS_OK);
    size_t la, lb;
    char *a = summary_text(&rc, &res_a, &la);
    char *b = summary_text(&rc, &res_b, &lb);
    assert_true(la > 200u);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    assert_non_null(strstr(a, "\"disp_rms_m\": ["));
    assert_non_null(strstr(a, "\"dyn_disp_rms_m\": ["));
    assert_non_null(strstr(a, "\"nees_mean\": "));
    free(b);
    rc.seed = 8u;
    assert_int_equal(sim_run(&rc, &res_b), VPMS_OK);
    b = summary_text(&rc, &res_b, &lb);
    assert_true(la != lb || memcmp(a, b, la) != 0);
    free(a);
    free(b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_closed_30s),
        cmocka_unit_test(test_summary_identical),
    };
    return cmocka_run_group_tests_name("sim_closed", tests, NULL, NULL);
}
