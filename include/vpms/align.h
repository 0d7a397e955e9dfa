/**
 * @file align.h
 * @brief Initial alignment of an IMU from data (pure computation; firmware or
 *        host): levelling from the mean specific force of a static interval,
 *        heading from the NS attitude, position and velocity from the NS and
 *        the lever arm.
 *
 * Use: for each IMU, vpms_align_acc_add() every sample of the first seconds
 * of a static recording (the aircraft parked; vibration averages out), then
 * vpms_align_static() with an NS sample of the same interval. The result is
 * the vpms_nav_init_t that vpms_init() takes.
 *
 * Levelling: the IMU's mean specific force f_body (m/s^2, IMU axes) is taken
 * as the reaction to normal gravity at the IMU's position, -g_N (ECS): the
 * attitude maps f_body exactly onto -g_N. Heading: of the nominal attitude
 * A_ns_to_ecef * mount_body_to_ns, the IMU axis least parallel to f_body keeps
 * its direction as closely as the levelling allows (TRIAD). So roll and pitch
 * come from the accelerometers (error ~ accelerometer bias / g), heading from
 * the NS (error: NS heading plus the mounting's yaw error).
 */
#ifndef VPMS_ALIGN_H
#define VPMS_ALIGN_H

#include <stdint.h>

#include "vpms/status.h"
#include "vpms/vpms.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Running mean of one IMU's samples over the alignment interval. */
typedef struct {
    uint32_t n;                  /**< samples accumulated */
    uint32_t rejected;           /**< non-finite samples, not accumulated */
    double sum_f_mps2[3];        /**< sum of specific force, IMU axes */
    double sum_f2[3];            /**< sum of squares, per axis */
    double sum_w_rad_s[3];       /**< sum of angular rate, IMU axes */
} vpms_align_acc_t;

/** Empty accumulator. Does nothing if acc is NULL. */
void vpms_align_acc_init(vpms_align_acc_t *acc);

/**
 * Add one sample.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE (counted in acc->rejected,
 *         nothing else changed); VPMS_E_FULL after 2^32-1 samples.
 */
vpms_status_t vpms_align_acc_add(vpms_align_acc_t *acc, const vpms_imu_sample_t *s);

/**
 * Mean and per-axis standard deviation of the specific force (m/s^2, IMU
 * axes), mean angular rate (rad/s). Any output may be NULL.
 * @return VPMS_OK; VPMS_E_NULL (acc NULL); VPMS_E_EMPTY (fewer than 2 samples).
 */
vpms_status_t vpms_align_acc_mean(const vpms_align_acc_t *acc, double f_mean_body_mps2[3],
                                  double f_std_mps2[3], double w_mean_body_rad_s[3]);

/**
 * Static alignment of one IMU.
 * @param ns                NS sample of the static interval (position and velocity
 *                          of point O, ECS; attitude NS ACS -> ECS)
 * @param f_mean_body_mps2  mean specific force of the IMU over the interval, IMU axes
 * @param mount_body_to_ns  IMU axes -> NS axes (rotation; identity: IMU axes = NS axes)
 * @param lever_ns_m        vector O -> IMU in NS axes, m (IMU1: cfg.r_k1_ns_m; IMU2:
 *                          r_k1_ns_m plus the mean DS vector O1 -> O2)
 * @param init              result: position O + A_ns * lever (ECS), velocity of O
 *                          (a static aircraft: body rates neglected), attitude IMU -> ECS
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE; VPMS_E_RANGE: |f_mean| outside
 *         [0.5, 1.5] x |g_N| (not static, or not a specific force in m/s^2), a
 *         matrix that is not a proper rotation (orthogonality error > 1e-6), or a
 *         position outside the gravity model's domain. init untouched on error.
 */
vpms_status_t vpms_align_static(const vpms_ns_sample_t *ns, const double f_mean_body_mps2[3],
                                const double mount_body_to_ns[3][3], const double lever_ns_m[3],
                                vpms_nav_init_t *init);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_ALIGN_H */
