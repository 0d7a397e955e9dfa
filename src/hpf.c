/* Second-order Butterworth high-pass, bilinear transform with prewarping. */
#include "vpms/hpf.h"

#include <math.h>
#include <stddef.h>

#define HP2_PI 3.14159265358979323846
#define HP2_SQRT2 1.41421356237309504880

static int is_finite(double v)
{
    /* v - v is NaN for NaN and Inf; no isfinite() needed (C99 freestanding-safe). */
    return (v - v) == 0.0;
}

vpms_status_t vpms_hp2_init(vpms_hp2_t *f, double corner_hz, double rate_hz)
{
    if (f == NULL) {
        return VPMS_E_NULL;
    }
    if (!is_finite(corner_hz) || !is_finite(rate_hz)) {
        return VPMS_E_NONFINITE;
    }
    if (!(rate_hz > 0.0) || !(corner_hz > 0.0) || !(corner_hz < 0.45 * rate_hz)) {
        return VPMS_E_RANGE;
    }
    const double k = tan(HP2_PI * corner_hz / rate_hz);
    const double norm = 1.0 / (1.0 + HP2_SQRT2 * k + k * k);
    f->b0 = norm;
    f->a1 = 2.0 * (k * k - 1.0) * norm;
    f->a2 = (1.0 - HP2_SQRT2 * k + k * k) * norm;
    f->corner_hz = corner_hz;
    f->rate_hz = rate_hz;
    for (int i = 0; i < 3; ++i) {
        f->x_ref[i] = 0.0;
        f->s1[i] = 0.0;
        f->s2[i] = 0.0;
    }
    f->primed = 0u;
    f->magic = VPMS_HP2_MAGIC;
    return VPMS_OK;
}

vpms_status_t vpms_hp2_reset(vpms_hp2_t *f)
{
    if (f == NULL) {
        return VPMS_E_NULL;
    }
    if (f->magic != VPMS_HP2_MAGIC) {
        return VPMS_E_STATE;
    }
    for (int i = 0; i < 3; ++i) {
        f->x_ref[i] = 0.0;
        f->s1[i] = 0.0;
        f->s2[i] = 0.0;
    }
    f->primed = 0u;
    return VPMS_OK;
}

vpms_status_t vpms_hp2_step(vpms_hp2_t *f, const double x[3], double y[3])
{
    if (f == NULL || x == NULL || y == NULL) {
        return VPMS_E_NULL;
    }
    if (f->magic != VPMS_HP2_MAGIC) {
        return VPMS_E_STATE;
    }
    if (!is_finite(x[0]) || !is_finite(x[1]) || !is_finite(x[2])) {
        return VPMS_E_NONFINITE;
    }
    if (f->primed == 0u) {
        /* Steady state for a constant x0: zero states on the input x - x0. */
        for (int i = 0; i < 3; ++i) {
            f->x_ref[i] = x[i];
        }
        f->primed = 1u;
    }
    const double b0 = f->b0;
    for (int i = 0; i < 3; ++i) {
        const double u = x[i] - f->x_ref[i];
        /* Transposed direct form II; b1 = -2 b0, b2 = b0. */
        const double v = b0 * u + f->s1[i];
        f->s1[i] = -2.0 * b0 * u - f->a1 * v + f->s2[i];
        f->s2[i] = b0 * u - f->a2 * v;
        y[i] = v;
    }
    return VPMS_OK;
}
