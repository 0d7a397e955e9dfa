/* Modal wing model: exact discretisation of noise-driven damped modes (modes.h). */
#include "modes.h"

#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846

int sim_modes_discretise(double omega, double zeta, double q, double h,
                         double phi[4], double qd[3])
{
    if (!(omega > 0.0) || !(zeta > 0.0) || !(zeta < 1.0) || !(q >= 0.0) || !(h > 0.0)
        || !isfinite(omega) || !isfinite(q) || !isfinite(h)) {
        return -1;
    }
    const double sig = zeta * omega;
    const double wd = omega * sqrt(1.0 - zeta * zeta);
    const double e = exp(-sig * h), e2 = e * e;
    const double c = cos(wd * h), s = sin(wd * h);
    const double a = sig / wd;
    phi[0] = e * (c + a * s);
    phi[1] = e * s / wd;
    phi[2] = -e * omega * omega / wd * s;
    phi[3] = e * (c - a * s);
    /* Qd = Pinf - Phi Pinf Phi^T, Pinf = diag(p1, omega^2 p1), p1 = q/(4 zeta omega^3),
     * expanded with (omega/wd)^2 = 1 + a^2 so that only the intrinsic
     * cancellation of O(h) terms to an O(h^3) result is left (relative error
     * ~ eps / (omega h)^2):
     *   Qd11 = p1 [1 - e^2 (1 + 2 a s c + 2 a^2 s^2)]
     *   Qd22 = omega^2 p1 [1 - e^2 (1 - 2 a s c + 2 a^2 s^2)]
     *   Qd12 = q e^2 s^2 / (2 wd^2)                                        */
    const double p1 = q / (4.0 * zeta * omega * omega * omega);
    const double one_m_e2 = -expm1(-2.0 * sig * h);
    qd[0] = p1 * (one_m_e2 - 2.0 * e2 * a * s * (c + a * s));
    qd[1] = q * e2 * s * s / (2.0 * wd * wd);
    qd[2] = omega * omega * p1 * (one_m_e2 + 2.0 * e2 * a * s * (c - a * s));
    return 0;
}

static int mode_ok(const sim_mode_cfg_t *m)
{
    const double n2 = m->dir[0] * m->dir[0] + m->dir[1] * m->dir[1] + m->dir[2] * m->dir[2];
    return m->freq_hz > 0.0 && isfinite(m->freq_hz)
        && m->damping0 > 0.0 && m->damping0 < 1.0
        && m->damping1 > 0.0 && m->damping1 < 1.0
        && isfinite(m->ramp_t0_s) && isfinite(m->ramp_t1_s)
        && m->rms_m > 0.0 && isfinite(m->rms_m)
        && n2 > 0.0 && isfinite(n2);
}

int sim_modes_init(sim_modes_t *s, const sim_modes_cfg_t *cfg)
{
    if (s == NULL || cfg == NULL || cfg->n < 1u || cfg->n > SIM_MODES_MAX
        || !(cfg->rate_hz > 0.0) || !isfinite(cfg->rate_hz)) {
        return -1;
    }
    for (unsigned i = 0; i < cfg->n; ++i) {
        if (!mode_ok(&cfg->mode[i])) {
            return -1;
        }
    }
    memset(s, 0, sizeof *s);
    s->cfg = *cfg;
    rng_seed(&s->rng, cfg->seed);
    for (unsigned i = 0; i < cfg->n; ++i) {
        sim_mode_cfg_t *m = &s->cfg.mode[i];
        const double nrm = sqrt(m->dir[0] * m->dir[0] + m->dir[1] * m->dir[1]
                                + m->dir[2] * m->dir[2]);
        for (int a = 0; a < 3; ++a) {
            m->dir[a] /= nrm;
        }
        const double w = 2.0 * PI * m->freq_hz;
        s->q[i] = 4.0 * m->damping0 * w * w * w * m->rms_m * m->rms_m;
        s->zeta_cache[i] = -1.0;      /* no discretisation cached yet */
        if (!cfg->start_at_rest) {
            s->x[i] = m->rms_m * rng_normal(&s->rng);
            s->v[i] = w * m->rms_m * rng_normal(&s->rng);
        }
    }
    return 0;
}

double sim_modes_time(const sim_modes_t *s)
{
    return (double)s->k / s->cfg.rate_hz;
}

double sim_modes_damping(const sim_modes_t *s, unsigned i, double t)
{
    if (i >= s->cfg.n) {
        return NAN;
    }
    const sim_mode_cfg_t *m = &s->cfg.mode[i];
    if (!(m->ramp_t1_s > m->ramp_t0_s) || t <= m->ramp_t0_s) {
        return m->damping0;
    }
    if (t >= m->ramp_t1_s) {
        return m->damping1;
    }
    const double u = (t - m->ramp_t0_s) / (m->ramp_t1_s - m->ramp_t0_s);
    return m->damping0 + u * (m->damping1 - m->damping0);
}

double sim_modes_freq_hz(const sim_modes_t *s, unsigned i)
{
    return i < s->cfg.n ? s->cfg.mode[i].freq_hz : NAN;
}

double sim_modes_damped_freq_hz(const sim_modes_t *s, unsigned i, double t)
{
    const double z = sim_modes_damping(s, i, t);
    return sim_modes_freq_hz(s, i) * sqrt(1.0 - z * z);
}

double sim_modes_q(const sim_modes_t *s, unsigned i)
{
    return i < s->cfg.n ? s->q[i] : NAN;
}

void sim_modes_dir(const sim_modes_t *s, unsigned i, double dir[3])
{
    if (i < s->cfg.n) {
        for (int a = 0; a < 3; ++a) {
            dir[a] = s->cfg.mode[i].dir[a];
        }
    }
}

void sim_modes_step(sim_modes_t *s)
{
    const double h = 1.0 / s->cfg.rate_hz;
    const double tmid = ((double)s->k + 0.5) * h;
    for (unsigned i = 0; i < s->cfg.n; ++i) {
        const double z = sim_modes_damping(s, i, tmid);
        if (z != s->zeta_cache[i]) {
            double qd[3];
            (void)sim_modes_discretise(2.0 * PI * s->cfg.mode[i].freq_hz, z, s->q[i], h,
                                       s->phi[i], qd);
            const double l11 = sqrt(qd[0] > 0.0 ? qd[0] : 0.0);
            const double l21 = l11 > 0.0 ? qd[1] / l11 : 0.0;
            const double r = qd[2] - l21 * l21;
            s->chol[i][0] = l11;
            s->chol[i][1] = l21;
            s->chol[i][2] = sqrt(r > 0.0 ? r : 0.0);
            s->zeta_cache[i] = z;
        }
        s->zeta_step[i] = z;
        const double *p = s->phi[i];
        const double n1 = rng_normal(&s->rng), n2 = rng_normal(&s->rng);
        const double x = p[0] * s->x[i] + p[1] * s->v[i] + s->chol[i][0] * n1;
        const double v = p[2] * s->x[i] + p[3] * s->v[i]
                       + s->chol[i][1] * n1 + s->chol[i][2] * n2;
        s->x[i] = x;
        s->v[i] = v;
    }
    s->k++;
}

void sim_modes_output(const sim_modes_t *s, double disp[3], double vel[3], double acc[3])
{
    const double t = sim_modes_time(s);
    double d[3] = {0.0, 0.0, 0.0}, u[3] = {0.0, 0.0, 0.0}, a[3] = {0.0, 0.0, 0.0};
    for (unsigned i = 0; i < s->cfg.n; ++i) {
        const double w = 2.0 * PI * s->cfg.mode[i].freq_hz;
        const double z = sim_modes_damping(s, i, t);
        const double ai = -w * w * s->x[i] - 2.0 * z * w * s->v[i];
        for (int k = 0; k < 3; ++k) {
            d[k] += s->cfg.mode[i].dir[k] * s->x[i];
            u[k] += s->cfg.mode[i].dir[k] * s->v[i];
            a[k] += s->cfg.mode[i].dir[k] * ai;
        }
    }
    for (int k = 0; k < 3; ++k) {
        if (disp != NULL) {
            disp[k] = d[k];
        }
        if (vel != NULL) {
            vel[k] = u[k];
        }
        if (acc != NULL) {
            acc[k] = a[k];
        }
    }
}
