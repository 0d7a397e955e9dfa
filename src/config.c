/* Configuration defaults (the paper's section 8 figures) and validation. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "vpms/mech.h"
#include "vpms/vpms.h"

#define DEG (3.14159265358979323846 / 180.0)
#define DEG_PER_H (DEG / 3600.0)

static void imu_spec_default(vpms_imu_spec_t *s)
{
    /* Paper, section 8: systematic errors and the sigma of the random components
     * "of the order of 0.3 deg/h, 0.001 m/s^2". Read here as: bias sigma as stated;
     * white noise of that per-sample sigma at the 1000 Hz IMU rate (density =
     * sigma / sqrt(1000 Hz)). The paper names first-order Markov components but
     * gives no figures: 10 % of the systematic sigma with a 300 s correlation
     * time (a Markov part as large as the bias would make the two inseparable
     * within the paper's 300 s). Scale and misalignment are not given either:
     * 100 ppm and 0.1 mrad, typical of a calibrated MEMS unit, except the
     * accelerometer scale, 10 ppm: parked, the vertical accelerometer reads g,
     * so its bias and g times its scale error are observed as one sum, and the
     * paper's 3e-4 m/s^2 vertical bias estimate needs g * scale << 3e-4. */
    const double rate_hz = (double)VPMS_DEFAULT_IMU_RATE_HZ;
    s->gyro_bias_sigma_rad_s = 0.3 * DEG_PER_H;
    s->gyro_arw_rad_s_rthz = 0.3 * DEG_PER_H / sqrt(rate_hz);
    s->gyro_markov_sigma_rad_s = 0.03 * DEG_PER_H;
    s->gyro_markov_tau_s = 300.0;
    s->gyro_scale_sigma = 1e-4;
    s->gyro_mis_sigma_rad = 1e-4;
    s->acc_bias_sigma_mps2 = 1e-3;
    s->acc_vrw_mps2_rthz = 1e-3 / sqrt(rate_hz);
    s->acc_markov_sigma_mps2 = 1e-4;
    s->acc_markov_tau_s = 300.0;
    s->acc_scale_sigma = 1e-5;
    s->acc_mis_sigma_rad = 1e-4;
    s->max_rate_rad_s = 2000.0 * DEG;   /* +-2000 deg/s, a common MEMS range */
    s->max_specific_force_mps2 = 16.0 * 9.80665;
}

void vpms_config_default(vpms_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    cfg->t0_us = 0;
    cfg->imu_rate_hz = VPMS_DEFAULT_IMU_RATE_HZ;
    cfg->filter_divisor = 10;
    cfg->ds_rate_hz = 100;
    cfg->ns_rate_hz = 10;
    cfg->phi_order = 3;
    cfg->epoch_apply_ticks = 0;        /* auto: filter_divisor / 2, at least 1 */
    cfg->correction = VPMS_CLOSED_LOOP;
    cfg->use_imu1 = 1;
    cfg->r_k1_ns_m[0] = 0.0;
    cfg->r_k1_ns_m[1] = 0.0;
    cfg->r_k1_ns_m[2] = 1.1;           /* paper: NS to IMU1 is 1.1 m */
    cfg->gate_nis = 25.0;
    cfg->hp_corner_hz = 0.1;
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        imu_spec_default(&cfg->imu[i]);
        cfg->init[i].theta_sigma_rad = 1e-2;   /* paper: initial alignment errors */
        cfg->init[i].du_sigma_mps = 0.05;
        cfg->init[i].dr_sigma_m = 10.0;
    }
    cfg->ds.bias_sigma_m = 0.02;               /* paper: DS systematic 0.02 m */
    cfg->ds.white_sigma_m = 0.02;              /* paper: DS random 0.02 m, per sample at 100 Hz */
    cfg->ds.markov_sigma_m = 0.002;
    cfg->ds.markov_tau_s = 10.0;
    cfg->ds.scale_sigma = 1e-4;
    cfg->ds.mis_sigma_rad = 1e-4;
    cfg->ds.max_range_m = 50.0;
    cfg->ns.position_sigma_m = 0.01;
    cfg->ns.lever_sigma_m = 0.002;   /* a surveyed 1.1 m lever arm */
    cfg->ns.virtual_sigma_m = 0.01;
    cfg->ns.max_age_s = 0.5;
    cfg->ns.attitude_sigma_rad = 5e-4;
    cfg->ns.attitude_carry = 2;
    cfg->ns.att_lever_sigma_rad = 0.0;
}

/* Finite and within [lo, hi]. */
static int in_range(double x, double lo, double hi)
{
    return isfinite(x) && x >= lo && x <= hi;
}

#define CHECK(cond, name)        \
    do {                         \
        if (!(cond)) {           \
            *bad = (name);       \
            return VPMS_E_CONFIG; \
        }                        \
    } while (0)

static vpms_status_t check_imu(const vpms_imu_spec_t *s, int i, const char **bad)
{
    static const char *const names[2][14] = {
        {"imu[0].gyro_bias_sigma_rad_s", "imu[0].gyro_arw_rad_s_rthz",
         "imu[0].gyro_markov_sigma_rad_s", "imu[0].gyro_markov_tau_s",
         "imu[0].gyro_scale_sigma", "imu[0].gyro_mis_sigma_rad",
         "imu[0].acc_bias_sigma_mps2", "imu[0].acc_vrw_mps2_rthz",
         "imu[0].acc_markov_sigma_mps2", "imu[0].acc_markov_tau_s",
         "imu[0].acc_scale_sigma", "imu[0].acc_mis_sigma_rad",
         "imu[0].max_rate_rad_s", "imu[0].max_specific_force_mps2"},
        {"imu[1].gyro_bias_sigma_rad_s", "imu[1].gyro_arw_rad_s_rthz",
         "imu[1].gyro_markov_sigma_rad_s", "imu[1].gyro_markov_tau_s",
         "imu[1].gyro_scale_sigma", "imu[1].gyro_mis_sigma_rad",
         "imu[1].acc_bias_sigma_mps2", "imu[1].acc_vrw_mps2_rthz",
         "imu[1].acc_markov_sigma_mps2", "imu[1].acc_markov_tau_s",
         "imu[1].acc_scale_sigma", "imu[1].acc_mis_sigma_rad",
         "imu[1].max_rate_rad_s", "imu[1].max_specific_force_mps2"},
    };
    const char *const *n = names[i];
    /* Sigmas are >= 0 (0 switches a component off); correlation times > 0. */
    CHECK(in_range(s->gyro_bias_sigma_rad_s, 0.0, 1e-1), n[0]);
    CHECK(in_range(s->gyro_arw_rad_s_rthz, 0.0, 1e-1), n[1]);
    CHECK(in_range(s->gyro_markov_sigma_rad_s, 0.0, 1e-1), n[2]);
    CHECK(in_range(s->gyro_markov_tau_s, 1e-3, 1e7), n[3]);
    CHECK(in_range(s->gyro_scale_sigma, 0.0, 0.1), n[4]);
    CHECK(in_range(s->gyro_mis_sigma_rad, 0.0, 0.1), n[5]);
    CHECK(in_range(s->acc_bias_sigma_mps2, 0.0, 10.0), n[6]);
    CHECK(in_range(s->acc_vrw_mps2_rthz, 0.0, 10.0), n[7]);
    CHECK(in_range(s->acc_markov_sigma_mps2, 0.0, 10.0), n[8]);
    CHECK(in_range(s->acc_markov_tau_s, 1e-3, 1e7), n[9]);
    CHECK(in_range(s->acc_scale_sigma, 0.0, 0.1), n[10]);
    CHECK(in_range(s->acc_mis_sigma_rad, 0.0, 0.1), n[11]);
    /* below 90 % of the mechanisation's limits: corrections never push an
     * accepted sample past them (sys_step.c) */
    CHECK(in_range(s->max_rate_rad_s, 1e-3, 0.9 * VPMS_MECH_OMEGA_LIMIT_RAD_S), n[12]);
    CHECK(in_range(s->max_specific_force_mps2, 1.0, 0.9 * VPMS_MECH_ACCEL_LIMIT_M_S2), n[13]);
    return VPMS_OK;
}

vpms_status_t vpms_config_validate(const vpms_config_t *cfg, const char **bad_field)
{
    const char *dummy = NULL;
    const char **bad = (bad_field != NULL) ? bad_field : &dummy;
    *bad = NULL;
    if (cfg == NULL) {
        return VPMS_E_NULL;
    }
    CHECK(cfg->t0_us > INT64_MIN / 4 && cfg->t0_us < INT64_MAX / 4, "t0_us");
    CHECK(cfg->imu_rate_hz >= 50u && cfg->imu_rate_hz <= 10000u && 1000000u % cfg->imu_rate_hz == 0u,
          "imu_rate_hz");
    CHECK(cfg->filter_divisor >= 1u && cfg->filter_divisor <= cfg->imu_rate_hz, "filter_divisor");
    /* DS samples are used at Kalman epochs: its period must be a whole number
     * of filter periods, or samples between epochs would be dropped */
    CHECK(cfg->ds_rate_hz >= 1u && cfg->ds_rate_hz <= cfg->imu_rate_hz &&
              cfg->imu_rate_hz % cfg->ds_rate_hz == 0u &&
              (cfg->imu_rate_hz / cfg->ds_rate_hz) % cfg->filter_divisor == 0u,
          "ds_rate_hz");
    CHECK(cfg->ns_rate_hz >= 1u && cfg->ns_rate_hz <= cfg->imu_rate_hz, "ns_rate_hz");
    CHECK(cfg->phi_order >= 1u && cfg->phi_order <= 6u, "phi_order");
    CHECK(cfg->epoch_apply_ticks <= cfg->filter_divisor, "epoch_apply_ticks");
    CHECK(cfg->correction == VPMS_CLOSED_LOOP || cfg->correction == VPMS_OPEN_LOOP, "correction");
    CHECK(cfg->use_imu1 == 0 || cfg->use_imu1 == 1, "use_imu1");
    for (int k = 0; k < 3; ++k) {
        CHECK(in_range(cfg->r_k1_ns_m[k], -100.0, 100.0), "r_k1_ns_m");
    }
    CHECK(in_range(cfg->gate_nis, 1.0, 1e12), "gate_nis");
    CHECK(in_range(cfg->hp_corner_hz, 1e-4, 0.25 * (double)cfg->imu_rate_hz), "hp_corner_hz");
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        vpms_status_t st = check_imu(&cfg->imu[i], i, bad);
        if (st != VPMS_OK) {
            return st;
        }
        CHECK(in_range(cfg->init[i].theta_sigma_rad, 1e-9, 1.0),
              i == 0 ? "init[0].theta_sigma_rad" : "init[1].theta_sigma_rad");
        CHECK(in_range(cfg->init[i].du_sigma_mps, 1e-9, 1e3),
              i == 0 ? "init[0].du_sigma_mps" : "init[1].du_sigma_mps");
        CHECK(in_range(cfg->init[i].dr_sigma_m, 1e-9, 1e5),
              i == 0 ? "init[0].dr_sigma_m" : "init[1].dr_sigma_m");
    }
    CHECK(in_range(cfg->ds.bias_sigma_m, 0.0, 10.0), "ds.bias_sigma_m");
    CHECK(in_range(cfg->ds.white_sigma_m, 1e-6, 10.0), "ds.white_sigma_m");
    CHECK(in_range(cfg->ds.markov_sigma_m, 0.0, 10.0), "ds.markov_sigma_m");
    CHECK(in_range(cfg->ds.markov_tau_s, 1e-3, 1e7), "ds.markov_tau_s");
    CHECK(in_range(cfg->ds.scale_sigma, 0.0, 0.1), "ds.scale_sigma");
    CHECK(in_range(cfg->ds.mis_sigma_rad, 0.0, 0.1), "ds.mis_sigma_rad");
    CHECK(in_range(cfg->ds.max_range_m, 0.1, 1e3), "ds.max_range_m");
    CHECK(in_range(cfg->ns.position_sigma_m, 0.0, 1e3), "ns.position_sigma_m");
    CHECK(in_range(cfg->ns.lever_sigma_m, 0.0, 10.0), "ns.lever_sigma_m");
    CHECK(in_range(cfg->ns.virtual_sigma_m, 1e-6, 10.0), "ns.virtual_sigma_m");
    CHECK(in_range(cfg->ns.max_age_s, 1e-3, 10.0), "ns.max_age_s");
    CHECK(in_range(cfg->ns.attitude_sigma_rad, 0.0, 0.1), "ns.attitude_sigma_rad");
    CHECK(cfg->ns.attitude_carry >= 0 && cfg->ns.attitude_carry <= 3, "ns.attitude_carry");
    CHECK(in_range(cfg->ns.att_lever_sigma_rad, 0.0, 0.1), "ns.att_lever_sigma_rad");
    return VPMS_OK;
}
