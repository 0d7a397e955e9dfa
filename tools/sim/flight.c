/* In-flight aircraft trajectory (issue 12). Model: see flight.h. */
#include "sim/flight.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "vpms/geodesy.h"
#include "vpms/vmath.h"

#define FL_PI 3.14159265358979323846
#define FL_DEG (FL_PI / 180.0)
#define FL_G 9.80665
#define FL_KNOT_S 0.1

/* quintic smoothstep s(u) on [0, 1] (0 below, 1 above): value, S = int_0^u s,
 * s', s'' (derivatives with respect to u) */
static void smooth(double u, double *s, double *si, double *s1, double *s2)
{
    if (u <= 0.0) {
        *s = *si = *s1 = *s2 = 0.0;
    } else if (u >= 1.0) {
        *s = 1.0;
        *si = 0.5 + (u - 1.0);
        *s1 = *s2 = 0.0;
    } else {
        const double u2 = u * u, u3 = u2 * u;
        *s = u3 * (10.0 + u * (-15.0 + 6.0 * u));
        *si = u2 * u2 * (2.5 + u * (-3.0 + u));
        *s1 = 30.0 * u2 * (1.0 - u) * (1.0 - u);
        *s2 = 60.0 * u * (1.0 + u * (-3.0 + 2.0 * u));
    }
}

/* trapezoid profile over [t0, t0 + dur] with ramps r: integral, value, d/dt,
 * d2/dt2 */
static void trap(double t, double t0, double dur, double r, double x[4])
{
    double a, ai, a1, a2, b, bi, b1, b2;
    const double t1 = t0 + dur - r;
    smooth((t - t0) / r, &a, &ai, &a1, &a2);
    smooth((t - t1) / r, &b, &bi, &b1, &b2);
    x[0] = r * (ai - bi);
    x[1] = a - b;
    x[2] = (a1 - b1) / r;
    x[3] = (a2 - b2) / (r * r);
}

/* Profiles at t: psi, gamma, phi_turn, phi_roll each as (angle, rate, accel),
 * and gamma'' ' (for the load factor). */
typedef struct {
    double psi[3], gam[4], phit[3], phir[3];
} prof_t;

static void profiles(const sim_flight_t *f, double t, prof_t *p)
{
    memset(p, 0, sizeof *p);
    p->psi[0] = f->heading_deg * FL_DEG;
    for (unsigned k = 0; k < f->n_man; ++k) {
        const sim_manoeuvre_t *m = &f->man[k];
        double x[4];
        if (m->kind == SIM_MAN_TURN) {
            const double rate = FL_G * tan(m->value) / f->speed_mps;
            trap(t, m->t0_s, m->dur_s, m->ramp_s, x);
            for (int i = 0; i < 3; ++i) {
                p->psi[i] += rate * x[i];
                p->phit[i] += m->value * x[i + 1];
            }
        } else if (m->kind == SIM_MAN_PULLUP) {
            const double rate = (m->value - 1.0) * FL_G / f->speed_mps;
            const double d2 = 2.0 * m->dur_s - m->ramp_s;
            double y[4];
            trap(t, m->t0_s, m->dur_s, m->ramp_s, x);
            trap(t, m->t0_s + m->dur_s, d2, m->ramp_s, y);
            for (int i = 0; i < 4; ++i) {
                p->gam[i] += rate * (x[i] - 0.5 * y[i]);
            }
        } else if (m->kind == SIM_MAN_ROLL) {
            double s, si, s1, s2;
            smooth((t - m->t0_s) / m->dur_s, &s, &si, &s1, &s2);
            p->phir[0] += m->value * s;
            p->phir[1] += m->value * s1 / m->dur_s;
            p->phir[2] += m->value * s2 / (m->dur_s * m->dur_s);
        }
    }
}

void sim_flight_load(const sim_flight_t *f, double t, double *n1, double *dn1, double *ddn1)
{
    prof_t p;
    profiles(f, t, &p);
    const double k = f->speed_mps / FL_G;
    const double ph = p.phit[0], d1 = p.phit[1], d2 = p.phit[2];
    const double sc = 1.0 / cos(ph), ta = tan(ph);
    /* sec' = sec tan phi', sec'' = sec (tan^2 + sec^2) phi'^2 + sec tan phi'' */
    *n1 = k * p.gam[1] + sc - 1.0;
    *dn1 = k * p.gam[2] + sc * ta * d1;
    *ddn1 = k * p.gam[3] + sc * (ta * ta + sc * sc) * d1 * d1 + sc * ta * d2;
}

/* unit path direction in NED */
static void path_dir(const sim_flight_t *f, double t, double d[3])
{
    prof_t p;
    profiles(f, t, &p);
    const double cg = cos(p.gam[0]), sg = sin(p.gam[0]);
    d[0] = cg * cos(p.psi[0]);
    d[1] = cg * sin(p.psi[0]);
    d[2] = -sg;
}

/* int_a^b d dt, split at the break points, 8-point Gauss-Legendre per piece */
static void integrate(const sim_flight_state_t *st, double a, double b, double out[3])
{
    static const double x8[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                 0.9602898564975363};
    static const double w8[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                 0.1012285362903763};
    vpms_v3_zero(out);
    double lo = a;
    unsigned j = 0;
    while (lo < b) {
        double hi = b;
        for (; j < st->n_brk; ++j) {
            if (st->brk[j] > lo) {
                if (st->brk[j] < b) {
                    hi = st->brk[j];
                }
                break;
            }
        }
        const double c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
        for (int i = 0; i < 4; ++i) {
            double dp[3], dm[3];
            path_dir(st->f, c + h * x8[i], dp);
            path_dir(st->f, c - h * x8[i], dm);
            for (int k = 0; k < 3; ++k) {
                out[k] += h * w8[i] * (dp[k] + dm[k]);
            }
        }
        lo = hi;
    }
}

vpms_status_t sim_flight_init(sim_flight_state_t *st, const sim_flight_t *f)
{
    if (st == NULL || f == NULL) {
        return VPMS_E_NULL;
    }
    if (!(f->speed_mps > 0.0) || f->n_man > SIM_FLIGHT_MAX_MAN) {
        return VPMS_E_RANGE;
    }
    memset(st, 0, sizeof *st);
    st->f = f;
    unsigned n = 0;
    for (unsigned k = 0; k < f->n_man; ++k) {
        const sim_manoeuvre_t *m = &f->man[k];
        if (!(m->dur_s > 0.0) || !(m->t0_s >= 0.0) ||
            (m->kind != SIM_MAN_ROLL && !(m->ramp_s > 0.0 && 2.0 * m->ramp_s <= m->dur_s))) {
            return VPMS_E_RANGE;
        }
        if (m->kind == SIM_MAN_ROLL) {
            st->brk[n++] = m->t0_s;
            st->brk[n++] = m->t0_s + m->dur_s;
        } else {
            st->brk[n++] = m->t0_s;
            st->brk[n++] = m->t0_s + m->ramp_s;
            st->brk[n++] = m->t0_s + m->dur_s - m->ramp_s;
            st->brk[n++] = m->t0_s + m->dur_s;
            if (m->kind == SIM_MAN_PULLUP) { /* the push-over, from t0 + dur */
                st->brk[n++] = m->t0_s + m->dur_s + m->ramp_s;
                st->brk[n++] = m->t0_s + 3.0 * m->dur_s - 2.0 * m->ramp_s;
                st->brk[n++] = m->t0_s + 3.0 * m->dur_s - m->ramp_s;
            }
        }
    }
    /* insertion sort (at most 7 per manoeuvre) */
    for (unsigned i = 1; i < n; ++i) {
        const double x = st->brk[i];
        unsigned j = i;
        while (j > 0 && st->brk[j - 1u] > x) {
            st->brk[j] = st->brk[j - 1u];
            --j;
        }
        st->brk[j] = x;
    }
    st->n_brk = n;
    const double llh[3] = {f->lat_deg * FL_DEG, f->lon_deg * FL_DEG, f->h_m};
    vpms_status_t s = vpms_geo_to_ecef(llh, st->r0_ecef);
    if (s == VPMS_OK) {
        s = vpms_geo_ned_to_ecef(llh[0], llh[1], st->c_ne);
    }
    st->k_lo = 0;
    st->k_hi = 0;
    vpms_v3_zero(st->knot_ned[0]);
    return s;
}

/* single-axis rotation R_axis(a) (child -> parent) and the chain step:
 * A <- A R, w <- R^T w + e a', dw <- R^T dw - (e a') x (R^T w) + e a'' */
static void chain(double a_m[3][3], double w[3], double dw[3], int axis, const double ang[3])
{
    const double c = cos(ang[0]), s = sin(ang[0]);
    double r[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    r[i][i] = c;
    r[i][j] = -s;
    r[j][i] = s;
    r[j][j] = c;
    double tmp[3][3], rw[3], rdw[3], e[3] = {0, 0, 0}, x[3];
    vpms_m3_mul((const double (*)[3])a_m, (const double (*)[3])r, tmp);
    vpms_m3_copy((const double (*)[3])tmp, a_m);
    vpms_m3_tmul_v((const double (*)[3])r, w, rw);
    vpms_m3_tmul_v((const double (*)[3])r, dw, rdw);
    e[axis] = ang[1];
    vpms_v3_cross(e, rw, x);
    for (int k = 0; k < 3; ++k) {
        w[k] = rw[k] + e[k];
        dw[k] = rdw[k] - x[k];
    }
    dw[axis] += ang[2];
}

vpms_status_t sim_flight_eval(sim_flight_state_t *st, double t, vpms_traj_sample_t *out)
{
    if (st == NULL || out == NULL || st->f == NULL) {
        return VPMS_E_NULL;
    }
    if (!(t >= 0.0) || !isfinite(t)) {
        return VPMS_E_RANGE;
    }
    const sim_flight_t *f = st->f;
    const long k = (long)floor(t / FL_KNOT_S);
    if (k < st->k_lo) {
        st->k_lo = st->k_hi = 0; /* older than the ring: again from 0 */
        vpms_v3_zero(st->knot_ned[0]);
    }
    while (st->k_hi < k) {
        double d[3];
        const long n = st->k_hi + 1;
        integrate(st, (double)st->k_hi * FL_KNOT_S, (double)n * FL_KNOT_S, d);
        vpms_v3_add(st->knot_ned[st->k_hi % SIM_FLIGHT_RING], d, st->knot_ned[n % SIM_FLIGHT_RING]);
        st->k_hi = n;
        if (st->k_hi - st->k_lo >= SIM_FLIGHT_RING) {
            st->k_lo = st->k_hi - SIM_FLIGHT_RING + 1;
        }
    }
    double pint[3], pn[3], d[3];
    integrate(st, (double)k * FL_KNOT_S, t, pint);
    vpms_v3_add(st->knot_ned[k % SIM_FLIGHT_RING], pint, pn);

    prof_t p;
    profiles(f, t, &p);
    const double v = f->speed_mps;
    const double cg = cos(p.gam[0]), sg = sin(p.gam[0]), cp = cos(p.psi[0]), sp = sin(p.psi[0]);
    d[0] = cg * cp;
    d[1] = cg * sp;
    d[2] = -sg;
    const double dd[3] = {-sg * p.gam[1] * cp - cg * sp * p.psi[1],
                          -sg * p.gam[1] * sp + cg * cp * p.psi[1], -cg * p.gam[1]};
    vpms_traj_sample_t s;
    memset(&s, 0, sizeof s);
    s.t = t;
    double x[3];
    vpms_v3_scale(pn, v, x);
    vpms_m3_mul_v((const double (*)[3])st->c_ne, x, s.r_ecef);
    vpms_v3_add(st->r0_ecef, s.r_ecef, s.r_ecef);
    vpms_v3_scale(d, v, x);
    vpms_m3_mul_v((const double (*)[3])st->c_ne, x, s.u_ecef);
    vpms_v3_scale(dd, v, x);
    vpms_m3_mul_v((const double (*)[3])st->c_ne, x, s.du_ecef);
    /* attitude chain: NED, R3(psi), R2(gamma), R1(phi), then aero -> ACS */
    double a_m[3][3], w[3] = {0, 0, 0}, dw[3] = {0, 0, 0};
    vpms_m3_copy((const double (*)[3])st->c_ne, a_m);
    const double phi[3] = {p.phit[0] + p.phir[0], p.phit[1] + p.phir[1], p.phit[2] + p.phir[2]};
    chain(a_m, w, dw, 2, p.psi);
    chain(a_m, w, dw, 1, p.gam);
    chain(a_m, w, dw, 0, phi);
    /* ACS (X fwd, Y up, Z right) -> aero (x = X, y = Z, z = -Y) */
    const double p_acs[3][3] = {{1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}, {0.0, -1.0, 0.0}};
    vpms_m3_mul((const double (*)[3])a_m, p_acs, s.a_body_to_ecef);
    vpms_m3_tmul_v(p_acs, w, s.omega_rel_body);
    vpms_m3_tmul_v(p_acs, dw, s.domega_rel_body);
    const vpms_status_t r = vpms_traj_finish(&s);
    if (r != VPMS_OK) {
        return r;
    }
    *out = s;
    return VPMS_OK;
}
