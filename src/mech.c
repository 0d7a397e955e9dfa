/* Earth-fixed strapdown mechanisation of eq. 4.1. Algorithm: see mech.h. */
#include <math.h>
#include <stddef.h>

#include "vpms/geodesy.h"
#include "vpms/mech.h"
#include "vpms/vmath.h"

#define MECH_MAGIC 0x4D454348u /* "MECH" */

vpms_status_t vpms_mech_config_default(vpms_mech_config_t *cfg)
{
    if (cfg == NULL) {
        return VPMS_E_NULL;
    }
    cfg->rate_hz = (double)VPMS_DEFAULT_IMU_RATE_HZ;
    cfg->omega_max_rad_s = 35.0;
    cfg->accel_max_m_s2 = 160.0;
    return VPMS_OK;
}

static vpms_status_t check_config(const vpms_mech_config_t *cfg)
{
    /* written as !(in range) so NaN fails too */
    if (!(cfg->rate_hz >= VPMS_MECH_RATE_MIN_HZ && cfg->rate_hz <= VPMS_MECH_RATE_MAX_HZ)) {
        return VPMS_E_CONFIG;
    }
    if (!(cfg->omega_max_rad_s > 0.0 && cfg->omega_max_rad_s <= VPMS_MECH_OMEGA_LIMIT_RAD_S)) {
        return VPMS_E_CONFIG;
    }
    if (!(cfg->accel_max_m_s2 > 0.0 && cfg->accel_max_m_s2 <= VPMS_MECH_ACCEL_LIMIT_M_S2)) {
        return VPMS_E_CONFIG;
    }
    return VPMS_OK;
}

/* Common tail of both inits: q is a unit paper-convention quaternion and all
 * arguments are valid; g is gravity at r. */
static void init_state(vpms_mech_t *m, const vpms_mech_config_t *cfg, const double r[3],
                       const double u[3], const double q[4], const double g[3])
{
    m->cfg = *cfg;
    m->dt_s = 1.0 / cfg->rate_hz;
    for (int i = 0; i < 4; ++i) {
        m->q_inertial[i] = q[i];
    }
    vpms_q_to_m3(m->q_inertial, m->a_body_to_ecef); /* t = 0: inertial = ECS */
    vpms_v3_copy(r, m->r_ecef);
    vpms_v3_copy(u, m->u_ecef);
    for (int i = 0; i < 4; ++i) {
        m->q_lo[i] = 0.0;
    }
    vpms_v3_zero(m->r_lo);
    vpms_v3_zero(m->du_ecef);
    vpms_v3_copy(g, m->g_ecef);
    vpms_v3_zero(m->omega_body);
    vpms_v3_zero(m->n_body);
    vpms_v3_zero(m->omega_prev);
    vpms_v3_zero(m->f_ecef);
    vpms_v3_zero(m->f_prev_ecef);
    const double T = m->dt_s;
    m->k_t12 = T / 12.0;
    m->k_tt12 = T * T / 12.0;
    m->k_tt60 = T * T / 60.0;
    const double wt = VPMS_EARTH_RATE_RAD_S * T;
    m->k_cor = 1.0 / (1.0 + wt * wt);
    m->r3_cs[0] = 1.0; /* u0 t = 0 */
    m->r3_cs[1] = 0.0;
    m->r3_tick = 0;
    m->tick = 0;
    m->n_samples = 0;
    m->magic = MECH_MAGIC;
}

static vpms_status_t check_init_args(const vpms_mech_t *m, const vpms_mech_config_t *cfg,
                                     const double r[3], const double u[3], double g[3])
{
    if (m == NULL || cfg == NULL || r == NULL || u == NULL) {
        return VPMS_E_NULL;
    }
    if (check_config(cfg) != VPMS_OK) {
        return VPMS_E_CONFIG;
    }
    if (!vpms_v3_isfinite(r) || !vpms_v3_isfinite(u)) {
        return VPMS_E_NONFINITE;
    }
    return (vpms_geo_gravity_ecef(r, g) == VPMS_OK) ? VPMS_OK : VPMS_E_RANGE;
}

vpms_status_t vpms_mech_init(vpms_mech_t *m, const vpms_mech_config_t *cfg,
                             const double r_ecef[3], const double u_ecef[3],
                             const double a_body_to_ecef[3][3])
{
    double g[3], q[4];
    if (a_body_to_ecef == NULL) {
        return VPMS_E_NULL;
    }
    const vpms_status_t st = check_init_args(m, cfg, r_ecef, u_ecef, g);
    if (st != VPMS_OK) {
        return st;
    }
    if (!vpms_m3_isfinite(a_body_to_ecef)) {
        return VPMS_E_NONFINITE;
    }
    if (!(vpms_m3_orth_error(a_body_to_ecef) <= VPMS_MECH_INIT_ORTH_TOL)
        || !(vpms_m3_det(a_body_to_ecef) > 0.0)) {
        return VPMS_E_RANGE;
    }
    vpms_q_from_m3(a_body_to_ecef, q);
    init_state(m, cfg, r_ecef, u_ecef, q, g);
    return VPMS_OK;
}

vpms_status_t vpms_mech_init_q(vpms_mech_t *m, const vpms_mech_config_t *cfg,
                               const double r_ecef[3], const double u_ecef[3],
                               const double q_inertial[4])
{
    double g[3], q[4];
    if (q_inertial == NULL) {
        return VPMS_E_NULL;
    }
    const vpms_status_t st = check_init_args(m, cfg, r_ecef, u_ecef, g);
    if (st != VPMS_OK) {
        return st;
    }
    for (int i = 0; i < 4; ++i) {
        if (!isfinite(q_inertial[i])) {
            return VPMS_E_NONFINITE;
        }
    }
    if (!(fabs(vpms_q_norm(q_inertial) - 1.0) <= VPMS_MECH_INIT_ORTH_TOL)) {
        return VPMS_E_RANGE;
    }
    (void)vpms_q_normalize(q_inertial, q);
    init_state(m, cfg, r_ecef, u_ecef, q, g);
    return VPMS_OK;
}

/* Earth-rotation angle: exact cos/sin (libm) every this many ticks, a rotation
 * of that base by a short series in between. */
#define MECH_R3_RESYNC 1024u

/* Compensated accumulation hi + lo += d (Fast2Sum; |hi| >= |d + lo|). */
static void comp_add(double *hi, double *lo, double d)
{
    const double y = d + *lo;
    const double t = *hi + y;
    *lo = y - (t - *hi);
    *hi = t;
}

/* Lambda (hi, lo) turned by phi: Lambda + (exp(phi)* - 1) o Lambda, then
 * normalised, both as compensated increments (mech.h, 4). */
static void attitude_update(const double q[4], const double q_lo[4], const double phi[3],
                            double q1[4], double q1_lo[4])
{
    const double th2 = vpms_v3_dot(phi, phi);
    double cm1, s; /* cos(th/2) - 1, sin(th/2)/th */
    /* (A Taylor series to th^8 below 0.1 rad, without sqrt and sin, broke the
     * host/target bit identity of the split-scheduling firmware, where this
     * runs in the SysTick interrupt: kept out until that is understood.) */
    const double th = sqrt(th2);
    if (th < 1e-5) {
        cm1 = -th2 / 8.0 + th2 * th2 / 384.0;
        s = 0.5 - th2 / 48.0;
    } else {
        const double sq = sin(0.25 * th);
        cm1 = -2.0 * sq * sq;
        s = sin(0.5 * th) / th;
    }
    const double d[4] = { cm1, -s * phi[0], -s * phi[1], -s * phi[2] };
    double inc[4];
    vpms_q_mul(d, q, inc);
    for (int i = 0; i < 4; ++i) {
        q1[i] = q[i];
        q1_lo[i] = q_lo[i];
        comp_add(&q1[i], &q1_lo[i], inc[i]);
    }
    /* |q|^2 - 1 of hi + lo, to first order in lo */
    double n2m1 = -1.0, hl = 0.0;
    for (int i = 0; i < 4; ++i) {
        n2m1 += q1[i] * q1[i];
        hl += q1[i] * q1_lo[i];
    }
    const double eps = 0.5 * (n2m1 + 2.0 * hl);
    for (int i = 0; i < 4; ++i) {
        comp_add(&q1[i], &q1_lo[i], -eps * q1[i]);
    }
}

/* x solving (E + K_w) x = y, w = T u: x = (y - w x y + (w.y) w) s, s = 1 / (1 + |w|^2). */
static void solve_e_plus_skew(const double w[3], const double y[3], double s, double x[3])
{
    double c[3];
    vpms_v3_cross(w, y, c);
    const double wy = vpms_v3_dot(w, y);
    for (int i = 0; i < 3; ++i) {
        x[i] = (y[i] - c[i] + wy * w[i]) * s;
    }
}

/* U' = f + g - 2 u x U */
static void rel_accel(const double f[3], const double g[3], const double u[3], double du[3])
{
    const double ue[3] = { 0.0, 0.0, VPMS_EARTH_RATE_RAD_S };
    double c[3];
    vpms_v3_cross(ue, u, c);
    for (int i = 0; i < 3; ++i) {
        du[i] = f[i] + g[i] - 2.0 * c[i];
    }
}

static vpms_status_t check_sample(const vpms_mech_t *m, const double w[3], const double n[3])
{
    if (m == NULL || w == NULL || n == NULL) {
        return VPMS_E_NULL;
    }
    if (m->magic != MECH_MAGIC) {
        return VPMS_E_STATE;
    }
    if (!vpms_v3_isfinite(w) || !vpms_v3_isfinite(n)) {
        return VPMS_E_NONFINITE;
    }
    for (int i = 0; i < 3; ++i) {
        if (fabs(w[i]) > m->cfg.omega_max_rad_s || fabs(n[i]) > m->cfg.accel_max_m_s2) {
            return VPMS_E_RANGE;
        }
    }
    if (m->n_samples > 0 && m->tick == UINT64_MAX) {
        return VPMS_E_STATE;
    }
    return VPMS_OK;
}

/* Rotation vector phi over [t_k, t_{k+1}] from the rate model (mech.h, 1). */
static void rotation_vector(const vpms_mech_t *m, const double w1[3], double phi[3])
{
    const double T = m->dt_s;
    const double *w0 = m->omega_body; /* omega_k */
    double cone[3];
    if (m->n_samples < 2) {
        /* linear model through omega_k, omega_{k+1} */
        vpms_v3_cross(w0, w1, cone);
        for (int i = 0; i < 3; ++i) {
            phi[i] = 0.5 * T * (w0[i] + w1[i]) + m->k_tt12 * cone[i];
        }
        return;
    }
    const double *wm = m->omega_prev; /* omega_{k-1} */
    double b[3], c[3], bc[3], t1[3], t2[3];
    for (int i = 0; i < 3; ++i) {
        b[i] = 0.5 * (w1[i] - wm[i]);               /* b T   */
        c[i] = 0.5 * (w1[i] - 2.0 * w0[i] + wm[i]); /* c T^2 */
        bc[i] = b[i] + c[i];
    }
    vpms_v3_cross(w0, bc, t1);
    vpms_v3_cross(b, c, t2);
    for (int i = 0; i < 3; ++i) {
        const double integ = m->k_t12 * (8.0 * w0[i] + 5.0 * w1[i] - wm[i]);
        phi[i] = integ + (m->k_tt12 * t1[i] + m->k_tt60 * t2[i]);
    }
}

vpms_status_t vpms_mech_step(vpms_mech_t *m, const double omega_body[3], const double n_body[3])
{
    const vpms_status_t st = check_sample(m, omega_body, n_body);
    if (st != VPMS_OK) {
        return st;
    }
    const double T = m->dt_s;

    if (m->n_samples == 0) {
        /* sample at t_0: prime the history only */
        double f0[3], du0[3];
        vpms_m3_mul_v((const double (*)[3])m->a_body_to_ecef, n_body, f0);
        rel_accel(f0, m->g_ecef, m->u_ecef, du0);
        if (!vpms_v3_isfinite(f0) || !vpms_v3_isfinite(du0)) {
            return VPMS_E_NONFINITE;
        }
        vpms_v3_copy(f0, m->f_ecef);
        vpms_v3_copy(f0, m->f_prev_ecef);
        vpms_v3_copy(du0, m->du_ecef);
        vpms_v3_copy(omega_body, m->omega_body);
        vpms_v3_copy(omega_body, m->omega_prev);
        vpms_v3_copy(n_body, m->n_body);
        m->n_samples = 1;
        return VPMS_OK;
    }

    /* 1. attitude */
    double phi[3], q1[4], q1_lo[4], c1[3][3], a1[3][3];
    rotation_vector(m, omega_body, phi);
    attitude_update(m->q_inertial, m->q_lo, phi, q1, q1_lo);
    const uint64_t tick1 = m->tick + 1u;
    double ce, se; /* cos, sin of u0 t1 */
    uint64_t r3_base = m->r3_tick;
    if (tick1 > r3_base && tick1 - r3_base < MECH_R3_RESYNC) {
        /* rotate the base angle's exact cos, sin by x = u0 (j T), j < 1024:
         * x < 1.5e-3 rad (rate >= 50 Hz), series exact to rounding (first
         * terms left out x^6 / 720, x^7 / 5040), no drift between bases */
        const double x = VPMS_EARTH_RATE_RAD_S * ((double)(tick1 - r3_base) * T);
        const double x2 = x * x;
        const double cx = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0));
        const double sx = x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0)));
        ce = m->r3_cs[0] * cx - m->r3_cs[1] * sx;
        se = m->r3_cs[1] * cx + m->r3_cs[0] * sx;
    } else {
        const double ang = VPMS_EARTH_RATE_RAD_S * ((double)tick1 * T);
        ce = cos(ang);
        se = sin(ang);
        r3_base = tick1;
    }
    vpms_q_to_m3(q1, c1);
    /* A = R3 C with R3 = [[c, s, 0], [-s, c, 0], [0, 0, 1]] */
    for (int j = 0; j < 3; ++j) {
        a1[0][j] = ce * c1[0][j] + se * c1[1][j];
        a1[1][j] = ce * c1[1][j] - se * c1[0][j];
        a1[2][j] = c1[2][j];
    }

    /* 2. specific force, ECS, quadrature of the tick values */
    double f1[3], qf[3];
    vpms_m3_mul_v((const double (*)[3])a1, n_body, f1);
    for (int i = 0; i < 3; ++i) {
        if (m->n_samples < 2) {
            qf[i] = 0.5 * T * (m->f_ecef[i] + f1[i]);
        } else {
            qf[i] = m->k_t12 * (8.0 * m->f_ecef[i] + 5.0 * f1[i] - m->f_prev_ecef[i]);
        }
    }

    /* 3. gravity at the predicted position, velocity (implicit Coriolis),
     *    relative acceleration, position (Hermite) */
    double rp[3], g1[3], rhs[3], w[3], cu[3], u1[3], du1[3], r1[3], r1_lo[3];
    for (int i = 0; i < 3; ++i) {
        rp[i] = m->r_ecef[i] + T * m->u_ecef[i] + 0.5 * T * T * m->du_ecef[i];
    }
    if (vpms_geo_gravity_ecef(rp, g1) != VPMS_OK) {
        return VPMS_E_RANGE;
    }
    vpms_v3_zero(w);
    w[2] = T * VPMS_EARTH_RATE_RAD_S;
    vpms_v3_cross(w, m->u_ecef, cu);
    for (int i = 0; i < 3; ++i) {
        rhs[i] = m->u_ecef[i] + qf[i] + 0.5 * T * (m->g_ecef[i] + g1[i]) - cu[i];
    }
    solve_e_plus_skew(w, rhs, m->k_cor, u1);
    rel_accel(f1, g1, u1, du1);
    for (int i = 0; i < 3; ++i) {
        r1[i] = m->r_ecef[i];
        r1_lo[i] = m->r_lo[i];
        comp_add(&r1[i], &r1_lo[i], 0.5 * T * (m->u_ecef[i] + u1[i])
                                    + m->k_tt12 * (m->du_ecef[i] - du1[i]));
    }
    if (!vpms_v3_isfinite(r1) || !vpms_v3_isfinite(u1) || !vpms_v3_isfinite(du1)
        || !vpms_m3_isfinite((const double (*)[3])a1)) {
        return VPMS_E_NONFINITE;
    }

    /* commit */
    for (int i = 0; i < 4; ++i) {
        m->q_inertial[i] = q1[i];
        m->q_lo[i] = q1_lo[i];
    }
    vpms_v3_copy(r1_lo, m->r_lo);
    vpms_m3_copy((const double (*)[3])a1, m->a_body_to_ecef);
    vpms_v3_copy(m->f_ecef, m->f_prev_ecef);
    vpms_v3_copy(f1, m->f_ecef);
    vpms_v3_copy(m->omega_body, m->omega_prev);
    vpms_v3_copy(omega_body, m->omega_body);
    vpms_v3_copy(n_body, m->n_body);
    vpms_v3_copy(r1, m->r_ecef);
    vpms_v3_copy(u1, m->u_ecef);
    vpms_v3_copy(du1, m->du_ecef);
    vpms_v3_copy(g1, m->g_ecef);
    if (r3_base == tick1) {
        m->r3_cs[0] = ce;
        m->r3_cs[1] = se;
        m->r3_tick = tick1;
    }
    m->tick = tick1;
    if (m->n_samples < 3u) {
        m->n_samples++;
    }
    return VPMS_OK;
}

vpms_status_t vpms_mech_correct(vpms_mech_t *m, const double theta_ecef[3],
                                const double du_ecef[3], const double dr_ecef[3])
{
    if (m == NULL || theta_ecef == NULL || du_ecef == NULL || dr_ecef == NULL) {
        return VPMS_E_NULL;
    }
    if (m->magic != MECH_MAGIC) {
        return VPMS_E_STATE;
    }
    if (!vpms_v3_isfinite(theta_ecef) || !vpms_v3_isfinite(du_ecef) || !vpms_v3_isfinite(dr_ecef)) {
        return VPMS_E_NONFINITE;
    }
    if (!(vpms_v3_norm(theta_ecef) <= VPMS_MECH_MAX_CORR_RAD)) {
        return VPMS_E_RANGE;
    }
    double r1[3], r1_lo[3], u1[3], g1[3];
    for (int i = 0; i < 3; ++i) {
        r1[i] = m->r_ecef[i];
        r1_lo[i] = m->r_lo[i];
        comp_add(&r1[i], &r1_lo[i], -dr_ecef[i]);
    }
    vpms_v3_sub(m->u_ecef, du_ecef, u1);
    if (vpms_geo_gravity_ecef(r1, g1) != VPMS_OK) {
        return VPMS_E_RANGE;
    }

    /* A-hat = exp(K_theta) R3 C = R3 exp(K_thI) C, thI = R3^T theta; in the
     * paper convention C = M(Lambda*), so Lambda-hat = Lambda o exp(thI)*. */
    const double t = (double)m->tick * m->dt_s;
    double r3[3][3], th_i[3], dq[4], q1[4], c1[3][3], a1[3][3], rot[3][3];
    double f1[3], fp1[3], du1[3];
    vpms_m3_r3(VPMS_EARTH_RATE_RAD_S * t, r3);
    vpms_m3_tmul_v((const double (*)[3])r3, theta_ecef, th_i);
    vpms_q_exp(th_i, dq);
    vpms_q_conj(dq, dq);
    vpms_q_mul(m->q_inertial, dq, q1);
    (void)vpms_q_normalize(q1, q1);
    vpms_q_to_m3(q1, c1);
    vpms_m3_mul((const double (*)[3])r3, (const double (*)[3])c1, a1);
    /* the specific-force history rotates with the attitude */
    vpms_m3_exp(theta_ecef, rot);
    vpms_m3_mul_v((const double (*)[3])rot, m->f_ecef, f1);
    vpms_m3_mul_v((const double (*)[3])rot, m->f_prev_ecef, fp1);
    rel_accel(f1, g1, u1, du1);
    if (!vpms_v3_isfinite(du1)) {
        return VPMS_E_NONFINITE;
    }

    for (int i = 0; i < 4; ++i) {
        m->q_inertial[i] = q1[i];
        m->q_lo[i] = 0.0; /* a deliberate jump: restart the compensation */
    }
    vpms_v3_copy(r1_lo, m->r_lo);
    vpms_m3_copy((const double (*)[3])a1, m->a_body_to_ecef);
    vpms_v3_copy(f1, m->f_ecef);
    vpms_v3_copy(fp1, m->f_prev_ecef);
    vpms_v3_copy(r1, m->r_ecef);
    vpms_v3_copy(u1, m->u_ecef);
    vpms_v3_copy(g1, m->g_ecef);
    if (m->n_samples > 0) {
        vpms_v3_copy(du1, m->du_ecef);
    }
    return VPMS_OK;
}

double vpms_mech_time_s(const vpms_mech_t *m)
{
    if (m == NULL) {
        return 0.0;
    }
    return (double)m->tick * m->dt_s;
}
