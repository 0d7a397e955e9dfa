/*
 * NS aiding (on the epoch's copies, sys.h sys_epoch_t): the NS held between its
 * samples and extrapolated by its own time stamp; IMU1's attitude measured by the NS attitude (beyond the paper, see
 * vpms_ns_spec_t) and IMU1's position by the NS position and the stored lever
 * arm R_K1 (the paper's z for IMU1, section 8).
 */
#include <string.h>

#include "sys.h"

int sys_ns_usable(const struct vpms_sys *s, const vpms_ns_sample_t *ns, int have, int64_t t_us)
{
    return have && (double)(t_us - ns->t_us) * 1e-6 <= s->cfg.ns.max_age_s;
}

/* Position with the NS velocity (issue 4), attitude with the NS's own mean rate
 * over its last interval: mode 0 of sys_ns_carried below (the base without
 * IMU1, which has no IMU1 to carry it). */
void sys_ns_at(const vpms_ns_sample_t *ns, const double rate_ecef[3], int64_t t_us, double r_n[3],
               double a_ns[3][3])
{
    double dt = (double)(t_us - ns->t_us) * 1e-6;
    double phi[3], rot[3][3];
    vpms_v3_axpy(ns->r_ecef_m, dt, ns->u_ecef_mps, r_n);
    vpms_v3_scale(rate_ecef, dt, phi);
    vpms_m3_exp(phi, rot);
    vpms_m3_mul(CM3(rot), CM3(ns->a_ns_to_ecef), a_ns);
}

/* Position with the NS velocity (issue 4). Attitude (ns.attitude_carry):
 * mode 0, the NS's own mean rate over its last interval, A0 = exp(K_w dt)
 * A_NS(t_s) (exact for a still fuselage; the flex between the NS and IMU1
 * stays out of the NS axes); mode 1, IMU1's attitude increment since the NS
 * stamp, A1 = A_M1(t) A_M1(t_s)^T A_NS(t_s) (exact where IMU1 is rigid with
 * the NS: a fuselage rotating above the NS attitude rate's Nyquist, issue
 * 12); mode 2, exp(w log(A1 A0^T)) A0 with the measured weight w. */
void sys_ns_carried(const struct vpms_sys *s, int64_t t_us, double r_n[3], double a_ns[3][3])
{
    double dt = (double)(t_us - s->ns.t_us) * 1e-6;
    double phi[3], rot[3][3], a0[3][3], a1[3][3], d[3][3];
    vpms_v3_axpy(s->ns.r_ecef_m, dt, s->ns.u_ecef_mps, r_n);
    const int mode = s->cfg.use_imu1 ? s->cfg.ns.attitude_carry : 0;
    if (mode == 3 && s->have_mount) {
        vpms_m3_mul(CM3(s->mech[VPMS_IMU1].a_body_to_ecef), CM3(s->d_mount), a_ns);
        return;
    }
    const double w = (mode == 1 || mode == 3) ? 1.0 : ((mode == 2) ? s->carry_w : 0.0);
    vpms_v3_scale(s->ns_rate_ecef, dt, phi);
    vpms_m3_exp(phi, rot);
    vpms_m3_mul(CM3(rot), CM3(s->ns.a_ns_to_ecef), a0);
    if (!(w > 0.0)) {
        vpms_m3_copy(CM3(a0), a_ns);
        return;
    }
    vpms_m3_mult(CM3(s->mech[VPMS_IMU1].a_body_to_ecef), CM3(s->a_m1_at_ns), rot);
    vpms_m3_mul(CM3(rot), CM3(s->ns.a_ns_to_ecef), a1);
    if (w >= 1.0) {
        vpms_m3_copy(CM3(a1), a_ns);
        return;
    }
    vpms_m3_mult(CM3(a1), CM3(a0), d);
    vpms_m3_log(CM3(d), phi);
    vpms_v3_scale(phi, w, phi);
    vpms_m3_exp(phi, rot);
    vpms_m3_mul(CM3(rot), CM3(a0), a_ns);
}

/* The attitude the measurement Jacobians take (sys_aid_ds): the carried
 * attitude through an alpha-beta tracker on SO(3) (natural frequency
 * JAC_FN_HZ, damping 0.7: a constant rate is followed without lag; rotation
 * above ~0.4 Hz, the fuselage's vibration and IMU1's flex, is rolled off in
 * first order, to ~5 % at 9 Hz). The DS
 * bias is observable only through the rotation of H's columns; with H
 * rotating by the carried attitude, whose error c also puts c x L into z,
 * the filter reads its own carry error as the rotation signature of a DS
 * bias along the lever L (errors in variables: a seed-independent drift,
 * quadratic in c). The slow part of the rotation keeps its information. */
#define JAC_FN_HZ 0.3
void sys_jac_track(struct vpms_sys *s, const double a_ns[3][3], double dt_s, double a_jac[3][3])
{
    double phi[3], rot[3][3], m[3][3];
    if (!s->have_jac || !(dt_s > 0.0)) {
        vpms_m3_copy(a_ns, s->a_jac);
        vpms_v3_zero(s->w_jac);
        s->have_jac = 1;
        vpms_m3_copy(CM3(s->a_jac), a_jac);
        return;
    }
    vpms_v3_scale(s->w_jac, dt_s, phi);
    vpms_m3_exp(phi, rot);
    vpms_m3_mul(CM3(rot), CM3(s->a_jac), m);
    /* residual r: a_ns = exp(K_r) m */
    vpms_m3_mult(a_ns, CM3(m), rot);
    vpms_m3_log(CM3(rot), phi);
    const double wn = 2.0 * 3.14159265358979323846 * JAC_FN_HZ;
    double alpha = 2.0 * 0.7 * wn * dt_s;
    alpha = (alpha > 1.0) ? 1.0 : alpha;
    const double beta = wn * wn * dt_s; /* per second of the residual angle */
    vpms_v3_axpy(s->w_jac, beta, phi, s->w_jac);
    vpms_v3_scale(phi, alpha, phi);
    vpms_m3_exp(phi, rot);
    vpms_m3_mul(CM3(rot), CM3(m), s->a_jac);
    vpms_m3_copy(CM3(s->a_jac), a_jac);
}

void sys_lever_noise(const struct vpms_sys *s, const double rho_ecef[3], double l1[3][3])
{
    double v = s->cfg.ns.att_lever_sigma_rad * s->cfg.ns.att_lever_sigma_rad;
    if (s->cfg.use_imu1 && s->cfg.ns.attitude_carry == 2) {
        v += s->ep.carry_var;
    }
    if (!(v > 0.0)) {
        return;
    }
    const double r2 = vpms_v3_dot(rho_ecef, rho_ecef);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            l1[i][j] += v * ((i == j ? r2 : 0.0) - rho_ecef[i] * rho_ecef[j]);
        }
    }
}

/*
 * IMU1 attitude measured by the NS: with A_M1 = (E - K_theta) A_true and the
 * NS attitude standing for A_true, M = A_M1 A_NS^T = E - K_theta, so
 * theta = vee of -(M - M^T)/2; H = E on theta, L1 = sigma^2 E. Both attitudes
 * are taken at the NS sample's tick.
 */
static vpms_status_t attitude_update(struct vpms_sys *s, filt_t *f)
{
    double m[3][3], z[3], l1[3][3];
    double (*h)[N_MAX] = s->scr.meas.h, *dx = s->scr.meas.dx; /* off the stack */
    int gated = 0;
    vpms_m3_mult(CM3(s->ep.a_m1_at_ns), CM3(s->ep.ns.a_ns_to_ecef), m);
    z[0] = 0.5 * (m[1][2] - m[2][1]);
    z[1] = 0.5 * (m[2][0] - m[0][2]);
    z[2] = 0.5 * (m[0][1] - m[1][0]);
    memset(h, 0, sizeof s->scr.meas.h);
    memset(l1, 0, sizeof l1);
    const double var = s->cfg.ns.attitude_sigma_rad * s->cfg.ns.attitude_sigma_rad;
    for (int i = 0; i < 3; ++i) {
        h[i][VPMS_EM_THETA + i] = 1.0;
        l1[i][i] = var;
    }
    sys_dx_prior(s, f, dx);
    vpms_status_t st = sys_measure(s, f, z, h, l1, dx, &gated);
    if (st != VPMS_OK) {
        return st;
    }
    if (gated) {
        s->ep.health[VPMS_SENSOR_NS].rejected_gate++;
        return VPMS_OK;
    }
    return sys_apply_update(s, VPMS_IMU1, dx);
}

void sys_aid_ns_attitude(struct vpms_sys *s, vpms_status_t *worst)
{
    if (s->cfg.use_imu1 && !s->filt[VPMS_IMU1].bad && s->ep.ns_fresh && s->cfg.ns.attitude_sigma_rad > 0.0) {
        vpms_status_t st = attitude_update(s, &s->filt[VPMS_IMU1]);
        if (st != VPMS_OK) {
            *worst = st;
        }
    }
    s->ep.ns_fresh = 0;
}

/* IMU1: z = R_M1 - (R_N + A_NS (R_K1 - dR_IS)); H from ep.a_ns_jac (see sys_aid_ds) */
void sys_aid_ns_position(struct vpms_sys *s, const double r_n[3], const double a_ns[3][3],
                         double r_k1c[3], vpms_status_t *worst)
{
    vpms_v3_copy(s->cfg.r_k1_ns_m, r_k1c);
    if (!s->cfg.use_imu1 || s->filt[VPMS_IMU1].bad) {
        return;
    }
    filt_t *f = &s->filt[VPMS_IMU1];
    double z[3], l1[3][3], r1[3];
    double (*h)[N_MAX] = s->scr.meas.h, *dx = s->scr.meas.dx; /* off the stack */
    int gated = 0;
    vpms_v3_copy(s->ep.mech[VPMS_IMU1].r_ecef, r1);
    vpms_status_t st = vpms_em_innovation_imu1(&f->est, r1, r_n, a_ns, s->cfg.r_k1_ns_m, z);
    if (st == VPMS_OK) {
        st = vpms_em_measurement(&f->model, CM3(s->ep.a_ns_jac), NULL, h, l1);
    }
    double z_raw[3];
    if (st == VPMS_OK) {
        double rho[3];
        vpms_m3_mul_v(a_ns, s->cfg.r_k1_ns_m, rho);
        sys_lever_noise(s, rho, l1);
        sys_dx_prior(s, f, dx);
        sys_prior_innovation(f, z, CH3(h), dx, z_raw); /* before sys_measure whitens z */
        st = sys_measure(s, f, z, h, l1, dx, &gated);
    }
    if (st == VPMS_OK) {
        sys_guard_note(s, VPMS_IMU1, gated, z_raw);
    }
    if (st == VPMS_OK && gated) {
        s->ep.health[VPMS_SENSOR_NS].rejected_gate++;
    } else if (st == VPMS_OK) {
        st = sys_apply_update(s, VPMS_IMU1, dx);
    }
    if (st != VPMS_OK) {
        *worst = st;
    }
    (void)vpms_em_correct_lever(&f->est, s->cfg.r_k1_ns_m, r_k1c);
    if (s->cfg.correction == VPMS_OPEN_LOOP) {
        for (int k = 0; k < 3; ++k) {
            r_k1c[k] = s->cfg.r_k1_ns_m[k] - f->dx[VPMS_EM1_IS + k];
        }
    }
}
