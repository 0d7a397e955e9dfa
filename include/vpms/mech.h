/**
 * @file mech.h
 * @brief Earth-fixed strapdown mechanisation of eq. 4.1, one object per IMU.
 *
 *   dLambda/dt = 0.5 M_omega Lambda,  A_O/E(t) = R3(u0 t) C(Lambda),
 *   dU/dt = -2 u x U + A_O/E n_O + g_N(R),  dR/dt = U.
 *
 * Frames and conventions: see vmath.h (C(Lambda) body -> inertial, inertial =
 * ECS frozen at t = 0, R3(u0 t) inertial -> ECS). ACS: X forward, Y up,
 * Z along the right wing. R, U, dU/dt are ECS (ECEF) vectors; omega_O
 * (absolute angular rate, rad/s) and n_O (specific force, m/s^2) are ACS.
 *
 * ## Sample model
 * omega and n are instantaneous (point) samples taken at the tick time stamps
 * t_k = k T (T = 1/rate_hz), not increments. Time is kept as the integer tick
 * count k; t = k * T is formed afresh each step, so it never accumulates
 * rounding. After vpms_mech_init the object is at t = 0 with no sample: the
 * FIRST vpms_mech_step carries the sample at t_0 = 0 and only primes the
 * history (no propagation, tick stays 0); every later call carries the sample
 * at t_{k+1} and propagates the state from t_k to t_{k+1}.
 *
 * ## Algorithm (step t_k -> t_{k+1}, samples ..., k-1, k, k+1)
 * 1. Attitude. The body rate over the step is modelled by the quadratic
 *    through omega_{k-1}, omega_k, omega_{k+1} (causal: interpolation over the
 *    newest interval, no delay): omega(tau) = a + b tau + c tau^2, tau in [0,T].
 *    The rotation vector is the Bortz equation truncated after the coning term,
 *      phi = int omega + 1/2 int alpha x omega,  alpha(tau) = int_0^tau omega,
 *    integrated exactly for the polynomial:
 *      int omega = T (-omega_{k-1} + 8 omega_k + 5 omega_{k+1}) / 12,
 *      1/2 int alpha x omega = T^2 [a x (B + Cc) / 12 + B x Cc / 60],
 *      B = b T = (omega_{k+1} - omega_{k-1}) / 2,
 *      Cc = c T^2 = (omega_{k+1} - 2 omega_k + omega_{k-1}) / 2, a = omega_k.
 *    Then Lambda_{k+1} = exp(phi)* o Lambda_k (exact exponential map) and
 *    renormalisation. Truncation: the rate model is O(T^3) (local error of
 *    int omega -T^4 omega'''/24, which telescopes over steps into a bounded
 *    attitude error ~ T^3 |omega''| / 24, no drift); the omitted Bortz terms
 *    (1/12 phi x (phi x omega), phi - alpha) are O(T^4 |omega|^2 |omega'|) per
 *    step. Coning drift error is O(Omega beta^2 (Omega T)^4) against
 *    O(Omega beta^2 (Omega T)^2 / 12) for a piecewise-linear (trapezoid + T^2/12
 *    omega_k x omega_{k+1}) model of point samples.
 *    First propagation (only samples 0 and 1): linear model, int omega =
 *    T (omega_0 + omega_1) / 2, coning term T^2/12 omega_0 x omega_1
 *    (local error T^3 |omega''| / 12, once: 4.5e-8 rad for the 1 deg 5 Hz
 *    cone at 1 kHz, the largest part of that test's error; the remaining
 *    drift there is ~1e-10 rad/s against 7.9e-7 rad/s for the linear model).
 * 2. Specific force. f(t) = A_O/E(t) n_O(t) (ECS) is formed at the ticks with
 *    the tick attitudes, so the product of rotating attitude and force --
 *    the rotation and sculling terms of body-frame increment algorithms --
 *    is integrated directly: int f = T (-f_{k-1} + 8 f_k + 5 f_{k+1}) / 12
 *    (the same quadratic model; O(T^4) local, telescoping to a bounded
 *    velocity error ~ T^3 |f''| / 24); first propagation trapezoid.
 * 3. Gravity and Coriolis. g_{k+1} = g_N(R_p), R_p = R_k + T U_k + T^2/2 U'_k
 *    (O(T^3) prediction, one gravity evaluation per step). Velocity by the
 *    trapezoid rule with the Coriolis term solved implicitly (exact 3x3 solve):
 *      U_{k+1} = U_k + int f + T/2 (g_k + g_{k+1}) - T u x (U_k + U_{k+1}).
 *    U'_{k+1} = f_{k+1} + g_{k+1} - 2 u x U_{k+1} (relative acceleration).
 *    Position by the cubic Hermite rule (O(T^5) local):
 *      R_{k+1} = R_k + T/2 (U_k + U_{k+1}) + T^2/12 (U'_k - U'_{k+1}).
 *    With perfect stationary inputs every term cancels to rounding, so the
 *    unstable vertical channel sees nothing but rounding.
 * 4. Rounding. Lambda and R are long sums of tiny increments (Earth rate
 *    turns Lambda by 7e-8 rad per step; R's ulp is 1e-9 m), whose rounding is
 *    systematic, not random: uncompensated it tilts the attitude by ~1e-13
 *    rad/s and, through Schuler and the vertical channel, moves a stationary
 *    IMU by millimetres per hour. Both are therefore kept as compensated
 *    (Kahan/Fast2Sum) sums: Lambda+ = Lambda + (exp(phi)* - 1) o Lambda with
 *    cos(|phi|/2) - 1 = -2 sin^2(|phi|/4), normalised by a compensated
 *    increment too; the public fields hold the rounded value.
 *
 * All arguments are checked before anything is written: on any error the
 * object is bit-for-bit unchanged.
 */
#ifndef VPMS_MECH_H
#define VPMS_MECH_H

#include <stdint.h>

#include "vpms/opt.h"
#include "vpms/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Accepted IMU rates, Hz (same bounds as VPMS_DEFAULT_IMU_RATE_HZ). */
#define VPMS_MECH_RATE_MIN_HZ 50.0
#define VPMS_MECH_RATE_MAX_HZ 10000.0
/** Largest configurable per-axis range limits. */
#define VPMS_MECH_OMEGA_LIMIT_RAD_S 100.0
#define VPMS_MECH_ACCEL_LIMIT_M_S2 2000.0
/** Largest attitude correction |theta| accepted by vpms_mech_correct, rad. */
#define VPMS_MECH_MAX_CORR_RAD 1.0
/** Init attitude: accepted orthonormality defect of A, or |  |q| - 1 |. */
#define VPMS_MECH_INIT_ORTH_TOL 1e-9

/** Mechanisation configuration. */
typedef struct {
    double rate_hz;          /**< IMU sample rate, Hz, in [50, 10000] */
    double omega_max_rad_s;  /**< accepted per-axis |omega_i|, rad/s, in (0, 100] */
    double accel_max_m_s2;   /**< accepted per-axis |n_i|, m/s^2, in (0, 2000] */
} vpms_mech_config_t;

/**
 * Mechanisation state, caller-allocated. Read the public fields directly;
 * never write them (use the functions). Values refer to the current tick
 * time t = tick * dt_s.
 */
typedef struct {
    /* ---- public, read-only ---- */
    double q_inertial[4];          /**< Lambda: paper-convention quaternion, C(Lambda) body -> inertial */
    double a_body_to_ecef[3][3];   /**< A_O/E = R3(u0 t) C(Lambda): ECS = A * ACS */
    double r_ecef[3];              /**< R, m (ECS) */
    double u_ecef[3];              /**< U, relative velocity, m/s (ECS) */
    double du_ecef[3];             /**< dU/dt at t (relative acceleration, eq. 8.2), m/s^2 (ECS) */
    double g_ecef[3];              /**< g_N used at t, m/s^2 (ECS) */
    double omega_body[3];          /**< last accepted omega_O, rad/s (ACS) */
    double n_body[3];              /**< last accepted n_O, m/s^2 (ACS) */
    uint64_t tick;                 /**< k: state time t = k * dt_s */
    uint32_t n_samples;            /**< samples accepted since init, saturates at 3 */
    double dt_s;                   /**< T = 1 / rate_hz */
    vpms_mech_config_t cfg;        /**< copy of the configuration */
    /* ---- private ---- */
    double q_lo[4];                /**< compensated-sum low part of Lambda */
    double r_lo[3];                /**< compensated-sum low part of R, m */
    double omega_prev[3];          /**< omega at t_{k-1} */
    double f_ecef[3];              /**< f = A n at t_k, ECS */
    double f_prev_ecef[3];         /**< f at t_{k-1}, ECS */
    double k_t12;                  /**< T / 12, s */
    double k_tt12;                 /**< T^2 / 12, s^2 */
    double k_tt60;                 /**< T^2 / 60, s^2 */
    double k_cor;                  /**< 1 / (1 + (u0 T)^2), implicit Coriolis solve */
    double r3_cs[2];               /**< cos, sin of u0 t at tick r3_tick (exact, libm) */
    uint64_t r3_tick;              /**< base tick of r3_cs */
    uint32_t magic;                /**< set by init */
} vpms_mech_t;

/**
 * @brief Fill a configuration with the defaults: rate VPMS_DEFAULT_IMU_RATE_HZ,
 *        35 rad/s (~2000 deg/s) and 160 m/s^2 (~16 g) per axis.
 * @return VPMS_OK; VPMS_E_NULL.
 */
vpms_status_t vpms_mech_config_default(vpms_mech_config_t *cfg);

/**
 * @brief Initialise at t = 0 from ECS position, velocity and attitude A_O/E.
 *
 * At t = 0 the inertial frame coincides with ECS, so C(Lambda) = A. A is
 * re-orthonormalised through the quaternion. No sample is held afterwards:
 * the first vpms_mech_step carries the sample at t = 0.
 * @param m      object to initialise (fully overwritten on success)
 * @param cfg    configuration (copied)
 * @param r_ecef R(0), m; u_ecef U(0), m/s; a_body_to_ecef A_O/E(0)
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG if cfg is out of range or not
 *         finite; VPMS_E_NONFINITE if r, u or A has NaN/Inf; VPMS_E_RANGE if
 *         A is not a proper rotation (orthonormality defect >
 *         VPMS_MECH_INIT_ORTH_TOL or det < 0) or |r| is outside the geodesy
 *         range (gravity cannot be evaluated there).
 */
vpms_status_t vpms_mech_init(vpms_mech_t *m, const vpms_mech_config_t *cfg,
                             const double r_ecef[3], const double u_ecef[3],
                             const double a_body_to_ecef[3][3]);

/**
 * @brief As vpms_mech_init, the attitude given as the paper-convention
 *        quaternion Lambda(0) (C(Lambda) = A_O/E(0)); it is normalised.
 * @return as vpms_mech_init; VPMS_E_RANGE if | |q| - 1 | > VPMS_MECH_INIT_ORTH_TOL.
 */
vpms_status_t vpms_mech_init_q(vpms_mech_t *m, const vpms_mech_config_t *cfg,
                               const double r_ecef[3], const double u_ecef[3],
                               const double q_inertial[4]);

/**
 * @brief Accept one IMU sample and propagate (see the algorithm above).
 * @param omega_body absolute angular rate omega_O, rad/s (ACS), point sample
 * @param n_body     specific force n_O, m/s^2 (ACS), point sample
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_STATE if m was not initialised or the
 *         tick counter would overflow; VPMS_E_NONFINITE if an input has
 *         NaN/Inf; VPMS_E_RANGE if |omega_i| > omega_max or |n_i| > accel_max,
 *         or the propagated position leaves the gravity model's domain. The
 *         state is untouched on any error.
 */
vpms_status_t vpms_mech_step(vpms_mech_t *m, const double omega_body[3],
                             const double n_body[3]);

/**
 * @brief Closed-loop correction (eq. 7.9): A-hat = exp(K_theta) A_C (a left
 *        rotation in ECS, applied exactly), U-hat = U_C - dU, R-hat = R_C - dR.
 *
 * The stored specific-force history is rotated with the attitude so the next
 * step's quadrature stays consistent; g_N and dU/dt are re-evaluated at R-hat.
 * Pass zero vectors for the parts not being corrected; none may be NULL.
 * @param theta_ecef small rotation theta (rad, ECS): estimated tilt of the
 *        computed ECS, A_C = (E - K_theta) A_true
 * @param du_ecef velocity error estimate, m/s (ECS)
 * @param dr_ecef position error estimate, m (ECS)
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_STATE if not initialised;
 *         VPMS_E_NONFINITE; VPMS_E_RANGE if |theta| > VPMS_MECH_MAX_CORR_RAD
 *         or R-hat leaves the gravity model's domain. Untouched on error.
 */
vpms_status_t vpms_mech_correct(vpms_mech_t *m, const double theta_ecef[3],
                                const double du_ecef[3], const double dr_ecef[3]);

/** @return t = tick * dt_s, s (0 for NULL). */
double vpms_mech_time_s(const vpms_mech_t *m);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_MECH_H */
