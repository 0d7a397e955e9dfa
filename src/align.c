/* Static initial alignment from data: levelling from gravity, heading from the
 * NS (TRIAD), position from the NS and the lever arm. See align.h. */
#include "vpms/align.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "vpms/geodesy.h"
#include "vpms/vmath.h"

#define CM3(m) ((const double (*)[3])(m))
#define ALIGN_ORTH_TOL 1e-6

void vpms_align_acc_init(vpms_align_acc_t *acc)
{
    if (acc == NULL) {
        return;
    }
    acc->n = 0u;
    acc->rejected = 0u;
    for (int k = 0; k < 3; ++k) {
        acc->sum_f_mps2[k] = 0.0;
        acc->sum_f2[k] = 0.0;
        acc->sum_w_rad_s[k] = 0.0;
    }
}

vpms_status_t vpms_align_acc_add(vpms_align_acc_t *acc, const vpms_imu_sample_t *s)
{
    if (acc == NULL || s == NULL) {
        return VPMS_E_NULL;
    }
    if (!vpms_v3_isfinite(s->f_body_mps2) || !vpms_v3_isfinite(s->w_body_rad_s)) {
        if (acc->rejected < UINT32_MAX) {
            acc->rejected += 1u;
        }
        return VPMS_E_NONFINITE;
    }
    if (acc->n == UINT32_MAX) {
        return VPMS_E_FULL;
    }
    acc->n += 1u;
    for (int k = 0; k < 3; ++k) {
        acc->sum_f_mps2[k] += s->f_body_mps2[k];
        acc->sum_f2[k] += s->f_body_mps2[k] * s->f_body_mps2[k];
        acc->sum_w_rad_s[k] += s->w_body_rad_s[k];
    }
    return VPMS_OK;
}

vpms_status_t vpms_align_acc_mean(const vpms_align_acc_t *acc, double f_mean_body_mps2[3],
                                  double f_std_mps2[3], double w_mean_body_rad_s[3])
{
    if (acc == NULL) {
        return VPMS_E_NULL;
    }
    if (acc->n < 2u) {
        return VPMS_E_EMPTY;
    }
    const double n = (double)acc->n;
    for (int k = 0; k < 3; ++k) {
        const double m = acc->sum_f_mps2[k] / n;
        if (f_mean_body_mps2 != NULL) {
            f_mean_body_mps2[k] = m;
        }
        if (f_std_mps2 != NULL) {
            const double var = (acc->sum_f2[k] - n * m * m) / (n - 1.0);
            f_std_mps2[k] = var > 0.0 ? sqrt(var) : 0.0;
        }
        if (w_mean_body_rad_s != NULL) {
            w_mean_body_rad_s[k] = acc->sum_w_rad_s[k] / n;
        }
    }
    return VPMS_OK;
}

static int proper_rotation(const double m[3][3])
{
    return vpms_m3_isfinite(m) && vpms_m3_orth_error(m) <= ALIGN_ORTH_TOL && vpms_m3_det(m) > 0.0;
}

/* Orthonormal triad (t1 = a/|a|, t2 = a x b / |a x b|, t3 = t1 x t2) as the
 * columns of out. @return 0 if a and b are (nearly) parallel. */
static int triad(const double a[3], const double b[3], double out[3][3])
{
    double t1[3], t2[3], t3[3], c[3];
    vpms_v3_scale(a, 1.0 / vpms_v3_norm(a), t1);
    vpms_v3_cross(t1, b, c);
    const double nc = vpms_v3_norm(c);
    if (!(nc > 1e-3 * vpms_v3_norm(b))) {
        return 0;
    }
    vpms_v3_scale(c, 1.0 / nc, t2);
    vpms_v3_cross(t1, t2, t3);
    for (int r = 0; r < 3; ++r) {
        out[r][0] = t1[r];
        out[r][1] = t2[r];
        out[r][2] = t3[r];
    }
    return 1;
}

vpms_status_t vpms_align_static(const vpms_ns_sample_t *ns, const double f_mean_body_mps2[3],
                                const double mount_body_to_ns[3][3], const double lever_ns_m[3],
                                vpms_nav_init_t *init)
{
    if (ns == NULL || f_mean_body_mps2 == NULL || mount_body_to_ns == NULL || lever_ns_m == NULL ||
        init == NULL) {
        return VPMS_E_NULL;
    }
    if (!vpms_v3_isfinite(ns->r_ecef_m) || !vpms_v3_isfinite(ns->u_ecef_mps) ||
        !vpms_m3_isfinite(CM3(ns->a_ns_to_ecef)) || !vpms_v3_isfinite(f_mean_body_mps2) ||
        !vpms_m3_isfinite(mount_body_to_ns) || !vpms_v3_isfinite(lever_ns_m)) {
        return VPMS_E_NONFINITE;
    }
    if (!proper_rotation(CM3(ns->a_ns_to_ecef)) || !proper_rotation(mount_body_to_ns)) {
        return VPMS_E_RANGE;
    }
    double lever_ecef[3], r[3], g[3];
    vpms_m3_mul_v(CM3(ns->a_ns_to_ecef), lever_ns_m, lever_ecef);
    vpms_v3_add(ns->r_ecef_m, lever_ecef, r);
    const vpms_status_t st = vpms_geo_gravity_ecef(r, g);
    if (st != VPMS_OK) {
        return st;
    }
    const double gn = vpms_v3_norm(g);
    const double fn = vpms_v3_norm(f_mean_body_mps2);
    if (!(fn >= 0.5 * gn && fn <= 1.5 * gn)) {
        return VPMS_E_RANGE;
    }
    /* nominal attitude IMU -> ECS */
    double a_nom[3][3];
    vpms_m3_mul(CM3(ns->a_ns_to_ecef), mount_body_to_ns, a_nom);
    /* secondary vector: the IMU axis least parallel to f_body */
    int axis = 0;
    for (int k = 1; k < 3; ++k) {
        if (fabs(f_mean_body_mps2[k]) < fabs(f_mean_body_mps2[axis])) {
            axis = k;
        }
    }
    double s_body[3] = {0.0, 0.0, 0.0}, s_ecef[3], up_ecef[3];
    s_body[axis] = 1.0;
    vpms_m3_mul_v(CM3(a_nom), s_body, s_ecef);
    vpms_v3_scale(g, -1.0, up_ecef);
    double tb[3][3], te[3][3], a[3][3];
    if (!triad(f_mean_body_mps2, s_body, tb) || !triad(up_ecef, s_ecef, te)) {
        return VPMS_E_RANGE; /* cannot happen for |f| ~ g: the chosen axis is < 55 deg from horizontal */
    }
    vpms_m3_mult(CM3(te), CM3(tb), a); /* A = Te * Tb^T */
    if (!proper_rotation(CM3(a))) {
        return VPMS_E_RANGE;
    }
    vpms_v3_copy(r, init->r_ecef_m);
    vpms_v3_copy(ns->u_ecef_mps, init->u_ecef_mps);
    vpms_m3_copy(CM3(a), init->a_body_to_ecef);
    return VPMS_OK;
}
