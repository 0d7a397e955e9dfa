/*
 * Fault handling and integrity (issue 10).
 *
 * Coasting. A tick without a valid IMU sample (missing, non-finite, stuck,
 * mis-stamped) is mechanised first with the last sample extrapolated along its
 * last first difference, then, from the tick at which that could be wrong by
 * as much as the mean, with the running mean of the IMU's recent samples. The
 * extrapolation is what a short gap needs: after 10 ms of the wing tip's
 * 4-7 Hz vibration it is wrong by ~1e-4 rad where the mean is wrong by the
 * vibration rate times the gap (~6e-3 rad), which the DS then has to re-teach
 * the weakly observable attitude for ~10 s (measured: tools/faults, paper
 * preset). On a vibrating wing the mean is what the vibration is zero-mean
 * about, so a long coast's error is the integral of the vibration about its
 * mean (bounded by the vibration's own amplitude), where holding the last
 * sample integrates one phase of it for the whole gap (0.29 rad after 0.5 s).
 * What the choice can be wrong by, after a coast of t = c T (tick c), per axis:
 *   extrapolated: V_x(c) = d2 T^2 ((c^3/6 + c^2/4)^2 + c^4/12 + c^2/6)
 * d2 the running mean square of the second difference of the samples (the
 * rate's curvature over a tick, T^2 x'', plus 6 sample noise variances): the
 * Taylor remainder x'' t^3/6 and the lag of the backward difference
 * x'' T t^2/4 (x'' at its RMS, as var is below), the difference's noise
 * (sqrt(2) sigma_n t^2 / 2T) and the held sample's (sigma_n t),
 * sigma_n^2 <= d2/6. The Taylor form holds while the gap is short against the
 * vibration's period: the mean takes over once 4 V_x (x'' at twice its RMS,
 * above a sinusoid's peak) reaches V_m (7.3 Hz: after ~37 ms);
 *   mean:  V_m(t) = min(var t^2, 4 dev_var) + (var / N) t^2
 * var is the running variance of the samples about the mean (the coherent
 * worst case, a rate keeping its sign), capped by 4x the running variance of
 * their leaky integral about it (the vibration's own angle or velocity: a
 * sinusoid's amplitude is sqrt(2) sigma), plus the error of the mean itself (N
 * samples in its window) integrated; after the switch at tick c_s,
 * V(c) = (sqrt(V_x(c_s - 1)) + sqrt(V_m(c)))^2 (the two parts' sigmas add).
 * Each coasted tick adds V(c) - V(c-1) to the attitude (gyro) or velocity
 * (accelerometer) variance through the white-noise Q1 of the next time update
 * (the filter's Phi carries it into position). Measured on the paper preset
 * (test_faults): the coherent term alone over a 5 s gap left the attitude so
 * uncertain that the re-convergence shifted the along-wing output by 3-5 mm
 * for 30 s.
 *
 * Lock-out. A filter whose position aiding is gated epoch after epoch has
 * lost its measurements: if both filters' innovations agree (the NS moved),
 * both mechanisations follow the NS (one reset, the relative outputs keep
 * their value); otherwise, after recovery_gate_s, the filter is reset from
 * NS + DS (PX4 EKF2's position reset after a fusion timeout): position to the
 * measurement, velocity to the base's, IMU1's attitude to the NS's, and its
 * navigation covariance block to the initial one.
 *
 * Integrity. Each tick's outputs carry VPMS_INV_* flags; valid only without
 * any, and only settle_s after the last one ended. An error nothing announces
 * (a wrong but plausible IMU sample) shows first in the innovations: an epoch
 * whose position update has a scalar NIS above suspect_nis (3 sigma) is
 * flagged SUSPECT (a 5-sigma output error makes the innovation NIS ~13).
 */
#include <math.h>
#include <string.h>

#include "sys.h"

/* samples before the running mean stands in for a missing one */
#define COAST_MIN_N 10u
/* gated position updates in a row before VPMS_INV_GATED and a recovery */
#define GATED_RUN_FLAG 10u

void sys_coast_observe(struct vpms_sys *s, int which, const double w[3], const double f[3])
{
    imu_guard_t *g = &s->ig[which];
    g->coast_ticks = 0;
    if (g->n < UINT32_MAX) {
        g->n++;
    }
    /* exponential window of coast_mean_tau_s; a plain mean until it is full */
    const double a_min = 1.0 / (s->cfg.integrity.coast_mean_tau_s * (double)s->cfg.imu_rate_hz);
    double a = 1.0 / (double)g->n;
    a = (a < a_min) ? a_min : a;
    const double t = 1.0 / (double)s->cfg.imu_rate_hz;
    g->on_mean = 0;
    for (int k = 0; k < 6; ++k) {
        const double x = (k < 3) ? w[k] : f[k - 3];
        const double d = x - g->mean[k];
        g->mean[k] += a * d;
        g->var[k] = (1.0 - a) * (g->var[k] + a * d * d);
        g->dev[k] = g->dev[k] * (1.0 - a_min) + (x - g->mean[k]) * t;
        g->dev_var[k] = (1.0 - a) * g->dev_var[k] + a * g->dev[k] * g->dev[k];
        const double d1 = x - g->prev[k];
        if (g->n > 2u) {
            const double d2 = d1 - g->d1[k];
            g->d2_var[k] = (1.0 - a) * g->d2_var[k] + a * d2 * d2;
        }
        g->d1[k] = (g->n > 1u) ? d1 : 0.0;
        g->prev[k] = x;
    }
}

/* V(t) of the file comment, for axis k after a coast of c ticks. */
static double coast_var(const struct vpms_sys *s, const imu_guard_t *g, int k, double c)
{
    const double t = c / (double)s->cfg.imu_rate_hz;
    const double n_win = s->cfg.integrity.coast_mean_tau_s * (double)s->cfg.imu_rate_hz;
    const double n = ((double)g->n < n_win) ? (double)g->n : n_win;
    const double coherent = g->var[k] * t * t, bound = 4.0 * g->dev_var[k];
    return ((coherent < bound) ? coherent : bound) + g->var[k] / n * t * t;
}

/* What extrapolating the last sample along its last first difference for c
 * ticks can be wrong by, axis k (the file comment's V_x). */
static double extrap_var(const struct vpms_sys *s, const imu_guard_t *g, int k, double c)
{
    const double t = 1.0 / (double)s->cfg.imu_rate_hz;
    const double coherent = c * c * c / 6.0 + c * c / 4.0;
    return g->d2_var[k] * t * t * (coherent * coherent + c * c * c * c / 12.0 + c * c / 6.0);
}

void sys_coast_sample(struct vpms_sys *s, int which, double w[3], double f[3])
{
    imu_guard_t *g = &s->ig[which];
    if (g->coast_ticks < UINT32_MAX) {
        g->coast_ticks++;
    }
    s->icnt.coasted_ticks[which]++;
    const double c = (double)g->coast_ticks;
    if (g->n < COAST_MIN_N) {
        vpms_v3_copy(s->held[which].w_body_rad_s, w);
        vpms_v3_copy(s->held[which].f_body_mps2, f);
        for (int k = 0; k < 6; ++k) {
            g->q_add[k] += coast_var(s, g, k, c) - coast_var(s, g, k, c - 1.0);
        }
        return;
    }
    for (int k = 0; k < 6; ++k) {
        const uint32_t bit = 1u << k;
        const double vx = extrap_var(s, g, k, c), vm = coast_var(s, g, k, c);
        double x, add;
        if (!(g->on_mean & bit) && 4.0 * vx < vm) {
            x = g->prev[k] + g->d1[k] * c;
            add = vx - extrap_var(s, g, k, c - 1.0);
        } else {
            double before; /* V(c - 1) */
            if (!(g->on_mean & bit)) {
                g->on_mean |= bit;
                g->sw_sig[k] = sqrt(extrap_var(s, g, k, c - 1.0));
                before = g->sw_sig[k] * g->sw_sig[k];
            } else {
                const double sm = g->sw_sig[k] + sqrt(coast_var(s, g, k, c - 1.0));
                before = sm * sm;
            }
            const double sm = g->sw_sig[k] + sqrt(vm);
            x = g->mean[k];
            add = sm * sm - before;
        }
        if (k < 3) {
            w[k] = x;
        } else {
            f[k - 3] = x;
        }
        g->q_add[k] += add;
    }
}

void sys_coast_inflate(struct vpms_sys *s, int which, const vpms_em_disc_t *d, vpms_ud_model_t *um,
                       double q1[VPMS_EM_QW])
{
    /* the coast variance booked in the 1 kHz context, taken at the capture
     * (a time update in sub-steps gets it in each: conservative) */
    const double *q_add = s->ep.q_add[which];
    int any = 0;
    for (int k = 0; k < 6; ++k) {
        any |= (q_add[k] > 0.0);
    }
    if (!any) {
        return;
    }
    memcpy(q1, d->q1, sizeof(double) * VPMS_EM_QW);
    for (int j = 0; j < 6; ++j) {
        /* the noise column's gain into its own block: gyro -> theta, accel -> dU
         * (T A e_j: |.|^2 = T^2), so that block's variance grows by q_add */
        const int c = (j < 3) ? VPMS_EM_W_GYRO + j : VPMS_EM_W_ACC + (j - 3);
        const int r0 = (j < 3) ? VPMS_EM_THETA : VPMS_EM_DU;
        double g2 = 0.0;
        for (int r = r0; r < r0 + 3; ++r) {
            g2 += d->gamma_a[r][c] * d->gamma_a[r][c];
        }
        if (g2 > 0.0) {
            q1[c] += q_add[j] / g2;
        }
    }
    um->q1 = q1;
}

void sys_prior_innovation(const filt_t *f, const double z[3], const double h[3][N_MAX],
                          const double dx[N_MAX], double out[3])
{
    for (int i = 0; i < 3; ++i) {
        double sum = z[i];
        for (size_t j = 0; j < f->n; ++j) {
            sum -= h[i][j] * dx[j];
        }
        out[i] = sum;
    }
}

void sys_guard_note(struct vpms_sys *s, int which, int gated, const double z_raw[3])
{
    aid_guard_t *a = &s->ag[which];
    const int64_t t = s->ep.t_us;
    if (gated) {
        if (a->gated_run == 0u) {
            a->gated_since_us = t;
        }
        a->gated_run += (a->gated_run < UINT32_MAX) ? 1u : 0u;
        a->gated_now = 1;
        a->suspect = 1;
        vpms_v3_copy(z_raw, a->z_ecef);
    } else {
        const double *nis = s->filt[which].nis; /* this update's, sys_measure */
        a->suspect = nis[0] > s->cfg.integrity.suspect_nis || nis[1] > s->cfg.integrity.suspect_nis ||
                     nis[2] > s->cfg.integrity.suspect_nis;
        a->gated_run = 0;
        a->last_ok_us = t;
        if (which == VPMS_IMU2) {
            s->last_ds_ok_us = t;
        }
    }
}

/* Navigation block (theta, dU, dR: the first 9 internal states) of the U-D
 * factors set to diag(var), uncorrelated with the rest, which keeps its
 * covariance: zero U's first 9 rows right of the diagonal, set their D. */
static void ud_reset_nav(vpms_ud_t *u, const double var[VPMS_EM_NA])
{
    for (size_t k = 0; k < u->n; ++k) {
        for (size_t i = 0; i < (size_t)VPMS_EM_NA && i < k; ++i) {
            u->ud[VPMS_UD_IDX(i, k)] = 0.0;
        }
        if (k < (size_t)VPMS_EM_NA) {
            u->ud[VPMS_UD_IDX(k, k)] = var[k];
        }
    }
}

static void note_event(struct vpms_sys *s, int64_t t_us)
{
    s->last_event_us = t_us;
    s->have_event = 1;
}

/* Both filters gated with innovations equal within 5 sigma + 0.1 m. */
static int innovations_agree(const struct vpms_sys *s)
{
    for (int k = 0; k < 3; ++k) {
        const double s1 = s->report[VPMS_IMU1].pos_sigma_m[k], s2 = s->report[VPMS_IMU2].pos_sigma_m[k];
        if (!(fabs(s->ag[VPMS_IMU1].z_ecef[k] - s->ag[VPMS_IMU2].z_ecef[k]) <=
              5.0 * sqrt(s1 * s1 + s2 * s2) + 0.1)) {
            return 0;
        }
    }
    return 1;
}

/* The step: the mean of both filters' innovations over the confirmation run
 * (the NS and DS noise of a single epoch would move both mechanisations by
 * ~1 cm, which the next updates would partly book into the DS bias). */
static void ns_step(struct vpms_sys *s, int64_t t_us, vpms_status_t *worst)
{
    double dr[3], zero[3] = {0.0, 0.0, 0.0};
    for (int k = 0; k < 3; ++k) {
        dr[k] = s->ns_step_sum[k] / (double)s->ns_step_run;
    }
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        vpms_status_t st = sys_epoch_correct(s, i, zero, zero, dr);
        if (st != VPMS_OK) {
            *worst = st;
        }
        s->ag[i].gated_run = 0;
    }
    s->icnt.ns_steps++;
    note_event(s, t_us);
}

static void recover(struct vpms_sys *s, int which, int64_t t_us, vpms_status_t *worst)
{
    /* corrections of the corrected solution (open loop: the uncorrected
     * mechanisation moves by them, the estimate is kept) */
    filt_t *f = &s->filt[which];
    nav_t nv, base;
    double th[3] = {0.0, 0.0, 0.0}, du[3];
    sys_nav_of(s, &s->ep.mech[which], which, &nv);
    const double *u_ref = s->ep.ns.u_ecef_mps;
    if (which == VPMS_IMU2 && s->cfg.use_imu1) {
        sys_nav_of(s, &s->ep.mech[VPMS_IMU1], VPMS_IMU1, &base);
        u_ref = base.u;
    }
    vpms_v3_sub(nv.u, u_ref, du);
    (void)t_us;
    if (which == VPMS_IMU1 && s->cfg.ns.attitude_sigma_rad > 0.0 && s->ep.ns_ok) {
        /* IMU1's axes are nominally the NS's: exp(K_theta) = A_NS A_M1^T */
        double d[3][3];
        vpms_m3_mult(CM3(s->ep.a_ns), CM3(nv.a), d);
        vpms_m3_log(CM3(d), th);
    }
    vpms_status_t st = sys_epoch_correct(s, which, th, du, s->ag[which].z_ecef);
    if (st != VPMS_OK) {
        *worst = st;
        return;
    }
    const vpms_init_sigma_t *in = &s->cfg.init[which];
    double var[VPMS_EM_NA];
    for (int k = 0; k < 3; ++k) {
        var[VPMS_EM_THETA + k] = in->theta_sigma_rad * in->theta_sigma_rad;
        var[VPMS_EM_DU + k] = in->du_sigma_mps * in->du_sigma_mps;
        var[VPMS_EM_DR + k] = in->dr_sigma_m * in->dr_sigma_m;
    }
    ud_reset_nav(&f->ud, var);
    s->ag[which].gated_run = 0;
    s->icnt.resets[which]++;
    note_event(s, t_us);
}

void sys_integrity_epoch(struct vpms_sys *s, int64_t t_us, vpms_status_t *worst)
{
    const vpms_integrity_config_t *ic = &s->cfg.integrity;
    const int both = s->cfg.use_imu1 && !s->filt[VPMS_IMU1].bad && !s->filt[VPMS_IMU2].bad &&
                     s->ag[VPMS_IMU1].gated_now && s->ag[VPMS_IMU2].gated_now;
    if (both && innovations_agree(s)) {
        if (s->ns_step_run == 0u) {
            s->ns_step_since_us = t_us;
            vpms_v3_zero(s->ns_step_sum);
        }
        s->ns_step_run++;
        for (int k = 0; k < 3; ++k) {
            s->ns_step_sum[k] += 0.5 * (s->ag[VPMS_IMU1].z_ecef[k] + s->ag[VPMS_IMU2].z_ecef[k]);
        }
        /* at least two NS periods: one NS spike is held for one period */
        const double two_ns = 2.0 / (double)s->cfg.ns_rate_hz;
        const double confirm = (ic->ns_step_confirm_s > two_ns) ? ic->ns_step_confirm_s : two_ns;
        if ((double)(t_us - s->ns_step_since_us) * 1e-6 >= confirm) {
            ns_step(s, t_us, worst);
            s->ns_step_run = 0;
        }
    } else {
        s->ns_step_run = 0;
    }
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        aid_guard_t *a = &s->ag[i];
        if (sys_has_imu(s, i) && !s->filt[i].bad && a->gated_run >= GATED_RUN_FLAG &&
            (double)(t_us - a->gated_since_us) * 1e-6 >= ic->recovery_gate_s) {
            recover(s, i, t_us, worst);
        }
        a->gated_now = 0;
    }
}

void sys_clock_resync(struct vpms_sys *s, int64_t shift_us)
{
    s->cfg.t0_us += shift_us;
    for (int id = 0; id < VPMS_N_SENSORS; ++id) {
        const ring_t *r = &s->ring[id];
        for (uint32_t i = 0; i < r->count; ++i) {
            const uint32_t slot = (r->head + i) % VPMS_QUEUE_LEN;
            switch (id) {
            case VPMS_SENSOR_IMU1: s->imu_q[VPMS_IMU1][slot].t_us += shift_us; break;
            case VPMS_SENSOR_IMU2: s->imu_q[VPMS_IMU2][slot].t_us += shift_us; break;
            case VPMS_SENSOR_DS: s->ds_q[slot].t_us += shift_us; break;
            default: s->ns_q[slot].t_us += shift_us; break;
            }
        }
        if (s->pushed_any[id]) {
            s->last_push_us[id] += shift_us;
        }
        s->t_streak[id] = 0;
    }
    s->ns.t_us += shift_us;
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        s->ag_rt[i].last_ok_us += shift_us;
        s->ag_rt[i].gated_since_us += shift_us;
    }
    s->last_ds_ok_rt_us += shift_us;
    s->reset_event_rt_us += shift_us;
    s->last_degraded_us += shift_us;
    s->pending_shift_us += shift_us; /* the filter context's own, at its next epoch */
    s->icnt.clock_steps++;
    s->clock_event_us = sys_tick_time_us(s, s->tick);
    s->have_clock_event = 1;
}

void sys_integrity_shift(struct vpms_sys *s, int64_t shift_us)
{
    if (shift_us == 0) {
        return;
    }
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        s->ag[i].last_ok_us += shift_us;
        s->ag[i].gated_since_us += shift_us;
    }
    s->last_ds_ok_us += shift_us;
    s->ns_step_since_us += shift_us;
    s->last_event_us += shift_us;
}

void sys_integrity_handoff(struct vpms_sys *s)
{
    memcpy(s->ag_rt, s->ag, sizeof s->ag_rt);
    s->last_ds_ok_rt_us = s->last_ds_ok_us;
    s->reset_event_rt_us = s->last_event_us;
    s->have_reset_event_rt = s->have_event;
    memcpy(s->resets_rt, s->icnt.resets, sizeof s->resets_rt);
    s->ns_steps_rt = s->icnt.ns_steps;
}



uint32_t sys_integrity_flags(struct vpms_sys *s, int64_t t_us, int have_base)
{
    const vpms_integrity_config_t *ic = &s->cfg.integrity;
    uint32_t fl = 0;
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        if (!sys_has_imu(s, i)) {
            continue;
        }
        const vpms_sensor_t id = (i == VPMS_IMU1) ? VPMS_SENSOR_IMU1 : VPMS_SENSOR_IMU2;
        if (s->ig[i].coast_ticks > 0u || !s->have_held[i]) {
            fl |= (i == VPMS_IMU1) ? VPMS_INV_COAST_IMU1 : VPMS_INV_COAST_IMU2;
        }
        if (ic->stuck_count > 0u && s->ig[i].repeats >= ic->stuck_count) {
            fl |= VPMS_INV_STUCK;
        }
        if (s->bad_rt[i]) {
            fl |= VPMS_INV_STOPPED;
        }
        if (s->ag_rt[i].gated_run >= GATED_RUN_FLAG) {
            fl |= VPMS_INV_GATED;
        }
        if (s->t_streak[id]) {
            fl |= VPMS_INV_CLOCK_STEP;
        }
    }
    if (!have_base) {
        fl |= VPMS_INV_NO_BASE;
    }
    if (!sys_ns_usable(s, &s->ns, s->have_ns, t_us)) {
        fl |= VPMS_INV_NS_STALE;
    }
    if ((double)(t_us - s->last_ds_ok_rt_us) * 1e-6 > ic->ds_max_age_s) {
        fl |= VPMS_INV_DS_STALE;
    }
    if (s->have_reset_event_rt && (double)(t_us - s->reset_event_rt_us) * 1e-6 < ic->settle_s) {
        fl |= VPMS_INV_RESET;
    }
    if (s->have_clock_event && (double)(t_us - s->clock_event_us) * 1e-6 < ic->settle_s) {
        fl |= VPMS_INV_CLOCK_STEP;
    }
    if (fl != 0u) {
        s->last_degraded_us = t_us;
        s->have_degraded = 1;
    } else if (s->have_degraded && (double)(t_us - s->last_degraded_us) * 1e-6 < ic->settle_s) {
        fl |= VPMS_INV_SETTLING;
    }
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        if (sys_has_imu(s, i) && s->ag_rt[i].suspect) {
            fl |= VPMS_INV_SUSPECT; /* this epoch only: a lone outlier costs one epoch */
        }
    }
    return fl;
}
