/**
 * @file vmath.h
 * @brief 3-vectors, 3x3 matrices and Rodrigues-Hamilton quaternions.
 *
 * Storage: plain arrays. A vector is `double v[3]`, a matrix `double m[3][3]`
 * row-major (m[row][col]), a quaternion `double q[4]` scalar first
 * (q[0] = lambda0, q[1..3] = lambda = (lambda1, lambda2, lambda3)), as the paper.
 * Results go through pointer parameters. Every function here may be called with
 * an output that aliases any of its inputs (results are formed in locals and
 * copied out last). None of these functions checks for NULL or NaN: they are
 * the inner arithmetic; the callers (mech, filter) validate their inputs.
 *
 * ## Conventions (written once, used everywhere in vpms)
 *
 * - Skew matrix: K_a = [a x], i.e. K_a x = a x x,
 *   K_a = [[0, -a3, a2], [a3, 0, -a1], [-a2, a1, 0]]. The paper uses the same
 *   "skew-symmetric matrix composed of" for lambda (eq. 4.1) and for theta-hat
 *   (eq. 7.9, A-hat = (E + K_theta) A_C); with K_a = [a x] eqs. 5.1 and 7.9 agree.
 * - Rotation vector phi: exp(K_phi) = E + sin|phi|/|phi| K_phi
 *   + (1 - cos|phi|)/|phi|^2 K_phi^2 rotates a vector by |phi| right-handedly
 *   about phi.
 * - Hamilton product p o q = (p0 q0 - p.q, p0 q + q0 p + p x q).
 * - The standard Hamilton rotation matrix of a unit quaternion q is
 *   M(q) = (2 q0^2 - 1) E + 2 q q^T + 2 q0 K_q, with M(q) v = q o v o q*.
 *   vpms_q_exp(phi) is the q with M(q) = exp(K_phi).
 * - The paper's direction-cosine matrix of Lambda (eq. 4.1) is
 *   C(Lambda) = (2 lambda0^2 - 1) E + 2 lambda lambda^T - 2 lambda0 K_lambda
 *            = M(Lambda*) = M(Lambda)^T,
 *   and C(Lambda) v = Lambda* o v o Lambda. In vpms C(Lambda) maps ACS (body)
 *   vectors to the inertial frame: eq. 4.1 uses A_O/E n_O as an ECS vector,
 *   and A_O/E = R3(u0 t) C(Lambda). So the paper's Lambda is the conjugate of
 *   the usual body->inertial Hamilton quaternion (equivalently, it is the usual
 *   inertial->body quaternion).
 * - Kinematics: with body absolute rate omega (ACS), dC/dt = C K_omega and
 *   dLambda/dt = 0.5 M_omega Lambda with M_omega Lambda = -(0, omega) o Lambda,
 *   i.e. (rows lambda0..lambda3)
 *     M_omega = [[  0,   w1,  w2,  w3],
 *                [-w1,    0,  w3, -w2],
 *                [-w2,  -w3,   0,  w1],
 *                [-w3,   w2, -w1,   0]]   (skew-symmetric, as the paper says).
 *   A finite body rotation by rotation vector phi over a step is
 *   Lambda+ = exp(phi)* o Lambda (vpms_q_exp, vpms_q_conj, vpms_q_mul).
 * - Frames: inertial = ECS frozen at the mechanisation epoch t = 0;
 *   R3(a) = [[cos a, sin a, 0], [-sin a, cos a, 0], [0, 0, 1]] maps inertial
 *   vectors to ECS at t with a = u0 t (vpms_m3_r3).
 *   "A_body_to_ecef" below always means A_O/E: ECS = A_O/E * ACS.
 */
#ifndef VPMS_VMATH_H
#define VPMS_VMATH_H

#ifdef __cplusplus
extern "C" {
#endif

/* ---- 3-vectors ---------------------------------------------------------- */

/** out = a */
void vpms_v3_copy(const double a[3], double out[3]);
/** out = 0 */
void vpms_v3_zero(double out[3]);
/** out = a + b */
void vpms_v3_add(const double a[3], const double b[3], double out[3]);
/** out = a - b */
void vpms_v3_sub(const double a[3], const double b[3], double out[3]);
/** out = s a */
void vpms_v3_scale(const double a[3], double s, double out[3]);
/** out = a + s b */
void vpms_v3_axpy(const double a[3], double s, const double b[3], double out[3]);
/** @return a . b */
double vpms_v3_dot(const double a[3], const double b[3]);
/** out = a x b */
void vpms_v3_cross(const double a[3], const double b[3], double out[3]);
/** @return Euclidean norm |a| (overflow-safe scaling is not done; SI magnitudes) */
double vpms_v3_norm(const double a[3]);
/** @return 1 if all three components are finite (no NaN/Inf), else 0 */
int vpms_v3_isfinite(const double a[3]);

/* ---- 3x3 matrices ------------------------------------------------------- */

/** out = a */
void vpms_m3_copy(const double a[3][3], double out[3][3]);
/** out = E */
void vpms_m3_identity(double out[3][3]);
/** out = a b */
void vpms_m3_mul(const double a[3][3], const double b[3][3], double out[3][3]);
/** out = a^T b */
void vpms_m3_tmul(const double a[3][3], const double b[3][3], double out[3][3]);
/** out = a b^T */
void vpms_m3_mult(const double a[3][3], const double b[3][3], double out[3][3]);
/** out = a^T */
void vpms_m3_transpose(const double a[3][3], double out[3][3]);
/** out = a v */
void vpms_m3_mul_v(const double a[3][3], const double v[3], double out[3]);
/** out = a^T v */
void vpms_m3_tmul_v(const double a[3][3], const double v[3], double out[3]);
/** out = K_a = [a x] (see conventions) */
void vpms_m3_skew(const double a[3], double out[3][3]);
/** out = exp(K_phi), the Rodrigues rotation matrix; exact for any |phi|,
 *  accurate to rounding for small |phi| (phi = 0 gives E). */
void vpms_m3_exp(const double phi[3], double out[3][3]);
/** phi with exp(K_phi) = a, |phi| <= pi, for a proper rotation matrix a
 *  (via vpms_q_from_m3 and vpms_q_log; accurate for small angles). */
void vpms_m3_log(const double a[3][3], double phi[3]);
/** out = R3(angle) = [[c, s, 0], [-s, c, 0], [0, 0, 1]] (inertial -> ECS for
 *  angle = u0 t). */
void vpms_m3_r3(double angle_rad, double out[3][3]);
/** @return max_ij |(a^T a - E)_ij|: orthonormality defect */
double vpms_m3_orth_error(const double a[3][3]);
/** @return determinant of a */
double vpms_m3_det(const double a[3][3]);
/** @return 1 if all nine entries are finite, else 0 */
int vpms_m3_isfinite(const double a[3][3]);
/** @return rotation angle (rad, in [0, pi]) of a^T b: the attitude difference
 *  between two rotation matrices (|vpms_m3_log(a^T b)|). */
double vpms_m3_angle_between(const double a[3][3], const double b[3][3]);

/* ---- quaternions (Rodrigues-Hamilton parameters, scalar first) ----------- */

/** out = p o q (Hamilton product) */
void vpms_q_mul(const double p[4], const double q[4], double out[4]);
/** out = q* = (q0, -q1, -q2, -q3) */
void vpms_q_conj(const double q[4], double out[4]);
/** @return |q| */
double vpms_q_norm(const double q[4]);
/** out = q / |q|; if |q| is 0 or not finite, out = (1, 0, 0, 0) and 0 is
 *  returned, else 1. */
int vpms_q_normalize(const double q[4], double out[4]);
/** C = C(q) = (2 q0^2 - 1) E + 2 q q^T - 2 q0 K_q, the paper's eq. 4.1 matrix
 *  (body -> inertial when q is the mechanisation's Lambda). q must be unit. */
void vpms_q_to_m3(const double q[4], double c[3][3]);
/** M = M(q) = (2 q0^2 - 1) E + 2 q q^T + 2 q0 K_q, the standard Hamilton
 *  rotation matrix (M(q) = C(q*)). q must be unit. */
void vpms_q_hamilton_m3(const double q[4], double m[3][3]);
/** The unit quaternion q with vpms_q_to_m3(q) = c (paper convention), sign
 *  chosen with q0 >= 0 (Shepperd's method: stable for every rotation).
 *  c must be a proper rotation matrix. */
void vpms_q_from_m3(const double c[3][3], double q[4]);
/** out = q* o v o q = C(q) v: rotates v by the paper-convention q. */
void vpms_q_rotate(const double q[4], const double v[3], double out[3]);
/** q = exp(phi/2) = (cos(|phi|/2), sin(|phi|/2) phi/|phi|): the exact
 *  exponential map, M(q) = exp(K_phi), C(q*) = exp(K_phi). */
void vpms_q_exp(const double phi[3], double q[4]);
/** phi = log: inverse of vpms_q_exp for unit q, |phi| <= pi (q and -q give
 *  the same phi). */
void vpms_q_log(const double q[4], double phi[3]);
/** m = M_omega, the 4x4 rate matrix with dLambda/dt = 0.5 M_omega Lambda
 *  (see conventions), row-major. */
void vpms_q_rate_m4(const double omega[3], double m[4][4]);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_VMATH_H */
