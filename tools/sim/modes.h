/**
 * @file modes.h
 * @brief Modal wing model for the simulator: turbulence-excited damped modes
 *        with exact truth of frequency and damping (issue 14, host only).
 *
 * Each mode k is a scalar second-order system in its modal coordinate x_k (m)
 *   x'' + 2 zeta(t) omega x' + omega^2 x = w(t),   E[w(t) w(s)] = q delta(t - s),
 * omega = 2 pi f_n, driven by seeded white noise (rng.h). Over one step h the
 * state s = (x, v) is propagated EXACTLY: s_{k+1} = Phi s_k + e_k with
 * Phi = exp(A h), A = [0 1; -omega^2 -2 zeta omega], and e_k ~ N(0, Qd),
 * Qd = int_0^h Phi(t) B q B^T Phi(t)^T dt (B = (0, 1)^T), drawn through the
 * Cholesky factor of Qd. For a stable mode Qd = Pinf - Phi Pinf Phi^T exactly,
 * with the stationary covariance Pinf = diag(q / (4 zeta omega^3), q / (4 zeta omega)).
 *
 * Time-varying damping (flutter onset): zeta ramps linearly from damping0 at
 * ramp_t0_s to damping1 at ramp_t1_s (constant outside); a step uses zeta at the
 * middle of the step (frozen over the step), and the noise intensity q stays
 * fixed (the turbulence does not change; the response grows as zeta falls).
 *
 * The three-axis outputs (frame: whatever frame the mode-shape directions are
 * given in, e.g. base ACS) are sums over the modes of dir_k * (x, v, a):
 *   displacement  sum dir_k x_k                      (m)
 *   velocity      sum dir_k v_k                      (m/s)
 *   acceleration  sum dir_k (-omega^2 x_k - 2 zeta omega v_k)  (m/s^2): the
 *                 structural response; the white forcing w itself (unbounded
 *                 pointwise) is left out.
 */
#ifndef VPMS_SIM_MODES_H
#define VPMS_SIM_MODES_H

#include <stdint.h>

#include "rng.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Most modes one model holds. */
#define SIM_MODES_MAX 8

/** One mode. */
typedef struct {
    double freq_hz;    /**< undamped natural frequency f_n (Hz), > 0 */
    double damping0;   /**< damping ratio zeta before/at ramp_t0_s, in (0, 1) */
    double damping1;   /**< damping ratio from ramp_t1_s on, in (0, 1) */
    double ramp_t0_s;  /**< ramp start (s); ramp_t1_s <= ramp_t0_s: constant damping0 */
    double ramp_t1_s;  /**< ramp end (s) */
    double rms_m;      /**< stationary RMS of x at damping0 (m), > 0; sets q = 4 zeta0 omega^3 rms^2 */
    double dir[3];     /**< mode-shape direction (normalised at init; nonzero) */
} sim_mode_cfg_t;

/** The model. */
typedef struct {
    unsigned n;                       /**< number of modes, 1..SIM_MODES_MAX */
    sim_mode_cfg_t mode[SIM_MODES_MAX];
    double rate_hz;                   /**< step rate (Hz), > 0 */
    uint64_t seed;                    /**< noise seed */
    int start_at_rest;                /**< 0: initial state drawn from the stationary
                                           distribution at damping0; 1: x = v = 0 */
} sim_modes_cfg_t;

typedef struct {
    sim_modes_cfg_t cfg;              /**< copy, directions normalised */
    rng_t rng;
    long k;                           /**< steps taken; time t = k / rate_hz */
    double x[SIM_MODES_MAX];          /**< modal displacement (m) */
    double v[SIM_MODES_MAX];          /**< modal velocity (m/s) */
    double q[SIM_MODES_MAX];          /**< white-noise intensity (m^2/s^3) */
    double zeta_step[SIM_MODES_MAX];  /**< zeta used by the last step */
    /* cached exact discretisation for zeta_cache */
    double zeta_cache[SIM_MODES_MAX];
    double phi[SIM_MODES_MAX][4];     /**< row-major Phi */
    double chol[SIM_MODES_MAX][3];    /**< lower Cholesky of Qd: l11, l21, l22 */
} sim_modes_t;

/**
 * Exact discretisation of one mode over h seconds.
 * omega (rad/s) > 0, 0 < zeta < 1, q >= 0, h > 0.
 * phi: row-major 2x2 transition; qd: (Qd11, Qd12, Qd22). Returns 0, or -1 on
 * bad arguments (outputs untouched).
 */
int sim_modes_discretise(double omega, double zeta, double q, double h,
                         double phi[4], double qd[3]);

/** Initialise from cfg (copied). Returns 0, or -1 if cfg is invalid (s untouched). */
int sim_modes_init(sim_modes_t *s, const sim_modes_cfg_t *cfg);

/** Advance every mode by one step 1 / rate_hz. */
void sim_modes_step(sim_modes_t *s);

/** Current time (s) of the state. */
double sim_modes_time(const sim_modes_t *s);

/** Three-axis outputs at the current state (any pointer may be NULL). */
void sim_modes_output(const sim_modes_t *s, double disp[3], double vel[3], double acc[3]);

/** Truth damping ratio of mode i at time t (s) (the ramp; NaN if i is out of range). */
double sim_modes_damping(const sim_modes_t *s, unsigned i, double t);

/** Truth undamped natural frequency of mode i (Hz; NaN if out of range). */
double sim_modes_freq_hz(const sim_modes_t *s, unsigned i);

/** Truth damped frequency f_n sqrt(1 - zeta^2) of mode i at time t (Hz). */
double sim_modes_damped_freq_hz(const sim_modes_t *s, unsigned i, double t);

/** Noise intensity q of mode i (m^2/s^3; NaN if out of range). */
double sim_modes_q(const sim_modes_t *s, unsigned i);

/** Normalised mode-shape direction of mode i into dir (unchanged if out of range). */
void sim_modes_dir(const sim_modes_t *s, unsigned i, double dir[3]);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_SIM_MODES_H */
