/*
 * The Kalman epoch (every filter_divisor ticks): the time update of both
 * filters over the interval just mechanised (prediction: Phi, Gamma, Q1 from
 * the interval's mean linearisation point, Thornton), then the aiding of this
 * epoch (aid_ns.c, aid_ds.c) through gated scalar updates (Bierman), then the
 * covariance check.
 */
#include <string.h>

#include "sys.h"

/* Open loop: dx <- Phi dx (structured). */
static void propagate_dx(filt_t *f)
{
    const vpms_em_disc_t *d = &f->disc;
    double a_new[VPMS_EM_NA];
    const size_t nm = (size_t)d->nm, nb = (size_t)d->nb;
    const double *mc = &f->dx[VPMS_EM_NA + nm - VPMS_EM_NMC];
    const double *bc = &f->dx[VPMS_EM_NA + nm + nb - VPMS_EM_NBC];
    for (int i = 0; i < VPMS_EM_NA; ++i) {
        double sum = 0.0;
        for (int j = 0; j < VPMS_EM_NA; ++j) {
            sum += d->phi_aa[i][j] * f->dx[j];
        }
        for (int j = 0; j < VPMS_EM_NMC; ++j) {
            sum += d->phi_am[i][j] * mc[j];
        }
        for (int j = 0; j < VPMS_EM_NBC; ++j) {
            sum += d->phi_ab[i][j] * bc[j];
        }
        a_new[i] = sum;
    }
    for (size_t k = 0; k < nm; ++k) {
        f->dx[VPMS_EM_NA + k] *= d->markov_phi[k];
    }
    memcpy(f->dx, a_new, sizeof a_new);
}

static vpms_status_t time_update(struct vpms_sys *s, filt_t *f)
{
    vpms_em_lin_t lin;
    vpms_ud_model_t um;
    double q1_coast[VPMS_EM_QW];
    vpms_status_t st = vpms_em_accum_mean(&f->acc, &lin);
    if (st == VPMS_OK) {
        st = vpms_em_discretize(&f->model, &lin, sys_filter_step_s(s), (int)s->cfg.phi_order, &f->disc);
    }
    if (st == VPMS_OK) {
        st = vpms_em_ud_model(&f->disc, &um);
    }
    if (st == VPMS_OK) { /* a coasted interval: its variance (sys_integrity.c) */
        sys_coast_inflate(s, (int)(f - s->filt), &f->disc, &um, q1_coast);
    }
    if (st == VPMS_OK) {
        st = vpms_ud_time_update(&f->ud, &um, s->work, WORK_LEN);
    }
    vpms_em_accum_reset(&f->acc);
    if (st != VPMS_OK) {
        return st;
    }
    if (s->cfg.correction == VPMS_OPEN_LOOP) {
        propagate_dx(f);
    } else {
        (void)vpms_em_propagate_estimates(&f->est, sys_filter_step_s(s));
    }
    return VPMS_OK;
}

/*
 * Decorrelate z into scalars, update one by one (innovation z_i - h_i dx), gate
 * each scalar on its NIS. A failed gate restores U-D and rejects the whole vector.
 */
vpms_status_t sys_measure(struct vpms_sys *s, filt_t *f, double z[3], double h[3][N_MAX],
                          double l1[3][3], double dx[N_MAX], int *gated)
{
    const size_t n = f->n;
    double hc[3 * N_MAX], r[3], k[N_MAX], dx_try[N_MAX];
    double rc[9];
    for (int i = 0; i < 3; ++i) {
        memcpy(&hc[(size_t)i * n], h[i], n * sizeof(double));
        for (int j = 0; j < 3; ++j) {
            rc[i * 3 + j] = l1[i][j];
        }
    }
    vpms_status_t st = vpms_ud_decorrelate(3, n, rc, hc, z, r);
    if (st != VPMS_OK) {
        return st;
    }
    memcpy(s->ud_snapshot, f->ud_store, VPMS_UD_PACKED_LEN(n) * sizeof(double));
    memcpy(dx_try, dx, n * sizeof(double));
    *gated = 0;
    for (int i = 0; i < 3; ++i) {
        const double *hi = &hc[(size_t)i * n];
        double innov = z[i];
        for (size_t j = 0; j < n; ++j) {
            innov -= hi[j] * dx_try[j];
        }
        vpms_ud_scalar_t res;
        st = vpms_ud_update_scalar(&f->ud, hi, r[i], innov, k, &res, s->work, WORK_LEN);
        if (st != VPMS_OK || res.nis > s->cfg.gate_nis) {
            memcpy(f->ud_store, s->ud_snapshot, VPMS_UD_PACKED_LEN(n) * sizeof(double));
            *gated = (st == VPMS_OK);
            return st;
        }
        f->innov[i] = innov; /* whitened: metres when L1 is isotropic */
        f->nis[i] = res.nis;
        for (size_t j = 0; j < n; ++j) {
            dx_try[j] += k[j] * innov;
        }
    }
    memcpy(dx, dx_try, n * sizeof(double));
    return VPMS_OK;
}

void sys_dx_prior(const struct vpms_sys *s, const filt_t *f, double dx[N_MAX])
{
    if (s->cfg.correction == VPMS_CLOSED_LOOP) {
        memset(dx, 0, sizeof(double) * N_MAX);
    } else {
        memcpy(dx, f->dx, sizeof(double) * N_MAX);
    }
}

/* Time update of each working filter (none at tick 0: the filters start there). */
static void epoch_time_update(struct vpms_sys *s, vpms_status_t *worst)
{
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        if (!sys_has_imu(s, i)) {
            continue;
        }
        filt_t *f = &s->filt[i];
        if (f->bad) {
            continue;
        }
        vpms_status_t st = time_update(s, f);
        if (st != VPMS_OK) {
            /* no valid Phi for this step: the covariance no longer describes the
             * error; stop this filter (reported every tick) rather than update
             * on a stale prior */
            f->bad = 1;
            *worst = st;
        }
    }
}

/* The aiding of this epoch: every measurement needs the NS (the DS vector is
 * in NS axes and starts at the NS-referenced IMU1 lever arm). */
static void epoch_aiding(struct vpms_sys *s, int64_t t_us, vpms_status_t *worst)
{
    if (!sys_ns_usable(s, t_us)) {
        s->health[VPMS_SENSOR_NS].missing++;
        if (s->have_ds) {
            s->health[VPMS_SENSOR_DS].rejected_gate++; /* nothing to compare it with */
        }
        return;
    }
    double r_n[3], a_ns[3][3], r_k1c[3];
    sys_ns_at(s, t_us, r_n, a_ns);
    sys_aid_ns_attitude(s, worst);
    sys_aid_ns_position(s, r_n, CM3(a_ns), r_k1c, worst);
    sys_aid_ds(s, r_n, CM3(a_ns), r_k1c, worst);
}

void sys_filter_epoch(struct vpms_sys *s, int64_t t_us, int time_update_due, vpms_status_t *worst)
{
    if (time_update_due) {
        epoch_time_update(s, worst);
    }
    sys_ds_for_epoch(s, t_us);
    epoch_aiding(s, t_us, worst);
    sys_integrity_epoch(s, t_us, worst); /* NS steps, lock-out recovery */
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        size_t bad_index = 0;
        if (sys_has_imu(s, i) && !s->filt[i].bad && vpms_ud_check(&s->filt[i].ud, &bad_index) != VPMS_OK) {
            s->filt[i].bad = 1;
        }
    }
}
