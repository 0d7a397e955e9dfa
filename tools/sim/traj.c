/* Exact analytic IMU trajectory generator. Model: see traj.h. */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "sim/traj.h"
#include "vpms/geodesy.h"
#include "vpms/vmath.h"

#define TRAJ_PI 3.14159265358979323846

vpms_status_t vpms_traj_init(vpms_traj_t *tr, const double r0_ecef[3], const double a_base[3][3])
{
    if (tr == NULL || r0_ecef == NULL || a_base == NULL) {
        return VPMS_E_NULL;
    }
    if (!vpms_v3_isfinite(r0_ecef) || !vpms_m3_isfinite(a_base)) {
        return VPMS_E_NONFINITE;
    }
    memset(tr, 0, sizeof(*tr));
    vpms_v3_copy(r0_ecef, tr->r0_ecef);
    vpms_m3_copy(a_base, tr->a_base);
    return VPMS_OK;
}

static vpms_status_t add_term(vpms_traj_term_t *terms, unsigned *n, const double amp[3],
                              double freq_hz, double phase_rad)
{
    if (amp == NULL) {
        return VPMS_E_NULL;
    }
    if (!vpms_v3_isfinite(amp) || !isfinite(freq_hz) || !isfinite(phase_rad)) {
        return VPMS_E_NONFINITE;
    }
    if (freq_hz < 0.0) {
        return VPMS_E_RANGE;
    }
    if (*n >= VPMS_TRAJ_MAX_TERMS) {
        return VPMS_E_FULL;
    }
    vpms_v3_copy(amp, terms[*n].amp);
    terms[*n].freq_hz = freq_hz;
    terms[*n].phase_rad = phase_rad;
    ++*n;
    return VPMS_OK;
}

vpms_status_t vpms_traj_add_pos(vpms_traj_t *tr, const double amp_m[3], double freq_hz,
                                double phase_rad)
{
    if (tr == NULL) {
        return VPMS_E_NULL;
    }
    return add_term(tr->pos, &tr->n_pos, amp_m, freq_hz, phase_rad);
}

vpms_status_t vpms_traj_add_rot(vpms_traj_t *tr, const double amp_rad[3], double freq_hz,
                                double phase_rad)
{
    if (tr == NULL) {
        return VPMS_E_NULL;
    }
    return add_term(tr->rot, &tr->n_rot, amp_rad, freq_hz, phase_rad);
}

/* x, x', x'' of a sum of vector sinusoids at t */
static void sum_terms(const vpms_traj_term_t *terms, unsigned n, double t, double x[3],
                      double dx[3], double ddx[3])
{
    vpms_v3_zero(x);
    vpms_v3_zero(dx);
    vpms_v3_zero(ddx);
    for (unsigned i = 0; i < n; ++i) {
        const double w = 2.0 * TRAJ_PI * terms[i].freq_hz;
        const double s = sin(w * t + terms[i].phase_rad);
        const double c = cos(w * t + terms[i].phase_rad);
        for (int j = 0; j < 3; ++j) {
            x[j] += terms[i].amp[j] * s;
            dx[j] += terms[i].amp[j] * w * c;
            ddx[j] -= terms[i].amp[j] * w * w * s;
        }
    }
}

/* J_r(e) v, the right Jacobian of exp applied to v */
static void right_jacobian_apply(const double e[3], const double v[3], double out[3])
{
    const double th2 = vpms_v3_dot(e, e);
    const double th = sqrt(th2);
    double c1, c2; /* (1 - cos th)/th^2, (th - sin th)/th^3 */
    if (th < 1e-3) {
        c1 = 0.5 - th2 / 24.0 + th2 * th2 / 720.0;
        c2 = 1.0 / 6.0 - th2 / 120.0 + th2 * th2 / 5040.0;
    } else {
        const double sh = sin(0.5 * th);
        c1 = 2.0 * sh * sh / th2;
        c2 = (th - sin(th)) / (th2 * th);
    }
    double k1[3], k2[3];
    vpms_v3_cross(e, v, k1);
    vpms_v3_cross(e, k1, k2);
    for (int i = 0; i < 3; ++i) {
        out[i] = v[i] - c1 * k1[i] + c2 * k2[i];
    }
}

vpms_status_t vpms_traj_eval(const vpms_traj_t *tr, double t, vpms_traj_sample_t *out)
{
    if (tr == NULL || out == NULL) {
        return VPMS_E_NULL;
    }
    if (!isfinite(t)) {
        return VPMS_E_NONFINITE;
    }
    double p[3], dp[3], ddp[3], e[3], de[3], dde[3];
    sum_terms(tr->pos, tr->n_pos, t, p, dp, ddp);
    sum_terms(tr->rot, tr->n_rot, t, e, de, dde);
    vpms_v3_axpy(p, t, tr->vel_base, p);
    vpms_v3_add(dp, tr->vel_base, dp);
    if (!(vpms_v3_norm(e) < TRAJ_PI)) {
        return VPMS_E_RANGE;
    }

    vpms_traj_sample_t s;
    double ex[3][3], d[3];
    s.t = t;
    vpms_v3_copy(e, s.eps);
    vpms_m3_mul_v(tr->a_base, p, d);
    vpms_v3_add(tr->r0_ecef, d, s.r_ecef);
    vpms_m3_mul_v(tr->a_base, dp, s.u_ecef);
    vpms_m3_mul_v(tr->a_base, ddp, s.du_ecef);
    vpms_m3_exp(e, ex);
    vpms_m3_mul(tr->a_base, (const double (*)[3])ex, s.a_body_to_ecef);

    double ue[3], ub[3];
    vpms_geo_earth_rate_ecef(ue);
    right_jacobian_apply(e, de, s.omega_rel_body);
    vpms_m3_tmul_v((const double (*)[3])s.a_body_to_ecef, ue, ub);
    vpms_v3_add(s.omega_rel_body, ub, s.omega_body);

    const vpms_status_t st = vpms_geo_gravity_ecef(s.r_ecef, s.g_ecef);
    if (st != VPMS_OK) {
        return VPMS_E_RANGE;
    }
    double cor[3], f[3];
    vpms_v3_cross(ue, s.u_ecef, cor);
    for (int i = 0; i < 3; ++i) {
        f[i] = s.du_ecef[i] + 2.0 * cor[i] - s.g_ecef[i];
    }
    vpms_m3_tmul_v((const double (*)[3])s.a_body_to_ecef, f, s.n_body);

    double r3[3][3], c[3][3];
    vpms_m3_r3(VPMS_EARTH_RATE_RAD_S * t, r3);
    vpms_m3_tmul((const double (*)[3])r3, (const double (*)[3])s.a_body_to_ecef, c);
    vpms_q_from_m3((const double (*)[3])c, s.q_inertial);
    *out = s;
    return VPMS_OK;
}

vpms_status_t vpms_traj_base_from_geodetic(double lat_rad, double lon_rad, double h_m,
                                           double heading_rad, double pitch_rad,
                                           double roll_rad, double r0_ecef[3],
                                           double a_base[3][3])
{
    if (r0_ecef == NULL || a_base == NULL) {
        return VPMS_E_NULL;
    }
    if (!isfinite(heading_rad) || !isfinite(pitch_rad) || !isfinite(roll_rad)) {
        return VPMS_E_NONFINITE;
    }
    const double llh[3] = { lat_rad, lon_rad, h_m };
    double r[3], cne[3][3];
    vpms_status_t st = vpms_geo_to_ecef(llh, r);
    if (st != VPMS_OK) {
        return st;
    }
    st = vpms_geo_ned_to_ecef(lat_rad, lon_rad, cne);
    if (st != VPMS_OK) {
        return st;
    }
    /* C_b^n of the aerospace body frame (x fwd, y right, z down), ZYX Euler */
    const double cy = cos(heading_rad), sy = sin(heading_rad);
    const double cp = cos(pitch_rad), sp = sin(pitch_rad);
    const double cr = cos(roll_rad), sr = sin(roll_rad);
    const double cbn[3][3] = {
        { cp * cy, -cr * sy + sr * sp * cy, sr * sy + cr * sp * cy },
        { cp * sy, cr * cy + sr * sp * sy, -sr * cy + cr * sp * sy },
        { -sp, sr * cp, cr * cp },
    };
    /* ACS (X fwd, Y up, Z right) -> aerospace body: x = X, y = Z, z = -Y */
    const double p_acs[3][3] = { { 1.0, 0.0, 0.0 }, { 0.0, 0.0, 1.0 }, { 0.0, -1.0, 0.0 } };
    double tmp[3][3];
    vpms_m3_mul(cbn, p_acs, tmp);
    vpms_m3_mul((const double (*)[3])cne, (const double (*)[3])tmp, a_base);
    vpms_v3_copy(r, r0_ecef);
    return VPMS_OK;
}
