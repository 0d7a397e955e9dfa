/*
 * Correction. Closed loop (eq. 8.1, default): each accepted update K z is fed
 * back into the (epoch's) mechanisation and the sensor-error estimates, and the
 * filter's error state returns to zero; the 1 kHz context takes the corrected
 * state at the hand-off (sys_epoch_apply). Open loop (eq. 7.9): the estimate is kept and
 * applied to the uncorrected mechanisation's outputs, its navigation part
 * carried tick by tick between epochs.
 */
#include <string.h>

#include "sys.h"
#include "vpms/geodesy.h"

vpms_status_t sys_feedback(struct vpms_sys *s, int which, double dx[N_MAX])
{
    filt_t *f = &s->filt[which];
    sys_epoch_t *ep = &s->ep;
    /* U-D already holds the update; if the correction cannot be applied the
     * filter's "error is zero" premise is false: mark it failed (below). */
    vpms_status_t st = vpms_mech_correct(&ep->mech[which], &dx[VPMS_EM_THETA], &dx[VPMS_EM_DU],
                                         &dx[VPMS_EM_DR]);
    if (st == VPMS_OK) {
        st = vpms_em_apply_correction(&f->est, dx);
    }
    if (st != VPMS_OK) {
        f->bad = 1;
        return st;
    }
    vpms_v3_copy(&dx[VPMS_EM_DR], f->last_dr);
    double rot[3][3], a[3][3];
    vpms_m3_exp(&dx[VPMS_EM_THETA], rot);
    if (which == VPMS_IMU1) {
        /* IMU1's attitude at the NS sample is compared with the NS attitude at
         * the next epoch (attitude_update): it takes the correction too. */
        vpms_m3_mul(CM3(rot), CM3(ep->a_m1_at_ns), a);
        vpms_m3_copy(CM3(a), ep->a_m1_at_ns);
    }
    /* for the hand-off: A <- exp(K_theta2) exp(K_theta1) A, U and R sums */
    if (!ep->corrected[which]) {
        vpms_m3_identity(ep->rot[which]);
        vpms_v3_zero(ep->du[which]);
        vpms_v3_zero(ep->dr[which]);
        ep->corrected[which] = 1;
    }
    vpms_m3_mul(CM3(rot), CM3(ep->rot[which]), a);
    vpms_m3_copy(CM3(a), ep->rot[which]);
    vpms_v3_add(ep->du[which], &dx[VPMS_EM_DU], ep->du[which]);
    vpms_v3_add(ep->dr[which], &dx[VPMS_EM_DR], ep->dr[which]);
    return st;
}

/* The composed correction of one IMU applied to the live mechanisation, the
 * position part carried over the ticks since the epoch (dR grows by dU dt). */
static vpms_status_t apply_late(struct vpms_sys *s, int which, uint64_t k)
{
    const sys_epoch_t *ep = &s->ep;
    double theta[3], dr[3];
    vpms_m3_log(CM3(ep->rot[which]), theta);
    vpms_v3_axpy(ep->dr[which], (double)(k - ep->tick) * s->mech[which].dt_s, ep->du[which], dr);
    vpms_status_t st = vpms_mech_correct(&s->mech[which], theta, ep->du[which], dr);
    if (st == VPMS_OK && which == VPMS_IMU1) {
        double a[3][3];
        vpms_m3_mul(CM3(ep->rot[which]), CM3(s->a_m1_at_ns), a);
        vpms_m3_copy(CM3(a), s->a_m1_at_ns);
    }
    return st;
}

/* IMU1's recorded attitudes take its correction; the carried NS attitude
 * A_M1 D (ns.attitude_carry mode 3) is kept through it: D <- A_new^T (A_old D). */
static void imu1_corrected(struct vpms_sys *s, const double a_old[3][3])
{
    sys_m1_hist_rotate(s, CM3(s->ep.rot[VPMS_IMU1]));
    if (s->have_mount) {
        double p[3][3];
        vpms_m3_mul(a_old, CM3(s->d_mount), p);
        vpms_m3_tmul(CM3(s->mech[VPMS_IMU1].a_body_to_ecef), CM3(p), s->d_mount);
    }
}

void sys_epoch_apply(struct vpms_sys *s, uint64_t k, int exact, vpms_status_t *worst)
{
    sys_epoch_t *ep = &s->ep;
    if (ep->status != VPMS_OK) {
        *worst = ep->status;
    }
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        if (!sys_has_imu(s, i)) {
            continue;
        }
        double a_old[3][3];
        vpms_m3_copy(CM3(s->mech[i].a_body_to_ecef), a_old);
        if (exact) {
            s->mech[i] = ep->mech[i];
        } else if (ep->corrected[i]) {
            vpms_status_t st = apply_late(s, i, k);
            if (st != VPMS_OK) {
                s->filt[i].bad = 1; /* as a failed feedback: the filter stops */
                *worst = st;
            }
        }
        if (i == VPMS_IMU1 && ep->corrected[i]) {
            imu1_corrected(s, CM3(a_old));
        }
        s->est_rt[i] = s->filt[i].est;
        s->bad_rt[i] = s->filt[i].bad;
    }
    if (exact && s->cfg.use_imu1) {
        vpms_m3_copy(CM3(ep->a_m1_at_ns), s->a_m1_at_ns);
    }
    for (int j = 0; j < VPMS_N_SENSORS; ++j) {
        vpms_sensor_health_t *h = &s->health[j];
        const vpms_sensor_health_t *e = &ep->health[j];
        h->accepted += e->accepted;
        h->rejected_nonfinite += e->rejected_nonfinite;
        h->rejected_range += e->rejected_range;
        h->rejected_time += e->rejected_time;
        h->rejected_late += e->rejected_late;
        h->rejected_gate += e->rejected_gate;
        h->rejected_full += e->rejected_full;
        h->missing += e->missing;
    }
    if (ep->have_cov) {
        memcpy(s->dispvel_cov, ep->dispvel_cov, sizeof s->dispvel_cov);
        memcpy(s->acc_var, ep->acc_var, sizeof s->acc_var);
        memcpy(s->report, ep->report, sizeof s->report);
    }
    s->sched.epochs_applied++;
    ep->state = EPOCH_IDLE;
}

vpms_status_t sys_apply_update(struct vpms_sys *s, int which, double dx[N_MAX])
{
    if (s->cfg.correction == VPMS_CLOSED_LOOP) {
        return sys_feedback(s, which, dx);
    }
    memcpy(s->filt[which].dx, dx, sizeof(double) * N_MAX);
    return VPMS_OK;
}

void sys_open_loop_after_epoch(struct vpms_sys *s)
{
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        filt_t *f = &s->filt[i];
        memcpy(f->nav_dx, f->dx, sizeof f->nav_dx);
        if (vpms_em_estimates_init(&f->open_est, &f->model) == VPMS_OK) {
            (void)vpms_em_apply_correction(&f->open_est, f->dx);
        }
    }
}

/* Open loop: the estimated errors of the IMU's current sample, eq. 5.1's
 * sys + stoc + dK * raw for gyro and accelerometer (body axes). */
static void open_sensor_err(const struct vpms_sys *s, const vpms_mech_t *m, int which, double dw[3],
                            double dn[3])
{
    const filt_t *f = &s->filt[which];
    double wc[3], nc[3];
    if (vpms_em_correct_imu(&f->open_est, m->omega_body, m->n_body, wc, nc) != VPMS_OK) {
        vpms_v3_zero(dw);
        vpms_v3_zero(dn);
        return;
    }
    vpms_v3_sub(m->omega_body, wc, dw);
    vpms_v3_sub(m->n_body, nc, dn);
}

/*
 * Open loop: the navigation part of the estimate, carried from the last Kalman
 * epoch to the current tick by eq. 5.1 (Euler, one IMU tick): the
 * uncorrected mechanisation drifts by metres per second within minutes, and
 * an estimate held for a whole filter step would leave a 100 Hz sawtooth in
 * the corrected outputs.
 */
void sys_propagate_nav_dx(struct vpms_sys *s, int which)
{
    filt_t *f = &s->filt[which];
    const vpms_mech_t *m = &s->mech[which];
    const double T = m->dt_s;
    double *th = &f->nav_dx[VPMS_EM_THETA], *du = &f->nav_dx[VPMS_EM_DU], *dr = &f->nav_dx[VPMS_EM_DR];
    double u[3], dw[3], dn[3], adw[3], adn[3], f_e[3], c1[3], c2[3], c3[3], ir[3];
    vpms_geo_earth_rate_ecef(u);
    open_sensor_err(s, m, which, dw, dn);
    vpms_m3_mul_v(CM3(m->a_body_to_ecef), dw, adw);
    vpms_m3_mul_v(CM3(m->a_body_to_ecef), dn, adn);
    vpms_m3_mul_v(CM3(m->a_body_to_ecef), m->n_body, f_e);
    vpms_v3_cross(u, th, c1);   /* u x theta */
    vpms_v3_cross(u, du, c2);   /* u x dU */
    vpms_v3_cross(f_e, th, c3); /* [f x] theta */
    const double rn = vpms_v3_norm(m->r_ecef);
    const double w02 = VPMS_WGS84_GM / (rn * rn * rn);
    vpms_v3_scale(m->r_ecef, 1.0 / rn, ir);
    const double dr_r = vpms_v3_dot(dr, ir);
    for (int k = 0; k < 3; ++k) {
        const double grad = -w02 * (dr[k] - 3.0 * dr_r * ir[k]);
        dr[k] += T * du[k];
        du[k] += T * (-2.0 * c2[k] + adn[k] + c3[k] + grad);
        th[k] += T * (-c1[k] - adw[k]);
    }
}

void sys_nav_of(const struct vpms_sys *s, const vpms_mech_t *m, int which, nav_t *nv)
{
    vpms_m3_copy(CM3(m->a_body_to_ecef), nv->a);
    vpms_v3_copy(m->r_ecef, nv->r);
    vpms_v3_copy(m->u_ecef, nv->u);
    vpms_v3_copy(m->du_ecef, nv->du);
    if (s->cfg.correction != VPMS_OPEN_LOOP) {
        return;
    }
    const double *nav = s->filt[which].nav_dx;
    const double *th = &nav[VPMS_EM_THETA];
    double k[3][3], ea[3][3];
    vpms_m3_skew(th, k);
    vpms_m3_mul(CM3(k), CM3(m->a_body_to_ecef), ea);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            nv->a[i][j] += ea[i][j];            /* A-hat = (E + K_theta) A_C */
        }
        nv->r[i] -= nav[VPMS_EM_DR + i];
        nv->u[i] -= nav[VPMS_EM_DU + i];
    }
    /* dU-hat' = dU_C' - d(dU)/dt, the dU row of eq. 5.1 at the estimate
     * (accelerometer and gravity-gradient parts; the Coriolis and tilt terms). */
    double u_e[3], c[3], f_e[3], tf[3];
    vpms_geo_earth_rate_ecef(u_e);
    vpms_v3_cross(u_e, &nav[VPMS_EM_DU], c);
    vpms_m3_mul_v(CM3(m->a_body_to_ecef), m->n_body, f_e);
    vpms_v3_cross(th, f_e, tf);
    double dw[3], dn[3], adn[3];
    open_sensor_err(s, m, which, dw, dn);
    vpms_m3_mul_v(CM3(m->a_body_to_ecef), dn, adn);
    double rn = vpms_v3_norm(m->r_ecef);
    double w02 = VPMS_WGS84_GM / (rn * rn * rn);
    double ir[3], dr_dot = 0.0;
    vpms_v3_scale(m->r_ecef, 1.0 / rn, ir);
    dr_dot = vpms_v3_dot(&nav[VPMS_EM_DR], ir);
    for (int i = 0; i < 3; ++i) {
        double grad = -w02 * (nav[VPMS_EM_DR + i] - 3.0 * dr_dot * ir[i]);
        nv->du[i] += 2.0 * c[i] - adn[i] + tf[i] - grad;
    }
}
