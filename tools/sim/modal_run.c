/* One modal-tracker run on the modal wing model (modal_run.h). */
#include "modal_run.h"

#include <math.h>
#include <string.h>

static int nearest(const vpms_modal_report_t *rep, double f_true)
{
    int best = -1;
    double bd = 0.05;
    for (int i = 0; i < VPMS_MODES; ++i) {
        const vpms_modal_mode_t *o = &rep->mode[i];
        if (!(o->flags & VPMS_MODAL_F_VALID)) {
            continue;
        }
        const double d = fabs(o->freq_hz - f_true) / f_true;
        if (d < bd) {
            bd = d;
            best = i;
        }
    }
    return best;
}

int modal_run(const modal_case_t *c, const vpms_modal_config_t *cfg, vpms_modal_t *work,
              modal_result_t *res)
{
    sim_modes_t s;
    if (sim_modes_init(&s, &c->sim) != 0 || vpms_modal_init(work, cfg) != VPMS_OK
        || cfg->rate_hz != c->sim.rate_hz) {
        return -1;
    }
    rng_t noise;
    rng_seed(&noise, c->sim.seed ^ 0x5eed5eedULL);
    memset(res, 0, sizeof *res);
    res->t_warn_watch = res->t_warn_other = -1.0;
    const long n = (long)(c->duration_s * c->sim.rate_hz + 0.5);
    const long poll = (long)(0.1 * c->sim.rate_hz + 0.5);
    const double fw = c->watch >= 0 ? c->sim.mode[c->watch].freq_hz : 0.0;
    const long csv_every = (long)(0.5 * c->sim.rate_hz + 0.5);
    if (c->csv != NULL) {
        fprintf(c->csv, "t_s,mode,freq_true_hz,damping_true,freq_hz,freq_sigma_hz,damping,"
                        "damping_sigma,trend_per_s,projected_damping,flags\n");
    }
    for (long k = 1; k <= n; ++k) {
        double d[3];
        sim_modes_step(&s);
        sim_modes_output(&s, d, NULL, NULL);
        if (c->noise_m > 0.0) {
            for (int a = 0; a < 3; ++a) {
                d[a] += c->noise_m * rng_normal(&noise);
            }
        }
        (void)vpms_modal_push(work, d);
        if (c->csv != NULL && k % csv_every == 0) {
            vpms_modal_report_t rep;
            (void)vpms_modal_get(work, &rep);
            const double t = sim_modes_time(&s);
            for (unsigned i = 0; i < c->sim.n; ++i) {
                const int j = nearest(&rep, c->sim.mode[i].freq_hz);
                const vpms_modal_mode_t *o = j >= 0 ? &rep.mode[j] : NULL;
                fprintf(c->csv, "%.3f,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u\n", t, i,
                        c->sim.mode[i].freq_hz, sim_modes_damping(&s, i, t),
                        o ? o->freq_hz : NAN, o ? o->freq_sigma_hz : NAN,
                        o ? o->damping : NAN, o ? o->damping_sigma : NAN,
                        o ? o->trend_per_s : NAN, o ? o->projected_damping : NAN,
                        o ? (unsigned)o->flags : 0u);
            }
        }
        if (k % poll == 0) {
            vpms_modal_report_t rep;
            (void)vpms_modal_get(work, &rep);
            if (!rep.warn) {
                continue;
            }
            const double t = sim_modes_time(&s);
            const int iw = c->watch >= 0 ? nearest(&rep, fw) : -1;
            for (int i = 0; i < VPMS_MODES; ++i) {
                const vpms_modal_mode_t *o = &rep.mode[i];
                if (!(o->flags & (VPMS_MODAL_F_WARN_LOW | VPMS_MODAL_F_WARN_TREND))) {
                    continue;
                }
                if (i == iw) {
                    if (res->t_warn_watch < 0.0) {
                        res->t_warn_watch = t;
                        res->zeta_at_warn = sim_modes_damping(&s, (unsigned)c->watch, t);
                    }
                } else if (res->t_warn_other < 0.0) {
                    res->t_warn_other = t;
                }
            }
        }
    }
    (void)vpms_modal_get(work, &res->rep);
    const double t_end = sim_modes_time(&s);
    for (unsigned i = 0; i < c->sim.n; ++i) {
        const int j = nearest(&res->rep, c->sim.mode[i].freq_hz);
        res->match[i] = j;
        if (j < 0) {
            continue;
        }
        const vpms_modal_mode_t *o = &res->rep.mode[j];
        const double ft = c->sim.mode[i].freq_hz, zt = sim_modes_damping(&s, i, t_end);
        double dt[3];
        sim_modes_dir(&s, i, dt);
        res->f_err_rel[i] = (o->freq_hz - ft) / ft;
        res->z_err[i] = o->damping - zt;
        res->f_norm[i] = (o->freq_hz - ft) / o->freq_sigma_hz;
        res->z_norm[i] = (o->damping - zt) / o->damping_sigma;
        res->dir_dot[i] = fabs(o->dir[0] * dt[0] + o->dir[1] * dt[1] + o->dir[2] * dt[2]);
    }
    for (int i = 0; i < VPMS_MODES; ++i) {
        if (res->rep.mode[i].flags & VPMS_MODAL_F_CLOSE) {
            res->n_close++;
        }
    }
    return 0;
}

void modal_accuracy_config(vpms_modal_config_t *cfg)
{
    (void)vpms_modal_default_config(cfg);
}

void modal_flutter_config(vpms_modal_config_t *cfg)
{
    (void)vpms_modal_default_config(cfg);
    cfg->memory_s = 30.0;
    cfg->diff_order = 0u;   /* displacement: over 6 x 20 runs earlier and fewer false warnings */
    cfg->trend_memory_s = 60.0;
    cfg->trend_min_s = 40.0;
    cfg->horizon_s = 30.0;
    cfg->k_sigma = 1.5;
    cfg->warn_damping = 0.01;
}

static sim_mode_cfg_t mode(double f, double z0, double z1, double t1, double rms,
                           double dx, double dy, double dz)
{
    sim_mode_cfg_t m;
    memset(&m, 0, sizeof m);
    m.freq_hz = f;
    m.damping0 = z0;
    m.damping1 = z1;
    m.ramp_t0_s = 0.0;
    m.ramp_t1_s = t1;
    m.rms_m = rms;
    m.dir[0] = dx;
    m.dir[1] = dy;
    m.dir[2] = dz;
    return m;
}

void modal_case_three(modal_case_t *c, uint64_t seed, double duration_s)
{
    memset(c, 0, sizeof *c);
    c->sim.n = 3;
    c->sim.rate_hz = 1000.0;
    c->sim.seed = seed;
    c->sim.mode[0] = mode(2.2, 0.015, 0.015, 0.0, 0.010, 0.0, 1.0, 0.2);  /* first bending */
    c->sim.mode[1] = mode(5.5, 0.03, 0.03, 0.0, 0.003, 0.3, 1.0, 0.0);    /* torsion */
    c->sim.mode[2] = mode(9.0, 0.02, 0.02, 0.0, 0.0015, 0.0, 0.3, 1.0);   /* second bending */
    c->duration_s = duration_s;
    c->watch = -1;
}

void modal_case_flutter(modal_case_t *c, uint64_t seed, double z0, double z1)
{
    memset(c, 0, sizeof *c);
    c->sim.n = 3;
    c->sim.rate_hz = 1000.0;
    c->sim.seed = seed;
    c->sim.mode[0] = mode(2.5, 0.02, 0.02, 0.0, 0.010, 0.0, 1.0, 0.2);
    c->sim.mode[1] = mode(8.0, z0, z1, 120.0, 0.003, 0.3, 1.0, 0.0);
    c->sim.mode[2] = mode(4.5, 0.03, 0.03, 0.0, 0.001, 0.0, 0.3, 1.0);
    c->duration_s = 120.0;
    c->watch = 1;
}

void modal_case_close(modal_case_t *c, uint64_t seed)
{
    memset(c, 0, sizeof *c);
    c->sim.n = 2;
    c->sim.rate_hz = 1000.0;
    c->sim.seed = seed;
    c->sim.mode[0] = mode(5.0, 0.01, 0.01, 0.0, 0.003, 0.3, 1.0, 0.0);
    c->sim.mode[1] = mode(5.25, 0.01, 0.01, 0.0, 0.003, 0.0, 0.3, 1.0);
    c->duration_s = 120.0;
    c->watch = -1;
}

int modal_close_apart(const modal_result_t *res)
{
    return res->match[0] >= 0 && res->match[1] >= 0 && res->match[0] != res->match[1]
        && fabs(res->f_err_rel[0]) < 0.01 && fabs(res->f_err_rel[1]) < 0.01;
}
