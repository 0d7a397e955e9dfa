/**
 * @file config_table.h
 * @brief Every vpms_config_t field in one table: file section and key, unit,
 *        default, valid range and a one-line description.
 *
 * The same rows give vpms_config_default() its values, vpms_config_validate()
 * its ranges, and the host configuration file (tools/config/, vpms-config) its
 * keys, units and comments, so the three cannot disagree.
 *
 * Row: X(section, key, member, type, unit, default, min, max, doc)
 *   member   the vpms_config_t member designator (imu[0].gyro_arw_rad_s_rthz)
 *   type     F64 (double), U32 (uint32_t), I32 (int or enum of any size), I64 (int64_t)
 *   min, max inclusive; doubles must also be finite. Rules between fields
 *            (rates that must divide each other, limits derived from the IMU
 *            rate) are listed in the doc text and checked by validate too.
 */
#ifndef VPMS_CONFIG_TABLE_H
#define VPMS_CONFIG_TABLE_H

#include <stddef.h>

#include "vpms/mech.h"
#include "vpms/opt.h"
#include "vpms/vpms.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VPMS_CFG_DEG_PER_H (3.14159265358979323846 / 180.0 / 3600.0)
#define VPMS_CFG_DEG (3.14159265358979323846 / 180.0)
/* sqrt(1000): white-noise densities default to the paper's per-sample sigma at
 * 1000 Hz (31.622776601683793 is the double nearest sqrt(1000)). */
#define VPMS_CFG_SQRT_1000_HZ 31.622776601683793

#define VPMS_CONFIG_TABLE_SYSTEM(X) \
    X("system", "t0_us", t0_us, I64, "us", 0, -2305843009213693952.0, 2305843009213693952.0, \
      "time stamp of tick 0 (|t0| <= 2^61)") \
    X("system", "imu_rate_hz", imu_rate_hz, U32, "Hz", VPMS_DEFAULT_IMU_RATE_HZ, 50, 10000, \
      "mechanisation tick rate; must divide 1000000") \
    X("system", "filter_divisor", filter_divisor, U32, "1", 10, 1, 10000, \
      "Kalman update every N ticks; N <= imu_rate_hz") \
    X("system", "ds_rate_hz", ds_rate_hz, U32, "Hz", 100, 1, 10000, \
      "DS rate; imu_rate_hz/ds_rate_hz a whole multiple of filter_divisor") \
    X("system", "ns_rate_hz", ns_rate_hz, U32, "Hz", 10, 1, 10000, "nominal NS rate; <= imu_rate_hz") \
    X("system", "phi_order", phi_order, U32, "1", 3, 1, 6, "series order N of the transition matrix (eq. 7.4)") \
    X("system", "epoch_apply_ticks", epoch_apply_ticks, U32, "ticks", 0, 0, 10000, \
      "split scheduling: corrections applied D ticks after the epoch; 0 = filter_divisor/2; <= filter_divisor") \
    X("system", "output_cov_divisor", output_cov_divisor, U32, "epochs", 10, 1, 1000, \
      "the outputs' covariance recomputed every N filter epochs") \
    X("system", "correction", correction, I32, "0|1", VPMS_CLOSED_LOOP, 0, 1, \
      "0 closed loop (eq. 8.1), 1 open loop") \
    X("system", "use_imu1", use_imu1, I32, "0|1", 1, 0, 1, "1: IMU1 and its filter; 0: the NS is the base") \
    X("system", "r_k1_ns_m[0]", r_k1_ns_m[0], F64, "m", 0.0, -100.0, 100.0, "lever arm NS->IMU1, NS x") \
    X("system", "r_k1_ns_m[1]", r_k1_ns_m[1], F64, "m", 0.0, -100.0, 100.0, "lever arm NS->IMU1, NS y") \
    X("system", "r_k1_ns_m[2]", r_k1_ns_m[2], F64, "m", 1.1, -100.0, 100.0, "lever arm NS->IMU1, NS z") \
    X("system", "gate_nis", gate_nis, F64, "1", 25.0, 1.0, 1e12, "per-scalar chi-square(1) innovation gate") \
    X("system", "hp_corner_hz", hp_corner_hz, F64, "Hz", 0.1, 1e-4, 2500.0, \
      "dynamic-displacement high-pass corner; <= imu_rate_hz/4")

#define VPMS_CONFIG_TABLE_IMU(X, i) \
    X("imu" #i, "gyro_bias_sigma_rad_s", imu[i].gyro_bias_sigma_rad_s, F64, "rad/s", \
      0.3 * VPMS_CFG_DEG_PER_H, 0.0, 1e-1, "gyro bias, 1-sigma of the constant") \
    X("imu" #i, "gyro_arw_rad_s_rthz", imu[i].gyro_arw_rad_s_rthz, F64, "rad/s/sqrt(Hz)", \
      0.3 * VPMS_CFG_DEG_PER_H / VPMS_CFG_SQRT_1000_HZ, 0.0, 1e-1, "gyro white noise density (angle random walk)") \
    X("imu" #i, "gyro_markov_sigma_rad_s", imu[i].gyro_markov_sigma_rad_s, F64, "rad/s", \
      0.03 * VPMS_CFG_DEG_PER_H, 0.0, 1e-1, "gyro first-order Markov, stationary sigma") \
    X("imu" #i, "gyro_markov_tau_s", imu[i].gyro_markov_tau_s, F64, "s", 300.0, 1e-3, 1e7, \
      "gyro first-order Markov correlation time") \
    X("imu" #i, "gyro_scale_sigma", imu[i].gyro_scale_sigma, F64, "1", 1e-4, 0.0, 0.1, "gyro scale factor error, 1-sigma") \
    X("imu" #i, "gyro_mis_sigma_rad", imu[i].gyro_mis_sigma_rad, F64, "rad", 1e-4, 0.0, 0.1, "gyro misalignment, 1-sigma") \
    X("imu" #i, "acc_bias_sigma_mps2", imu[i].acc_bias_sigma_mps2, F64, "m/s^2", 1e-3, 0.0, 10.0, \
      "accelerometer bias, 1-sigma of the constant") \
    X("imu" #i, "acc_vrw_mps2_rthz", imu[i].acc_vrw_mps2_rthz, F64, "m/s^2/sqrt(Hz)", \
      1e-3 / VPMS_CFG_SQRT_1000_HZ, 0.0, 10.0, "accelerometer white noise density (velocity random walk)") \
    X("imu" #i, "acc_markov_sigma_mps2", imu[i].acc_markov_sigma_mps2, F64, "m/s^2", 1e-4, 0.0, 10.0, \
      "accelerometer first-order Markov, stationary sigma") \
    X("imu" #i, "acc_markov_tau_s", imu[i].acc_markov_tau_s, F64, "s", 300.0, 1e-3, 1e7, \
      "accelerometer first-order Markov correlation time") \
    X("imu" #i, "acc_scale_sigma", imu[i].acc_scale_sigma, F64, "1", 1e-5, 0.0, 0.1, "accelerometer scale factor error, 1-sigma") \
    X("imu" #i, "acc_mis_sigma_rad", imu[i].acc_mis_sigma_rad, F64, "rad", 1e-4, 0.0, 0.1, "accelerometer misalignment, 1-sigma") \
    X("imu" #i, "max_rate_rad_s", imu[i].max_rate_rad_s, F64, "rad/s", 2000.0 * VPMS_CFG_DEG, 1e-3, \
      0.9 * VPMS_MECH_OMEGA_LIMIT_RAD_S, "sensor range: a larger |w| component is rejected") \
    X("imu" #i, "max_specific_force_mps2", imu[i].max_specific_force_mps2, F64, "m/s^2", 16.0 * 9.80665, 1.0, \
      0.9 * VPMS_MECH_ACCEL_LIMIT_M_S2, "sensor range: a larger |f| component is rejected")

#define VPMS_CONFIG_TABLE_DS(X) \
    X("ds", "bias_sigma_m", ds.bias_sigma_m, F64, "m", 0.02, 0.0, 10.0, "DS bias, 1-sigma") \
    X("ds", "white_sigma_m", ds.white_sigma_m, F64, "m", 0.02, 1e-6, 10.0, "DS white noise, per sample at ds_rate_hz") \
    X("ds", "markov_sigma_m", ds.markov_sigma_m, F64, "m", 0.002, 0.0, 10.0, "DS first-order Markov, stationary sigma") \
    X("ds", "markov_tau_s", ds.markov_tau_s, F64, "s", 10.0, 1e-3, 1e7, "DS first-order Markov correlation time") \
    X("ds", "scale_sigma", ds.scale_sigma, F64, "1", 1e-4, 0.0, 0.1, "DS scale factor error, 1-sigma") \
    X("ds", "mis_sigma_rad", ds.mis_sigma_rad, F64, "rad", 1e-4, 0.0, 0.1, "DS misalignment, 1-sigma") \
    X("ds", "max_range_m", ds.max_range_m, F64, "m", 50.0, 0.1, 1e3, "a larger |component| is rejected")

#define VPMS_CONFIG_TABLE_NS(X) \
    X("ns", "position_sigma_m", ns.position_sigma_m, F64, "m", 0.01, 0.0, 1e3, "NS position white noise, per sample") \
    X("ns", "lever_sigma_m", ns.lever_sigma_m, F64, "m", 0.002, 0.0, 10.0, "1-sigma of the stored lever arm r_k1_ns_m") \
    X("ns", "virtual_sigma_m", ns.virtual_sigma_m, F64, "m", 0.01, 1e-6, 10.0, "IMU1 virtual measurement noise (eq. 7.6)") \
    X("ns", "max_age_s", ns.max_age_s, F64, "s", 0.5, 1e-3, 10.0, "an older NS sample is not used") \
    X("ns", "attitude_sigma_rad", ns.attitude_sigma_rad, F64, "rad", 5e-4, 0.0, 0.1, \
      "NS attitude as a measurement of IMU1's, 1-sigma per axis; 0 disables") \
    X("ns", "attitude_carry", ns.attitude_carry, I32, "0..3", 3, 0, 3, \
      "NS attitude between samples: 0 own rate, 1 IMU1, 2 measured blend, 3 IMU1 with smoothed mounting") \
    X("ns", "att_lever_sigma_rad", ns.att_lever_sigma_rad, F64, "rad", 0.0, 0.0, 0.1, \
      "fixed 1-sigma of the carried NS attitude times the lever arms, in the position measurements")

#define VPMS_CONFIG_TABLE_INTEGRITY(X) \
    X("integrity", "stuck_count", integrity.stuck_count, U32, "samples", 4, 0, 1000000, \
      "bit-identical repeats of an IMU sample rejected from this count on; 0 disables") \
    X("integrity", "time_lead_max_s", integrity.time_lead_max_s, F64, "s", 0.2, 1e-3, 60.0, \
      "a sample stamped further ahead of the tick is rejected on its own") \
    X("integrity", "clock_step_confirm_s", integrity.clock_step_confirm_s, F64, "s", 0.02, 2e-4, 1.0, \
      "all IMUs time-rejected alike this long: the tick grid moves (>= 2 ticks)") \
    X("integrity", "recovery_gate_s", integrity.recovery_gate_s, F64, "s", 2.0, 0.1, 60.0, \
      "position aiding gated this long: the filter is reset from NS + DS") \
    X("integrity", "ns_step_confirm_s", integrity.ns_step_confirm_s, F64, "s", 0.5, 0.1, 60.0, \
      "both filters' NS innovations agree this long: an NS step, followed; < recovery_gate_s") \
    X("integrity", "coast_mean_tau_s", integrity.coast_mean_tau_s, F64, "s", 1.0, 0.01, 100.0, \
      "time constant of the running mean a coasted tick uses") \
    X("integrity", "ds_max_age_s", integrity.ds_max_age_s, F64, "s", 0.5, 0.01, 60.0, \
      "an older last accepted DS update flags the outputs DS_STALE") \
    X("integrity", "settle_s", integrity.settle_s, F64, "s", 2.0, 0.0, 60.0, \
      "outputs stay flagged SETTLING this long after a degraded condition") \
    X("integrity", "suspect_nis", integrity.suspect_nis, F64, "1", 9.0, 1.0, 1e12, \
      "a position update with a scalar NIS above this flags its epoch SUSPECT; <= gate_nis")

#define VPMS_CONFIG_TABLE_INIT(X, i) \
    X("init" #i, "theta_sigma_rad", init[i].theta_sigma_rad, F64, "rad", 1e-2, 1e-9, 1.0, "initial attitude, 1-sigma") \
    X("init" #i, "du_sigma_mps", init[i].du_sigma_mps, F64, "m/s", 0.05, 1e-9, 1e3, "initial velocity, 1-sigma") \
    X("init" #i, "dr_sigma_m", init[i].dr_sigma_m, F64, "m", 10.0, 1e-9, 1e5, "initial position, 1-sigma")

/** All rows in validation order (the first bad row is the one reported). */
#define VPMS_CONFIG_TABLE(X) \
    VPMS_CONFIG_TABLE_SYSTEM(X) VPMS_CONFIG_TABLE_IMU(X, 0) VPMS_CONFIG_TABLE_INIT(X, 0) \
    VPMS_CONFIG_TABLE_IMU(X, 1) VPMS_CONFIG_TABLE_INIT(X, 1) VPMS_CONFIG_TABLE_DS(X) VPMS_CONFIG_TABLE_NS(X) \
    VPMS_CONFIG_TABLE_INTEGRITY(X)

typedef enum { VPMS_CFG_F64, VPMS_CFG_U32, VPMS_CFG_I32, VPMS_CFG_I64 } vpms_config_type_t;

/** One row of the table, as data. */
typedef struct {
    const char *section;  /**< file section: system, imu0, imu1, init0, init1, ds, ns, integrity */
    const char *key;      /**< key within the section */
    const char *path;     /**< C member designator, e.g. "imu[1].gyro_markov_tau_s" */
    size_t offset;        /**< offsetof(vpms_config_t, member) */
    size_t size;          /**< sizeof the member (an enum may be 1 byte: -fshort-enums, ARM EABI) */
    vpms_config_type_t type;
    const char *unit;     /**< SI unit ("1" for dimensionless) */
    double def, min, max; /**< default, inclusive range */
    const char *doc;      /**< one line, including rules between fields */
} vpms_config_field_t;

/**
 * The table's rows (in validation order).
 * @param n  if not NULL, receives the number of rows.
 * @return never NULL; static storage.
 */
const vpms_config_field_t *vpms_config_fields(size_t *n);

/**
 * vpms_config_validate, reporting the row of the first bad field (its name,
 * unit and range are in the row; a field that is within its range but breaks
 * a rule between fields is named by its row too, the rule in row->doc).
 * @param bad  if not NULL, receives the row or NULL when cfg is valid.
 * @return VPMS_OK, VPMS_E_NULL (cfg NULL), VPMS_E_CONFIG.
 */
vpms_status_t vpms_config_validate_row(const vpms_config_t *cfg, const vpms_config_field_t **bad);

/**
 * Read one field as a double (integers converted exactly up to 2^53).
 * @return VPMS_OK; VPMS_E_NULL.
 */
vpms_status_t vpms_config_get(const vpms_config_t *cfg, const vpms_config_field_t *row, double *value);

/**
 * Set one field from a double; nothing is written unless value is finite,
 * within [row->min, row->max] and, for integer fields, a whole number.
 * Rules between fields are left to vpms_config_validate.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE; VPMS_E_RANGE.
 */
vpms_status_t vpms_config_set(vpms_config_t *cfg, const vpms_config_field_t *row, double value);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_CONFIG_TABLE_H */
