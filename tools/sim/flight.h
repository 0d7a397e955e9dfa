/**
 * @file flight.h
 * @brief In-flight trajectory of the aircraft frame (issue 12), exact.
 *
 * Straight-and-level cruise at speed V from a start point (geodetic lat, lon,
 * h, heading psi0), in the local NED frame of the start point (fixed in ECS;
 * the path is straight in that tangent plane, so it climbs by d^2 / (2 R_E),
 * ~280 m over 60 km), with a script of manoeuvres:
 *  - TURN: bank phi_k with heading rate psi' = g tan(phi_k) / V, both on the
 *    same smooth trapezoid profile T(t) (quintic smoothstep ramps of ramp_s);
 *  - PULLUP: flight-path rate gamma' = (n - 1) g / V on T(t), then a push-over
 *    at half that rate over (2 dur - ramp), so gamma returns to 0;
 *  - ROLL: roll angle 0 -> value (e.g. 2 pi) on a quintic smoothstep over dur.
 * Attitude: C_b^n = R3(psi) R2(gamma) R1(phi_turn + phi_roll) (aerospace axes,
 * velocity along body x), then ACS (X fwd, Y up, Z right wing). Rates and
 * angular accelerations are closed form (a chain of single-axis rotations).
 * Velocity U = V d(psi, gamma) and U' are closed form; the position is the
 * integral of U by 8-point Gauss-Legendre on pieces split at every profile
 * break point (the integrand is analytic on each piece, so the quadrature
 * error is at rounding level), carried forward over 0.1 s knots.
 * Load factor model (for the quasi-static wing deflection):
 *   n(t) - 1 = (V / g) gamma'(t) + sec(phi_turn(t)) - 1, with two derivatives.
 */
#ifndef VPMS_SIM_FLIGHT_H
#define VPMS_SIM_FLIGHT_H

#include "vpms/status.h"
#include "sim/traj.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SIM_FLIGHT_MAX_MAN 12

typedef enum { SIM_MAN_TURN = 1, SIM_MAN_PULLUP = 2, SIM_MAN_ROLL = 3 } sim_man_kind_t;

/** One manoeuvre. value: TURN bank (rad, + right wing down), PULLUP load factor
 *  (e.g. 2), ROLL total roll angle (rad). dur_s includes both ramps. */
typedef struct {
    sim_man_kind_t kind;
    double t0_s, dur_s, ramp_s, value;
} sim_manoeuvre_t;

typedef struct sim_flight {
    double lat_deg, lon_deg, h_m, heading_deg;
    double speed_mps;
    unsigned n_man;
    sim_manoeuvre_t man[SIM_FLIGHT_MAX_MAN];
} sim_flight_t;

#define SIM_FLIGHT_RING 64

/** Evaluation state: the start frame and the position knots. */
typedef struct {
    const sim_flight_t *f;
    double r0_ecef[3];
    double c_ne[3][3];            /**< NED (start point) -> ECS */
    long k_lo, k_hi;              /**< knots held: [k_lo, k_hi] */
    double knot_ned[SIM_FLIGHT_RING][3]; /**< integral of U_ned at knot k (index k % RING) */
    unsigned n_brk;
    double brk[7 * SIM_FLIGHT_MAX_MAN]; /**< sorted profile break points, s */
} sim_flight_state_t;

/** Bind a state to a flight. @return VPMS_OK; VPMS_E_NULL; VPMS_E_RANGE (bad
 *  script: speed <= 0, a ramp longer than half its manoeuvre, too many). */
vpms_status_t sim_flight_init(sim_flight_state_t *st, const sim_flight_t *f);

/** Exact aircraft-frame motion at t >= 0 (s); any order of t (older than the
 *  knot ring: integrated again from 0). @return VPMS_OK; VPMS_E_NULL;
 *  VPMS_E_RANGE (t < 0 or not finite, outside the gravity model). */
vpms_status_t sim_flight_eval(sim_flight_state_t *st, double t, vpms_traj_sample_t *out);

/** Load-factor model n - 1 (see above) and its first two time derivatives. */
void sim_flight_load(const sim_flight_t *f, double t, double *n1, double *dn1, double *ddn1);

/** The built-in script of the "flight" preset (scenario.c). */
extern const sim_flight_t sim_flight_default;

#ifdef __cplusplus
}
#endif

#endif /* VPMS_SIM_FLIGHT_H */
