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

/* Coefficients of J_r(e) = E - c1 K_e + c2 K_e^2 and their derivatives with
 * respect to the angle th divided by th: g1 = c1'(th)/th, g2 = c2'(th)/th (so
 * d c1/dt = g1 (e . e')). Series below the thresholds (no cancellation). */
static void jr_coeffs(double th2, double *c1, double *c2, double *g1, double *g2)
{
    const double th = sqrt(th2);
    if (th < 1e-3) {
        *c1 = 0.5 - th2 / 24.0 + th2 * th2 / 720.0;
        *c2 = 1.0 / 6.0 - th2 / 120.0 + th2 * th2 / 5040.0;
    } else {
        const double sh = sin(0.5 * th);
        *c1 = 2.0 * sh * sh / th2;
        *c2 = (th - sin(th)) / (th2 * th);
    }
    if (th < 2e-2) {
        *g1 = -1.0 / 12.0 + th2 / 180.0 - th2 * th2 / 6720.0;
        *g2 = -1.0 / 60.0 + th2 / 1260.0 - th2 * th2 / 60480.0;
    } else {
        const double s = sin(th), c = cos(th);
        *g1 = (s / th2 - 2.0 * (1.0 - c) / (th2 * th)) / th;
        *g2 = ((1.0 - c) / (th2 * th) - 3.0 * (th - s) / (th2 * th2)) / th;
    }
}

/* v = J_r(e) de (the body rate of exp(K_e)) and its derivative
 * v' = J_r dde - c1' e x de + c2' e x (e x de) + c2 de x (e x de). */
static void rot_rate(const double e[3], const double de[3], const double dde[3], double v[3],
                     double dv[3])
{
    const double th2 = vpms_v3_dot(e, e);
    double c1, c2, g1, g2;
    jr_coeffs(th2, &c1, &c2, &g1, &g2);
    double k1[3], k2[3], m1[3], m2[3], ed[3], eed[3], deed[3];
    vpms_v3_cross(e, de, k1);
    vpms_v3_cross(e, k1, k2);
    for (int i = 0; i < 3; ++i) {
        v[i] = de[i] - c1 * k1[i] + c2 * k2[i];
    }
    vpms_v3_cross(e, dde, m1);
    vpms_v3_cross(e, m1, m2);
    const double edot = vpms_v3_dot(e, de);
    vpms_v3_copy(k1, ed);
    vpms_v3_copy(k2, eed);
    vpms_v3_cross(de, k1, deed);
    for (int i = 0; i < 3; ++i) {
        dv[i] = dde[i] - c1 * m1[i] + c2 * m2[i] - g1 * edot * ed[i] + g2 * edot * eed[i] +
                c2 * deed[i];
    }
}

vpms_status_t vpms_traj_finish(vpms_traj_sample_t *s)
{
    if (s == NULL) {
        return VPMS_E_NULL;
    }
    double ue[3], ub[3];
    vpms_geo_earth_rate_ecef(ue);
    vpms_m3_tmul_v((const double (*)[3])s->a_body_to_ecef, ue, ub);
    vpms_v3_add(s->omega_rel_body, ub, s->omega_body);

    const vpms_status_t st = vpms_geo_gravity_ecef(s->r_ecef, s->g_ecef);
    if (st != VPMS_OK) {
        return VPMS_E_RANGE;
    }
    double cor[3], f[3];
    vpms_v3_cross(ue, s->u_ecef, cor);
    for (int i = 0; i < 3; ++i) {
        f[i] = s->du_ecef[i] + 2.0 * cor[i] - s->g_ecef[i];
    }
    vpms_m3_tmul_v((const double (*)[3])s->a_body_to_ecef, f, s->n_body);

    double r3[3][3], c[3][3];
    vpms_m3_r3(VPMS_EARTH_RATE_RAD_S * s->t, r3);
    vpms_m3_tmul((const double (*)[3])r3, (const double (*)[3])s->a_body_to_ecef, c);
    vpms_q_from_m3((const double (*)[3])c, s->q_inertial);
    return VPMS_OK;
}

vpms_status_t vpms_traj_compose(const vpms_traj_sample_t *parent, const vpms_traj_rel_t *rel,
                               double t, vpms_traj_sample_t *out)
{
    if (parent == NULL || rel == NULL || out == NULL) {
        return VPMS_E_NULL;
    }
    const double *c = rel->c, *dc = rel->dc, *ddc = rel->ddc, *v = rel->v, *dv = rel->dv;
    const double (*em)[3] = rel->e;
    const double (*ap)[3] = parent->a_body_to_ecef;
    const double *w = parent->omega_rel_body, *dw = parent->domega_rel_body;
    vpms_traj_sample_t s;
    double x[3], y[3], z[3], d[3];
    s.t = t;
    vpms_v3_copy(rel->eps, s.eps);
    /* R_C = R + A c */
    vpms_m3_mul_v(ap, c, d);
    vpms_v3_add(parent->r_ecef, d, s.r_ecef);
    /* U_C = U + A (w x c + c') */
    vpms_v3_cross(w, c, x);
    vpms_v3_add(x, dc, y);
    vpms_m3_mul_v(ap, y, d);
    vpms_v3_add(parent->u_ecef, d, s.u_ecef);
    /* U_C' = U' + A (w' x c + w x (w x c) + 2 w x c' + c'') */
    double wwc[3], wdc[3];
    vpms_v3_cross(w, x, wwc);
    vpms_v3_cross(w, dc, wdc);
    vpms_v3_cross(dw, c, z);
    for (int i = 0; i < 3; ++i) {
        y[i] = z[i] + wwc[i] + 2.0 * wdc[i] + ddc[i];
    }
    vpms_m3_mul_v(ap, y, d);
    vpms_v3_add(parent->du_ecef, d, s.du_ecef);
    /* A_C = A E */
    vpms_m3_mul(ap, em, s.a_body_to_ecef);
    /* w_C = E^T w + v, w_C' = E^T w' - v x (E^T w) + v' */
    double etw[3], etdw[3], vx[3];
    vpms_m3_tmul_v(em, w, etw);
    vpms_m3_tmul_v(em, dw, etdw);
    vpms_v3_add(etw, v, s.omega_rel_body);
    vpms_v3_cross(v, etw, vx);
    for (int i = 0; i < 3; ++i) {
        s.domega_rel_body[i] = etdw[i] - vx[i] + dv[i];
    }
    const vpms_status_t st = vpms_traj_finish(&s);
    if (st != VPMS_OK) {
        return st;
    }
    *out = s;
    return VPMS_OK;
}

vpms_status_t vpms_traj_rel_eval(const vpms_traj_t *tr, double t, vpms_traj_rel_t *rel)
{
    if (tr == NULL || rel == NULL) {
        return VPMS_E_NULL;
    }
    if (!isfinite(t)) {
        return VPMS_E_NONFINITE;
    }
    double p[3], dp[3], ddp[3], e[3], de[3], dde[3], ex[3][3];
    sum_terms(tr->pos, tr->n_pos, t, p, dp, ddp);
    sum_terms(tr->rot, tr->n_rot, t, e, de, dde);
    vpms_v3_axpy(p, t, tr->vel_base, p);
    vpms_v3_add(dp, tr->vel_base, dp);
    if (!(vpms_v3_norm(e) < TRAJ_PI)) {
        return VPMS_E_RANGE;
    }
    vpms_m3_mul_v(tr->a_base, p, rel->c);
    vpms_v3_add(tr->r0_ecef, rel->c, rel->c);
    vpms_m3_mul_v(tr->a_base, dp, rel->dc);
    vpms_m3_mul_v(tr->a_base, ddp, rel->ddc);
    vpms_m3_exp(e, ex);
    vpms_m3_mul(tr->a_base, (const double (*)[3])ex, rel->e);
    rot_rate(e, de, dde, rel->v, rel->dv);
    vpms_v3_copy(e, rel->eps);
    return VPMS_OK;
}

vpms_status_t vpms_traj_eval_child(const vpms_traj_sample_t *parent, const vpms_traj_t *tr,
                                   double t, vpms_traj_sample_t *out)
{
    if (parent == NULL || tr == NULL || out == NULL) {
        return VPMS_E_NULL;
    }
    vpms_traj_rel_t rel;
    const vpms_status_t st = vpms_traj_rel_eval(tr, t, &rel);
    if (st != VPMS_OK) {
        return st;
    }
    return vpms_traj_compose(parent, &rel, t, out);
}

vpms_status_t vpms_traj_eval(const vpms_traj_t *tr, double t, vpms_traj_sample_t *out)
{
    if (tr == NULL || out == NULL) {
        return VPMS_E_NULL;
    }
    /* a parent at rest at the ECS origin with ECS axes */
    vpms_traj_sample_t o;
    memset(&o, 0, sizeof o);
    o.t = t;
    vpms_m3_identity(o.a_body_to_ecef);
    return vpms_traj_eval_child(&o, tr, t, out);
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
