/*
 * The Kalman epoch (every filter_divisor ticks): the time update of both
 * filters over the interval just mechanised (prediction: Phi, Gamma, Q1 from
 * the interval's mean linearisation point, Thornton), then the aiding of this
 * epoch (aid_ns.c, aid_ds.c) through gated scalar updates (Bierman), then the
 * covariance check and the outputs' covariance.
 *
 * The 1 kHz context captures the epoch's inputs (sys_epoch_capture); the
 * epoch then runs on those copies (sys_epoch_run), in the same tick
 * (vpms_step) or in a lower-priority task (vpms_epoch), and its corrections
 * are handed back (sys_correct.c, sys_epoch_apply).
 */
#include <math.h>
#include <string.h>

#include "sys.h"

/* Open loop: dx <- Phi dx (structured, Phi of the time update d). */
static void propagate_dx(filt_t *f, const vpms_em_disc_t *d)
{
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

/* A time update spanning skipped epochs (split mode, a late filter task) is
 * made of at most this many equal sub-steps, each at most 4 filter periods
 * long where the count allows (the series of eq. 7.4 is for |F T| << 1). */
#define TU_MAX_SUBSTEPS 8u

static vpms_status_t time_update(struct vpms_sys *s, int which)
{
    filt_t *f = &s->filt[which];
    const sys_epoch_t *ep = &s->ep;
    vpms_ud_model_t um;
    double q1_coast[VPMS_EM_QW];
    uint64_t n_sub64 = (ep->periods + 3u) / 4u;
    uint32_t n_sub = n_sub64 > TU_MAX_SUBSTEPS ? TU_MAX_SUBSTEPS : (uint32_t)n_sub64;
    n_sub = n_sub < 1u ? 1u : n_sub;
    const double dt = ep->dt_s / (double)n_sub;
    vpms_status_t st = ep->lin_st[which];
    if (st == VPMS_OK) {
        st = vpms_em_discretize_ws(&f->model, &ep->lin[which], dt, (int)s->cfg.phi_order, &s->disc,
                                   &s->scr.disc);
    }
    if (st == VPMS_OK) {
        st = vpms_em_ud_model(&s->disc, &um);
    }
    if (st == VPMS_OK) { /* a coasted interval: its variance (sys_integrity.c) */
        sys_coast_inflate(s, which, &s->disc, &um, q1_coast);
    }
    for (uint32_t j = 0; j < n_sub && st == VPMS_OK; ++j) {
        st = vpms_ud_time_update(&f->ud, &um, s->work, WORK_LEN);
        if (st != VPMS_OK) {
            break;
        }
        if (s->cfg.correction == VPMS_OPEN_LOOP) {
            propagate_dx(f, &s->disc);
        } else {
            (void)vpms_em_propagate_estimates(&f->est, dt);
        }
    }
    return st;
}

/*
 * Decorrelate z into scalars, gate each scalar on its NIS as it will be in
 * sequence (vpms_ud_seq_innov: a failed gate rejects the whole vector, U-D
 * untouched), then update one by one (innovation z_i - h_i dx). Working
 * arrays in s->scr.meas.
 */
vpms_status_t sys_measure(struct vpms_sys *s, filt_t *f, double z[3], double h[3][N_MAX],
                          double l1[3][3], double dx[N_MAX], int *gated)
{
    const size_t n = f->n;
    double *hc = s->scr.meas.hc, *k = s->scr.meas.k, *dx_try = s->scr.meas.dx_try;
    double r[3], rc[9], nu[3], e[3], nis[3];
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
    *gated = 0;
    for (int i = 0; i < 3; ++i) {
        const double *hi = &hc[(size_t)i * n];
        double innov = z[i];
        for (size_t j = 0; j < n; ++j) {
            innov -= hi[j] * dx[j];
        }
        if (!isfinite(innov) || !(r[i] > 0.0)) {
            return isfinite(innov) ? VPMS_E_RANGE : VPMS_E_NONFINITE; /* as the update would */
        }
        nu[i] = innov;
    }
    /* The gate of every scalar before any is applied: a gated vector never
     * touches U-D (no restore copy of it). S = H P H^T + R >= R, so the
     * scalars' NIS in sequence sum to nu^T S^-1 nu <= sum nu_i^2 / r_i: when
     * that bound is within the gate (a margin far above rounding) no scalar
     * can fail, the usual case; else their NIS from the prior. */
    const double gate = s->cfg.gate_nis;
    const double bound = nu[0] * nu[0] / r[0] + nu[1] * nu[1] / r[1] + nu[2] * nu[2] / r[2];
    int bad = 3;
    if (!(bound <= gate * (1.0 - 1e-9))) {
        double alpha[3];
        st = vpms_ud_seq_innov(&f->ud, 3, hc, r, nu, e, alpha, &s->scr.meas.hz[0][0],
                               sizeof s->scr.meas.hz / sizeof(double));
        if (st != VPMS_OK) {
            return st;
        }
        for (int i = 0; i < 3 && bad == 3; ++i) {
            nis[i] = e[i] * e[i] / alpha[i];
            bad = (nis[i] <= gate) ? 3 : i;
        }
    }
    if (bad < 3) {
        for (int i = 0; i < bad; ++i) { /* the scalars before it, as if applied */
            f->innov[i] = e[i];
            f->nis[i] = nis[i];
        }
        *gated = 1;
        return VPMS_OK;
    }
    memcpy(dx_try, dx, n * sizeof(double));
    for (int i = 0; i < 3; ++i) {
        const double *hi = &hc[(size_t)i * n];
        double innov = nu[0];
        if (i > 0) {
            innov = z[i];
            for (size_t j = 0; j < n; ++j) {
                innov -= hi[j] * dx_try[j];
            }
        }
        vpms_ud_scalar_t res;
        st = vpms_ud_update_scalar(&f->ud, hi, r[i], innov, k, &res, s->work, WORK_LEN);
        if (st != VPMS_OK) {
            /* only a later scalar's innovation can fail here (the inputs were
             * checked): U-D holds the earlier scalars, so stop this filter */
            if (i > 0) {
                f->bad = 1;
            }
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

void sys_epoch_capture(struct vpms_sys *s, uint64_t k, int64_t t_us)
{
    sys_epoch_t *ep = &s->ep;
    ep->t_us = t_us;
    ep->tick = k;
    /* the interval since the last capture (longer if epochs were skipped) */
    ep->dt_s = (double)(k - s->last_capture_tick) / (double)s->cfg.imu_rate_hz;
    ep->periods = (k - s->last_capture_tick) / s->cfg.filter_divisor;
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        /* none at tick 0: the filters start there */
        ep->tu_due[i] = k > 0u && sys_has_imu(s, i) && !s->bad_rt[i];
        if (ep->tu_due[i]) {
            ep->lin_st[i] = vpms_em_accum_mean(&s->filt[i].acc, &ep->lin[i]);
            vpms_em_accum_reset(&s->filt[i].acc);
        }
        ep->mech[i] = s->mech[i];
        ep->corrected[i] = 0;
        /* the coast variance booked since the last capture (sys_integrity.c) */
        memcpy(ep->q_add[i], s->ig[i].q_add, sizeof ep->q_add[i]);
        memset(s->ig[i].q_add, 0, sizeof s->ig[i].q_add);
    }
    ep->ns = s->ns;
    vpms_v3_copy(s->ns_rate_ecef, ep->ns_rate_ecef);
    vpms_m3_copy(CM3(s->a_m1_at_ns), ep->a_m1_at_ns);
    ep->have_ns = s->have_ns;
    ep->ns_fresh = s->ns_fresh;
    ep->ns_ok = sys_ns_usable(s, &s->ns, s->have_ns, t_us);
    if (ep->ns_ok) {
        s->ns_fresh = 0; /* the epoch takes this NS sample's attitude */
        sys_ns_carried(s, t_us, ep->r_n, ep->a_ns);
        sys_jac_track(s, CM3(ep->a_ns), ep->dt_s, ep->a_ns_jac);
        ep->carry_var = s->carry_var;
    }
    sys_ds_for_epoch(s, t_us);
    ep->shift_us = s->pending_shift_us; /* clock steps since the last capture */
    s->pending_shift_us = 0;
    ep->status = VPMS_OK;
    memset(ep->health, 0, sizeof ep->health);
    ep->have_cov = 0;
    s->last_capture_tick = k;
    ep->state = EPOCH_PENDING;
}

/* Time update of each working filter. */
static void epoch_time_update(struct vpms_sys *s)
{
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        if (!s->ep.tu_due[i] || s->filt[i].bad) {
            continue;
        }
        vpms_status_t st = time_update(s, i);
        if (st != VPMS_OK) {
            /* no valid Phi for this step: the covariance no longer describes the
             * error; stop this filter (reported every tick) rather than update
             * on a stale prior */
            s->filt[i].bad = 1;
            s->ep.status = st;
        }
    }
}

/* The aiding of this epoch: every measurement needs the NS (the DS vector is
 * in NS axes and starts at the NS-referenced IMU1 lever arm). */
static void epoch_aiding(struct vpms_sys *s)
{
    sys_epoch_t *ep = &s->ep;
    if (!ep->ns_ok) {
        ep->health[VPMS_SENSOR_NS].missing++;
        if (ep->have_ds) {
            ep->health[VPMS_SENSOR_DS].rejected_gate++; /* nothing to compare it with */
        }
        return;
    }
    double r_k1c[3];
    sys_aid_ns_attitude(s, &ep->status);
    sys_aid_ns_position(s, ep->r_n, CM3(ep->a_ns), r_k1c, &ep->status);
    sys_aid_ds(s, ep->r_n, CM3(ep->a_ns), r_k1c, &ep->status);
}

void sys_epoch_run(struct vpms_sys *s)
{
    sys_integrity_shift(s, s->ep.shift_us);
    epoch_time_update(s);
    epoch_aiding(s);
    sys_integrity_epoch(s, s->ep.t_us, &s->ep.status); /* NS steps, lock-out recovery */
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        size_t bad_index = 0;
        if (sys_has_imu(s, i) && !s->filt[i].bad && vpms_ud_check(&s->filt[i].ud, &bad_index) != VPMS_OK) {
            s->filt[i].bad = 1;
        }
    }
    if (s->cfg.correction == VPMS_OPEN_LOOP) {
        sys_open_loop_after_epoch(s);
    }
    sys_epoch_outputs(s);
    s->ep.state = EPOCH_DONE;
}
