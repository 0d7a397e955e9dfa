/**
 * @file hpf.h
 * @brief Causal second-order Butterworth high-pass for 3-vectors.
 *
 * Used for the dynamic displacement (vibration about the static shape): the
 * core filters its displacement estimate, the simulator filters the truth with
 * the same filter, so estimate and truth go through identical dynamics.
 *
 * Analog prototype  H(s) = s^2 / (s^2 + sqrt(2) wc s + wc^2), mapped to z by
 * the bilinear transform with the corner prewarped (K = tan(pi fc / fs)), so
 * the digital filter is exactly -3 dB at fc and its response at f equals the
 * prototype's at fa = (fs / pi) tan(pi f / fs):
 *   |H(f)| = r^2 / sqrt(1 + r^4),  r = tan(pi f / fs) / tan(pi fc / fs).
 *
 * Start-up: the first sample x0 is taken as the input's value since t = -inf
 * (steady state), so a constant input gives exactly zero output from the first
 * sample on, with no start transient. Internally the filter runs on x - x0,
 * which keeps the arithmetic on small numbers (the static shape is ~10 m, the
 * vibration ~0.1 m).
 *
 * Memory: caller-allocated, fixed size, no heap.
 */
#ifndef VPMS_HPF_H
#define VPMS_HPF_H

#include <stdint.h>

#include "vpms/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Filter state; members private (set by vpms_hp2_init). */
typedef struct {
    double b0;          /**< numerator b0 = b2 = -b1 / 2 */
    double a1, a2;      /**< denominator 1 + a1 z^-1 + a2 z^-2 */
    double x_ref[3];    /**< first input sample (steady-state reference) */
    double s1[3], s2[3];/**< transposed direct form II states */
    double corner_hz, rate_hz;
    uint32_t primed;    /**< 1 once the first sample has been seen */
    uint32_t magic;     /**< VPMS_HP2_MAGIC once initialised */
} vpms_hp2_t;

#define VPMS_HP2_MAGIC 0x48503246u /* "HP2F" */

/**
 * Design the filter and clear its state.
 * @param f          filter (caller-allocated)
 * @param corner_hz  -3 dB corner (Hz), finite, > 0 and < 0.45 * rate_hz
 *                   (the prewarping tangent grows without bound at Nyquist)
 * @param rate_hz    sample rate (Hz) of the vpms_hp2_step calls, finite, > 0
 * @return VPMS_OK; VPMS_E_NULL (f NULL); VPMS_E_NONFINITE (an argument NaN or
 *         Inf); VPMS_E_RANGE (corner or rate out of range). On error *f is
 *         untouched.
 */
vpms_status_t vpms_hp2_init(vpms_hp2_t *f, double corner_hz, double rate_hz);

/**
 * Forget the signal history (the next sample becomes the new steady-state
 * reference); the design is kept.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_STATE (f not initialised).
 */
vpms_status_t vpms_hp2_reset(vpms_hp2_t *f);

/**
 * Filter one sample of a 3-vector (any units; y in the same units).
 * y may be the same array as x.
 * @return VPMS_OK; VPMS_E_NULL (any pointer NULL); VPMS_E_STATE (f not
 *         initialised); VPMS_E_NONFINITE (x has NaN or Inf). On error the
 *         state and y are untouched.
 */
vpms_status_t vpms_hp2_step(vpms_hp2_t *f, const double x[3], double y[3]);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_HPF_H */
