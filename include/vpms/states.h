/**
 * @file states.h
 * @brief Error-state indices of the two Kalman filters, in the paper's order.
 *
 * IMU2 filter: the 51 states of eq. 7.1; IMU1 filter: the 39 states of eq. 7.2.
 * The first 36 indices are common to both. The paper's K^<i-j> (eq. 8.1) are the
 * row ranges named here. Frames: navigation errors (theta, dU, dR) in ECS; sensor
 * errors in the sensor's ACS axes.
 *
 * Sensor error model (eqs. 5.1, 6.1): a measured 3-vector is
 *   y_meas = y + d_sys + d_stoc + d_wn + dK * y
 * with dK the matrix of scale-factor errors (diagonal) and axis misalignments
 * (off-diagonal): dK[i][j] couples true axis j into measured axis i, so
 *   dK = [[k_x, T_xy, T_xz], [T_yx, k_y, T_yz], [T_zx, T_zy, k_z]].
 * Gyro and DS carry all six misalignments; the accelerometer triad defines the
 * axes, so only T_xy, T_zx, T_zy remain for it (the others are zero), as eq. 7.1.
 */
#ifndef VPMS_STATES_H
#define VPMS_STATES_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    /* navigation errors, ECS */
    VPMS_X_THETA = 0,      /**< 0-2   small rotation theta (rad), eq. 5.1 */
    VPMS_X_DU = 3,         /**< 3-5   velocity error (m/s) */
    VPMS_X_DR = 6,         /**< 6-8   position error (m) */
    /* IMU errors, sensor axes */
    VPMS_X_GYRO_SYS = 9,   /**< 9-11  gyro systematic (rad/s) */
    VPMS_X_ACC_SYS = 12,   /**< 12-14 accelerometer systematic (m/s^2) */
    VPMS_X_GYRO_STOC = 15, /**< 15-17 gyro first-order Markov (rad/s) */
    VPMS_X_ACC_STOC = 18,  /**< 18-20 accelerometer first-order Markov (m/s^2) */
    VPMS_X_GYRO_SCALE = 21,/**< 21-23 gyro scale-factor errors k_x,k_y,k_z (-) */
    VPMS_X_ACC_SCALE = 24, /**< 24-26 accelerometer scale-factor errors (-) */
    VPMS_X_GYRO_MIS = 27,  /**< 27-32 gyro misalignments T_xy,T_xz,T_yx,T_yz,T_zx,T_zy (rad) */
    VPMS_X_ACC_MIS = 33,   /**< 33-35 accelerometer misalignments T_xy,T_zx,T_zy (rad) */
    VPMS_X_IMU_COMMON_END = 36,
    /* IMU2 filter only: displacement-sensor errors, ACS of the NS */
    VPMS_X_DS_SYS = 36,    /**< 36-38 DS systematic (m) */
    VPMS_X_DS_STOC = 39,   /**< 39-41 DS first-order Markov (m) */
    VPMS_X_DS_SCALE = 42,  /**< 42-44 DS scale-factor errors (-) */
    VPMS_X_DS_MIS = 45,    /**< 45-50 DS misalignments, gyro order (rad) */
    VPMS_X2_N = 51,        /**< IMU2 filter dimension */
    /* IMU1 filter only: stored lever-arm error, ACS of the NS */
    VPMS_X_IS_SYS = 36,    /**< 36-38 stored R_K1 systematic error (m) */
    VPMS_X1_N = 39         /**< IMU1 filter dimension */
} vpms_state_index_t;

#ifdef __cplusplus
}
#endif

#endif /* VPMS_STATES_H */
