/* Cost of the error-model functions per call (instructions under callgrind):
 * the structured discretisation (eq. 7.4) of both filters at N = 3 and N = 6,
 * one accumulator step, and the IMU2 measurement (innovation + H + L1).
 * The linearisation point is a vibrating wing tip (|w| ~ 1 rad/s, |n| ~ 15 m/s^2). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench.h"
#include "vpms/errmodel.h"
#include "vpms/geodesy.h"
#include "vpms/vmath.h"

#define ITERS 2000L

enum { C_DISC2_N3, C_DISC1_N3, C_DISC2_N6, C_ACCUM, C_MEAS2, C_COUNT };
static const char *const k_keys[C_COUNT] = {
    "em_discretize_imu2_n3_instr", "em_discretize_imu1_n3_instr", "em_discretize_imu2_n6_instr",
    "em_accum_add_instr", "em_measurement_imu2_instr",
};

static vpms_em_model_t g_m2, g_m1;
static vpms_em_lin_t g_lin;
static vpms_em_disc_t g_disc;
static vpms_em_accum_t g_acc;
static vpms_em_estimates_t g_est;
static double g_a[3][3], g_r[3], g_h[3][VPMS_EM_N_MAX], g_l1[3][3], g_z[3];
static volatile int sink;

static int setup(void)
{
    vpms_imu_spec_t imu;
    vpms_ds_spec_t ds;
    vpms_ns_spec_t ns;
    vpms_init_sigma_t init;
    const double llh[3] = { 0.97, 0.65, 3000.0 }, phi[3] = { 0.3, -1.1, 0.7 };
    const double w[3] = { 0.6, -0.5, 0.7 }, n[3] = { 3.0, 12.0, -8.0 };
    memset(&imu, 0, sizeof imu);
    memset(&ds, 0, sizeof ds);
    memset(&ns, 0, sizeof ns);
    imu.gyro_markov_tau_s = imu.acc_markov_tau_s = 100.0;
    imu.gyro_markov_sigma_rad_s = 1.5e-6;
    imu.acc_markov_sigma_mps2 = 1e-3;
    imu.gyro_arw_rad_s_rthz = 4.6e-8;
    imu.acc_vrw_mps2_rthz = 3.2e-5;
    ds.markov_tau_s = 10.0;
    ds.markov_sigma_m = 0.002;
    ds.white_sigma_m = 0.02;
    ns.position_sigma_m = 0.01;
    init.theta_sigma_rad = 1e-2;
    init.du_sigma_mps = 0.05;
    init.dr_sigma_m = 10.0;
    if (vpms_em_model_init(&g_m2, VPMS_EM_IMU2, &imu, &ds, &ns, &init) != VPMS_OK
        || vpms_em_model_init(&g_m1, VPMS_EM_IMU1, &imu, NULL, &ns, &init) != VPMS_OK
        || vpms_geo_to_ecef(llh, g_r) != VPMS_OK) {
        return -1;
    }
    vpms_m3_exp(phi, g_a);
    vpms_em_accum_reset(&g_acc);
    if (vpms_em_accum_add(&g_acc, (const double (*)[3])g_a, w, n, g_r) != VPMS_OK
        || vpms_em_accum_mean(&g_acc, &g_lin) != VPMS_OK
        || vpms_em_estimates_init(&g_est, &g_m2) != VPMS_OK) {
        return -1;
    }
    return 0;
}

__attribute__((noinline)) void bench_measured(int bench_case, long iters)
{
    const double w[3] = { 0.6, -0.5, 0.7 }, n[3] = { 3.0, 12.0, -8.0 };
    const double rk1[3] = { 0.0, 0.0, 1.1 }, rk2[3] = { 0.2, 0.1, 9.6 };
    double rk2c[3];
    int bad = 0;
    for (long i = 0; i < iters; ++i) {
        switch (bench_case) {
        case C_DISC2_N3:
            bad |= (int)vpms_em_discretize(&g_m2, &g_lin, 0.01, 3, &g_disc);
            break;
        case C_DISC1_N3:
            bad |= (int)vpms_em_discretize(&g_m1, &g_lin, 0.01, 3, &g_disc);
            break;
        case C_DISC2_N6:
            bad |= (int)vpms_em_discretize(&g_m2, &g_lin, 0.01, 6, &g_disc);
            break;
        case C_ACCUM:
            if (g_acc.count >= VPMS_EM_ACCUM_MAX) {
                vpms_em_accum_reset(&g_acc);
            }
            bad |= (int)vpms_em_accum_add(&g_acc, (const double (*)[3])g_a, w, n, g_r);
            break;
        default:
            bad |= (int)vpms_em_innovation_imu2(&g_est, g_r, g_r, (const double (*)[3])g_a, rk2,
                                                rk1, g_z, rk2c);
            bad |= (int)vpms_em_measurement(&g_m2, (const double (*)[3])g_a, rk2c, g_h, g_l1);
            break;
        }
    }
    sink = bad;
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--list") == 0) {
        for (int c = 0; c < C_COUNT; ++c) {
            printf("%s %d %ld\n", k_keys[c], c, ITERS);
        }
        return 0;
    }
    if (argc > 1 && strcmp(argv[1], "--report") == 0) {
        return 0;
    }
    if (argc < 2 || setup() != 0) {
        fprintf(stderr, "bench_errmodel: usage --list | --report | CASE (setup failed?)\n");
        return 1;
    }
    bench_measured(atoi(argv[1]), ITERS);
    return sink == 0 ? 0 : 1;
}
