/**
 * @file traj.h
 * @brief Exact analytic IMU trajectory generator (host-side simulation).
 *
 * An IMU point whose ECS position and body -> ECS attitude are
 *   R(t)     = R0 + A_base p(t),
 *   A_O/E(t) = A_base exp(K_eps(t)),
 * with p(t) = v0 t + sum_i a_i sin(2 pi f_i t + ph_i)  (m, base ACS axes) and
 *      eps(t) = sum_j b_j sin(2 pi g_j t + ps_j)      (rad, rotation vector in
 *      base ACS axes), each a sum of vector sinusoids (a term with frequency 0
 *      is the constant a sin(ph)). Classic coning of half-angle beta at Omega:
 *      eps = beta (cos Omega t, sin Omega t, 0) = terms {(beta,0,0), f, pi/2}
 *      and {(0,beta,0), f, 0}.
 *
 * Everything is closed form (no numerical differentiation or integration):
 *   U = A_base p', U' = A_base p'',
 *   omega_O = J_r(eps) eps' + A_O/E^T u   (absolute rate, ACS; J_r the right
 *            Jacobian of exp: J_r = E - (1 - cos e)/e^2 K_eps + (e - sin e)/e^3 K_eps^2),
 *   n_O = A_O/E^T (U' + 2 u x U - g_N(R))  (g_N from vpms_geo_gravity_ecef),
 *   Lambda(t) with C(Lambda) = R3(u0 t)^T A_O/E(t) (vmath.h conventions).
 * Frames: ACS X forward, Y up, Z right wing; ECS = WGS-84 ECEF.
 */
#ifndef VPMS_SIM_TRAJ_H
#define VPMS_SIM_TRAJ_H

#include "vpms/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Sinusoid terms per sum (translation, rotation). */
#define VPMS_TRAJ_MAX_TERMS 48

/** One vector sinusoid: amp * sin(2 pi freq_hz t + phase_rad). */
typedef struct {
    double amp[3];    /**< amplitude vector (m or rad), base ACS axes */
    double freq_hz;   /**< >= 0 */
    double phase_rad;
} vpms_traj_term_t;

/** Trajectory description. Fill with vpms_traj_init then the add functions. */
typedef struct {
    double r0_ecef[3];             /**< R0, m */
    double a_base[3][3];           /**< A_base: base ACS -> ECS */
    double vel_base[3];            /**< v0, constant velocity of p, m/s (base ACS) */
    unsigned n_pos;                /**< used terms of pos[] */
    vpms_traj_term_t pos[VPMS_TRAJ_MAX_TERMS];  /**< p(t) sinusoids, m */
    unsigned n_rot;                /**< used terms of rot[] */
    vpms_traj_term_t rot[VPMS_TRAJ_MAX_TERMS];  /**< eps(t) sinusoids, rad */
} vpms_traj_t;

/** Exact motion quantities at one time. */
typedef struct {
    double t;                      /**< s */
    double r_ecef[3];              /**< R, m */
    double u_ecef[3];              /**< U = R', m/s */
    double du_ecef[3];             /**< U', m/s^2 */
    double a_body_to_ecef[3][3];   /**< A_O/E */
    double q_inertial[4];          /**< Lambda (paper convention, lambda0 >= 0) */
    double omega_body[3];          /**< omega_O absolute, rad/s (ACS) */
    double omega_rel_body[3];      /**< body rate relative to ECS, rad/s (ACS) */
    double domega_rel_body[3];     /**< d/dt of omega_rel_body (components in the
                                        moving ACS), rad/s^2 */
    double n_body[3];              /**< n_O specific force, m/s^2 (ACS) */
    double g_ecef[3];              /**< g_N(R), m/s^2 */
    double eps[3];                 /**< eps(t), rad */
} vpms_traj_sample_t;

/**
 * @brief Empty trajectory at rest: R0 = r0_ecef, A_base = a_base, no terms,
 *        v0 = 0.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE.
 */
vpms_status_t vpms_traj_init(vpms_traj_t *tr, const double r0_ecef[3],
                             const double a_base[3][3]);

/**
 * @brief Append a translation (p) or rotation (eps) sinusoid.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE; VPMS_E_RANGE if freq < 0;
 *         VPMS_E_FULL if VPMS_TRAJ_MAX_TERMS terms are already used.
 */
vpms_status_t vpms_traj_add_pos(vpms_traj_t *tr, const double amp_m[3],
                                double freq_hz, double phase_rad);
vpms_status_t vpms_traj_add_rot(vpms_traj_t *tr, const double amp_rad[3],
                                double freq_hz, double phase_rad);

/**
 * @brief Evaluate the exact motion at time t (s).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE if t is not finite;
 *         VPMS_E_RANGE if |eps(t)| >= pi (exp no longer one-to-one) or the
 *         position leaves the gravity model's domain.
 */
vpms_status_t vpms_traj_eval(const vpms_traj_t *tr, double t, vpms_traj_sample_t *out);

/** Motion of a frame C relative to its parent P, in P axes: offset c and its
 *  first two derivatives (m, m/s, m/s^2), attitude C -> P e, C's rate
 *  relative to P in C axes v (rad/s) and its derivative dv (rad/s^2), and the
 *  rotation vector eps it came from (copied into the sample, informative). */
typedef struct {
    double c[3], dc[3], ddc[3];
    double e[3][3];
    double v[3], dv[3];
    double eps[3];
} vpms_traj_rel_t;

/** Relative motion of tr at t (see vpms_traj_eval_child for the model).
 *  @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE; VPMS_E_RANGE (|eps| >= pi). */
vpms_status_t vpms_traj_rel_eval(const vpms_traj_t *tr, double t, vpms_traj_rel_t *rel);

/** Compose a parent sample with a relative motion (formulas of
 *  vpms_traj_eval_child) and complete it (vpms_traj_finish).
 *  @return VPMS_OK; VPMS_E_NULL; VPMS_E_RANGE (outside the gravity model). */
vpms_status_t vpms_traj_compose(const vpms_traj_sample_t *parent, const vpms_traj_rel_t *rel,
                               double t, vpms_traj_sample_t *out);

/**
 * @brief Exact motion of a frame C carried by a moving parent frame P
 *        (a point on a vibrating fuselage, a wing tip on it, ...).
 *
 * tr is read as C's motion relative to P: offset c(t) = r0 + M p(t) in P
 * axes, attitude C -> P  E(t) = M exp(K_eps(t)), with M = tr->a_base (the
 * mounting, fixed) and r0 = tr->r0_ecef (here an offset in P axes, m). With
 * P's R, U, U', A, w = omega_rel_body, w' = domega_rel_body (all from parent):
 *   R_C = R + A c,   U_C = U + A (w x c + c'),
 *   U_C' = U' + A (w' x c + w x (w x c) + 2 w x c' + c''),
 *   A_C = A E,  w_C = E^T w + v,  w_C' = E^T w' - v x (E^T w) + v',
 * v = J_r(eps) eps' and v' = J_r eps'' + (dJ_r/dt) eps' (closed form).
 * vpms_traj_eval is this with a parent at rest at the ECS origin, axes = ECS.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE; VPMS_E_RANGE (as
 *         vpms_traj_eval).
 */
vpms_status_t vpms_traj_eval_child(const vpms_traj_sample_t *parent, const vpms_traj_t *tr,
                                   double t, vpms_traj_sample_t *out);

/**
 * @brief Complete a sample whose t, r_ecef, u_ecef, du_ecef, a_body_to_ecef,
 *        omega_rel_body and domega_rel_body are set: absolute rate, gravity,
 *        specific force n_O and the inertial quaternion (as vpms_traj_eval).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_RANGE (outside the gravity model).
 */
vpms_status_t vpms_traj_finish(vpms_traj_sample_t *s);

/**
 * @brief Site frame for an aircraft: R0 (ECS) of geodetic (lat, lon, h) and
 *        A_base = ACS -> ECS for heading (from North towards East), pitch
 *        (nose up positive) and roll (right wing down positive), all rad.
 *        ACS: X forward, Y up, Z right wing.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE; VPMS_E_RANGE (see
 *         vpms_geo_to_ecef).
 */
vpms_status_t vpms_traj_base_from_geodetic(double lat_rad, double lon_rad, double h_m,
                                           double heading_rad, double pitch_rad,
                                           double roll_rad, double r0_ecef[3],
                                           double a_base[3][3]);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_SIM_TRAJ_H */
