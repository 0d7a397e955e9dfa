/* Fault injection of the simulator (tools/sim/fault.h, issue 10): spec parsing,
 * and each kind's effect on the sample stream, read through the wrapper exactly
 * as vpms_run_tick reads it, against the same stream read without faults. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "sim/fault.h"
#include "sim/sim_port.h"

static void test_parse(void **state)
{
    (void)state;
    sim_fault_t f;
    char err[256], buf[128];
    assert_true(sim_fault_parse("imu2_gap:150:0.5", &f, err, sizeof err));
    assert_int_equal(f.kind, SIM_FAULT_IMU2_GAP);
    assert_true(f.t0_s == 150.0 && f.dur_s == 0.5);
    assert_true(sim_fault_anchor_s(&f) == 150.5);
    assert_true(sim_fault_parse("clock_step:10:0:-0.01", &f, err, sizeof err));
    assert_true(f.arg == -0.01 && sim_fault_lasting(f.kind) && sim_fault_anchor_s(&f) == 10.0);
    assert_true(sim_fault_parse("ds_outlier:1:2:0.25/7", &f, err, sizeof err));
    assert_true(f.arg == 0.25 && f.arg2 == 7.0);
    sim_fault_format(&f, buf, sizeof buf);
    assert_string_equal(buf, "ds_outlier:1:2:0.25/7");
    assert_true(sim_fault_parse("ns_step:5:0", &f, err, sizeof err));
    assert_true(f.arg == 100.0); /* the default */
    const char *bad[] = { "imu3_gap:1:1", "imu2_gap:1", "imu2_gap:-1:1", "imu2_gap:1:x",
                          "imu2_gap:1:1:5", "ds_outlier:1:1:0.5", "ds_outlier:1:1:2/3",
                          "clock_step:0.5:0:-1", "imu2_gap:1:1:2:3", "" };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        err[0] = '\0';
        assert_false(sim_fault_parse(bad[i], &f, err, sizeof err));
        assert_true(strlen(err) > 0);
    }
}

/* Read every sensor through a HAL for ticks 0..n (1 kHz), as vpms_run_tick does. */
typedef struct {
    vpms_imu_sample_t imu[2][3001];
    int n_imu[2];
    vpms_ds_sample_t ds[301];
    int n_ds;
    vpms_ns_sample_t ns[31];
    int n_ns;
} stream_t;

static sim_scenario_t g_sc;
static sim_port_t g_port;
static sim_fault_hal_t g_fh;
static stream_t g_clean, g_faulty;

static void read_stream(const sim_fault_t *f, unsigned nf, stream_t *out)
{
    assert_int_equal(sim_scenario_init(&g_sc, &sim_preset_paper, 3u, 0.1, 1000.0), VPMS_OK);
    vpms_hal_t port_hal, hal;
    assert_int_equal(sim_port_init(&g_port, &g_sc, 3000000, &port_hal), VPMS_OK);
    assert_int_equal(sim_fault_hal_init(&g_fh, &port_hal, &sim_preset_paper, f, nf, 3u, &hal),
                     VPMS_OK);
    memset(out, 0, sizeof *out);
    for (int64_t k = 0; k <= 3000; ++k) {
        const int64_t due = k * 1000 + 499;
        sim_port_set_time(&g_port, k * 1000);
        for (int w = 0; w < 2; ++w) {
            vpms_imu_sample_t s;
            while (hal.read_imu(hal.ctx, w, due, &s) == VPMS_OK) {
                assert_true(out->n_imu[w] < 3001);
                out->imu[w][out->n_imu[w]++] = s;
            }
        }
        vpms_ds_sample_t d;
        while (hal.read_ds(hal.ctx, due, &d) == VPMS_OK) {
            out->ds[out->n_ds++] = d;
        }
        vpms_ns_sample_t n;
        while (hal.read_ns(hal.ctx, due, &n) == VPMS_OK) {
            out->ns[out->n_ns++] = n;
        }
    }
}

static void one(const char *spec, stream_t *out)
{
    sim_fault_t f;
    char err[256];
    assert_true(sim_fault_parse(spec, &f, err, sizeof err));
    read_stream(&f, 1, out);
}

static void test_imu_faults(void **state)
{
    (void)state;
    read_stream(NULL, 0, &g_clean);
    assert_int_equal(g_clean.n_imu[1], 3001);
    assert_int_equal(g_clean.n_ds, 301);
    assert_int_equal(g_clean.n_ns, 31);
    /* gap: exactly the samples of [1.0, 1.5) s are missing, the rest identical */
    one("imu2_gap:1:0.5", &g_faulty);
    assert_int_equal(g_faulty.n_imu[1], 3001 - 500);
    assert_int_equal(g_fh.injected[0], 500);
    assert_true(g_faulty.imu[1][999].t_us == 999000 && g_faulty.imu[1][1000].t_us == 1500000);
    assert_memory_equal(&g_faulty.imu[1][1000], &g_clean.imu[1][1500], sizeof g_clean.imu[1][0]);
    assert_int_equal(g_faulty.n_imu[0], 3001);
    /* nan: values NaN, stamps kept, IMU1 untouched */
    one("imu1_nan:2:0.01", &g_faulty);
    assert_true(isnan(g_faulty.imu[0][2005].f_body_mps2[1]) && g_faulty.imu[0][2005].t_us == 2005000);
    assert_false(isnan(g_faulty.imu[0][2010].w_body_rad_s[0]));
    assert_int_equal(g_fh.injected[0], 10);
    assert_memory_equal(&g_faulty.imu[1][2005], &g_clean.imu[1][2005], sizeof g_clean.imu[1][0]);
    /* stuck: bit-identical values of the last sample before T0, fresh stamps */
    one("imu2_stuck:1:0.2", &g_faulty);
    for (int k = 1000; k < 1200; ++k) {
        assert_memory_equal(g_faulty.imu[1][k].w_body_rad_s, g_clean.imu[1][999].w_body_rad_s,
                            sizeof(double[3]));
        assert_memory_equal(g_faulty.imu[1][k].f_body_mps2, g_clean.imu[1][999].f_body_mps2,
                            sizeof(double[3]));
        assert_true(g_faulty.imu[1][k].t_us == (int64_t)k * 1000);
    }
    assert_memory_equal(&g_faulty.imu[1][1200], &g_clean.imu[1][1200], sizeof g_clean.imu[1][0]);
    /* future stamp: one sample, +0.25 s */
    one("future_stamp:1.5:0:0.25", &g_faulty);
    assert_true(g_faulty.imu[1][1500].t_us == 1750000);
    assert_true(g_faulty.imu[1][1501].t_us == 1501000 && g_faulty.imu[1][1499].t_us == 1499000);
    assert_int_equal(g_fh.injected[0], 1);
}

static void test_system_faults(void **state)
{
    (void)state;
    read_stream(NULL, 0, &g_clean);
    /* clock step: every sensor's stamps move by -10 ms from T0 on, values kept */
    one("clock_step:2:0:-0.01", &g_faulty);
    assert_true(g_faulty.imu[0][2000].t_us == 1990000 && g_faulty.imu[1][3000].t_us == 2990000);
    assert_true(g_faulty.ds[200].t_us == 1990000 && g_faulty.ns[20].t_us == 1990000);
    assert_true(g_faulty.ds[199].t_us == 1990000); /* the old 1.99 s sample: now a duplicate */
    assert_memory_equal(g_faulty.imu[0][2500].f_body_mps2, g_clean.imu[0][2500].f_body_mps2,
                        sizeof(double[3]));
    /* NS step: +50 m along (1,1,1)/sqrt(3) from T0 on */
    one("ns_step:1:0:50", &g_faulty);
    for (int k = 0; k < 31; ++k) {
        const double want = k >= 10 ? 50.0 / sqrt(3.0) : 0.0;
        for (int i = 0; i < 3; ++i) {
            assert_true(fabs(g_faulty.ns[k].r_ecef_m[i] - g_clean.ns[k].r_ecef_m[i] - want) < 1e-8);
        }
    }
    /* NS spike: one sample only */
    one("ns_spike:1:0:100", &g_faulty);
    assert_true(fabs(g_faulty.ns[10].r_ecef_m[2] - g_clean.ns[10].r_ecef_m[2] - 100.0 / sqrt(3.0)) < 1e-8);
    assert_memory_equal(g_faulty.ns[11].r_ecef_m, g_clean.ns[11].r_ecef_m, sizeof(double[3]));
    /* dropouts */
    one("ds_dropout:1:1", &g_faulty);
    assert_int_equal(g_faulty.n_ds, 301 - 100);
    one("ns_dropout:0.5:1", &g_faulty);
    assert_int_equal(g_faulty.n_ns, 31 - 10);
    /* all NaN: every sensor in the window */
    one("all_nan:1:0.1", &g_faulty);
    assert_true(isnan(g_faulty.imu[0][1050].w_body_rad_s[2]) && isnan(g_faulty.imu[1][1099].f_body_mps2[0]));
    assert_true(isnan(g_faulty.ds[105].r_k2_ns_m[1]) && isnan(g_faulty.ns[10].a_ns_to_ecef[2][2]));
    assert_false(isnan(g_faulty.ds[110].r_k2_ns_m[1]));
    assert_int_equal(g_fh.injected[0], 100 + 100 + 10 + 1);
    /* DS outliers: half of the samples of [0, 3] s at +-4 white sigmas per axis */
    one("ds_outlier:0:3:0.5/4", &g_faulty);
    int hit = 0;
    const double size = 4.0 * sim_preset_paper.ds.white_sigma_m;
    for (int k = 0; k < 300; ++k) {
        const double d = g_faulty.ds[k].r_k2_ns_m[0] - g_clean.ds[k].r_k2_ns_m[0];
        if (fabs(d) > 1e-12) {
            assert_true(fabs(fabs(d) - size) < 1e-12);
            ++hit;
        }
    }
    assert_int_equal(hit, (int)g_fh.injected[0]);
    assert_true(hit > 150 - 45 && hit < 150 + 45); /* binomial(300, 0.5): +-5 sigma */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse),
        cmocka_unit_test(test_imu_faults),
        cmocka_unit_test(test_system_faults),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
