/*
 * Samples in: each push is checked (finite, in range, in time order, not late,
 * queue not full) and queued per sensor, or counted as rejected; each tick then
 * takes the sample due in its window [t - P/2, t + P - P/2).
 */
#include <math.h>

#include "sys.h"
#include "vpms/geodesy.h"

static uint32_t ring_slot(const ring_t *r, uint32_t i) { return (r->head + i) % VPMS_QUEUE_LEN; }
static uint32_t ring_push_slot(ring_t *r)
{
    uint32_t slot = ring_slot(r, r->count);
    r->count++;
    return slot;
}
static void ring_pop(ring_t *r)
{
    r->head = (r->head + 1u) % VPMS_QUEUE_LEN;
    r->count--;
}

/* ---- push ------------------------------------------------------------------ */

/* Time stamps are accepted within this span around t0, so that no time
 * difference the system forms can overflow int64 (+-2^61 us is 73 000 years). */
#define TIME_SPAN_US ((int64_t)1 << 61)

/* Common time checks: strictly after the previous sample of this sensor, and not
 * older than the tick already processed (half a period of tolerance). */
static vpms_status_t check_time(struct vpms_sys *s, vpms_sensor_t id, int64_t t_us)
{
    vpms_sensor_health_t *h = &s->health[id];
    if (t_us < s->cfg.t0_us - TIME_SPAN_US || t_us > s->cfg.t0_us + TIME_SPAN_US ||
        (s->pushed_any[id] && t_us <= s->last_push_us[id])) {
        h->rejected_time++;
        return VPMS_E_TIME;
    }
    /* Late: its tick [t_k - P/2, t_k + P - P/2) is already processed. The NS is
     * exempt: it is held and extrapolated from its own time stamp (sys_ns_at), so
     * a latency of a few ticks costs nothing (its age is checked instead). */
    if (id != VPMS_SENSOR_NS && t_us < sys_tick_time_us(s, s->tick) - s->period_us / 2) {
        h->rejected_late++;
        return VPMS_E_TIME;
    }
    if (s->ring[id].count >= VPMS_QUEUE_LEN) {
        h->rejected_full++;
        return VPMS_E_FULL;
    }
    return VPMS_OK;
}

static void note_push(struct vpms_sys *s, vpms_sensor_t id, int64_t t_us)
{
    s->pushed_any[id] = 1;
    s->last_push_us[id] = t_us;
}

vpms_status_t vpms_push_imu(vpms_t *sys, int which, const vpms_imu_sample_t *smp)
{
    if (sys == NULL || smp == NULL) {
        return VPMS_E_NULL;
    }
    struct vpms_sys *s = sys_priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    if (which != VPMS_IMU1 && which != VPMS_IMU2) {
        return VPMS_E_RANGE;
    }
    if (which == VPMS_IMU1 && !s->cfg.use_imu1) {
        return VPMS_E_STATE; /* configured without IMU1: nothing would consume it */
    }
    vpms_sensor_t id = (which == VPMS_IMU1) ? VPMS_SENSOR_IMU1 : VPMS_SENSOR_IMU2;
    vpms_sensor_health_t *h = &s->health[id];
    if (!vpms_v3_isfinite(smp->w_body_rad_s) || !vpms_v3_isfinite(smp->f_body_mps2)) {
        h->rejected_nonfinite++;
        return VPMS_E_NONFINITE;
    }
    const vpms_imu_spec_t *spec = &s->cfg.imu[which];
    for (int k = 0; k < 3; ++k) {
        if (fabs(smp->w_body_rad_s[k]) > spec->max_rate_rad_s ||
            fabs(smp->f_body_mps2[k]) > spec->max_specific_force_mps2) {
            h->rejected_range++;
            return VPMS_E_RANGE;
        }
    }
    vpms_status_t st = check_time(s, id, smp->t_us);
    if (st != VPMS_OK) {
        return st;
    }
    s->imu_q[which][ring_push_slot(&s->ring[id])] = *smp;
    note_push(s, id, smp->t_us);
    return VPMS_OK;
}

vpms_status_t vpms_push_ds(vpms_t *sys, const vpms_ds_sample_t *smp)
{
    if (sys == NULL || smp == NULL) {
        return VPMS_E_NULL;
    }
    struct vpms_sys *s = sys_priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    vpms_sensor_health_t *h = &s->health[VPMS_SENSOR_DS];
    if (!vpms_v3_isfinite(smp->r_k2_ns_m)) {
        h->rejected_nonfinite++;
        return VPMS_E_NONFINITE;
    }
    for (int k = 0; k < 3; ++k) {
        if (fabs(smp->r_k2_ns_m[k]) > s->cfg.ds.max_range_m) {
            h->rejected_range++;
            return VPMS_E_RANGE;
        }
    }
    vpms_status_t st = check_time(s, VPMS_SENSOR_DS, smp->t_us);
    if (st != VPMS_OK) {
        return st;
    }
    s->ds_q[ring_push_slot(&s->ring[VPMS_SENSOR_DS])] = *smp;
    note_push(s, VPMS_SENSOR_DS, smp->t_us);
    return VPMS_OK;
}

vpms_status_t vpms_push_ns(vpms_t *sys, const vpms_ns_sample_t *smp)
{
    if (sys == NULL || smp == NULL) {
        return VPMS_E_NULL;
    }
    struct vpms_sys *s = sys_priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    vpms_sensor_health_t *h = &s->health[VPMS_SENSOR_NS];
    if (!vpms_v3_isfinite(smp->r_ecef_m) || !vpms_v3_isfinite(smp->u_ecef_mps) ||
        !vpms_m3_isfinite(CM3(smp->a_ns_to_ecef))) {
        h->rejected_nonfinite++;
        return VPMS_E_NONFINITE;
    }
    double rn = vpms_v3_norm(smp->r_ecef_m);
    if (rn < VPMS_GEO_MIN_RADIUS_M || rn > VPMS_GEO_MAX_RADIUS_M ||
        vpms_m3_orth_error(CM3(smp->a_ns_to_ecef)) > 1e-6 || vpms_m3_det(CM3(smp->a_ns_to_ecef)) <= 0.0 ||
        vpms_v3_norm(smp->u_ecef_mps) > 1e4) {
        h->rejected_range++;
        return VPMS_E_RANGE;
    }
    vpms_status_t st = check_time(s, VPMS_SENSOR_NS, smp->t_us);
    if (st != VPMS_OK) {
        return st;
    }
    s->ns_q[ring_push_slot(&s->ring[VPMS_SENSOR_NS])] = *smp;
    note_push(s, VPMS_SENSOR_NS, smp->t_us);
    return VPMS_OK;
}

/* ---- the samples of a tick --------------------------------------------------- */

static int64_t front_time(const struct vpms_sys *s, vpms_sensor_t id)
{
    const ring_t *r = &s->ring[id];
    uint32_t slot = r->head;
    switch (id) {
    case VPMS_SENSOR_IMU1: return s->imu_q[VPMS_IMU1][slot].t_us;
    case VPMS_SENSOR_IMU2: return s->imu_q[VPMS_IMU2][slot].t_us;
    case VPMS_SENSOR_DS: return s->ds_q[slot].t_us;
    case VPMS_SENSOR_NS: return s->ns_q[slot].t_us;
    default: return 0;
    }
}

/* Pop samples older than the window of tick time t (counted late); return 1 and
 * leave the due sample at the front if one lies in the window. */
static int find_due(struct vpms_sys *s, vpms_sensor_t id, int64_t t_us)
{
    const int64_t half = s->period_us / 2;
    ring_t *r = &s->ring[id];
    while (r->count > 0u && front_time(s, id) < t_us - half) {
        ring_pop(r);
        s->health[id].rejected_late++;
    }
    return r->count > 0u && front_time(s, id) < t_us + (s->period_us - half);
}

void sys_imu_sample_for_tick(struct vpms_sys *s, int which, int64_t t_us, double w[3], double f[3])
{
    vpms_sensor_t id = (which == VPMS_IMU1) ? VPMS_SENSOR_IMU1 : VPMS_SENSOR_IMU2;
    if (find_due(s, id, t_us)) {
        s->held[which] = s->imu_q[which][s->ring[id].head];
        s->have_held[which] = 1;
        ring_pop(&s->ring[id]);
        s->health[id].accepted++;
    } else {
        s->health[id].missing++;
    }
    if (s->have_held[which]) {
        vpms_v3_copy(s->held[which].w_body_rad_s, w);
        vpms_v3_copy(s->held[which].f_body_mps2, f);
    } else {
        /* No sample yet: what a perfect IMU at rest on the Earth would read. */
        const vpms_mech_t *m = &s->mech[which];
        double u[3], g_neg[3];
        vpms_geo_earth_rate_ecef(u);
        vpms_m3_tmul_v(CM3(m->a_body_to_ecef), u, w);
        vpms_v3_scale(m->g_ecef, -1.0, g_neg);
        vpms_m3_tmul_v(CM3(m->a_body_to_ecef), g_neg, f);
    }
}

/* IMU1's attitude at the tick nearest t (clamped to the history held; the
 * current one if none is recorded yet). */
static void m1_at(const struct vpms_sys *s, int64_t t_us, double a[3][3])
{
    if (s->m1_hist_n == 0u) {
        vpms_m3_copy(CM3(s->mech[VPMS_IMU1].a_body_to_ecef), a);
        return;
    }
    const uint64_t last = s->m1_hist_n - 1u;
    const uint64_t first = (s->m1_hist_n > VPMS_ATT_HIST) ? s->m1_hist_n - VPMS_ATT_HIST : 0u;
    const int64_t rel = t_us - s->cfg.t0_us;
    uint64_t k;
    if (rel <= 0) {
        k = 0u;
    } else {
        k = (uint64_t)((rel + s->period_us / 2) / s->period_us);
    }
    k = (k < first) ? first : ((k > last) ? last : k);
    vpms_m3_copy(CM3(s->m1_hist[k % VPMS_ATT_HIST]), a);
}

/* Mode 2 of ns.attitude_carry: how far each way of carrying the last NS
 * attitude missed the new one (own mean rate; IMU1's increment), running mean
 * squares over ~CARRY_N samples, inverse-variance weight of the IMU1 carry and
 * the blend's residual variance (mean over an interval: half the end value). */
#define CARRY_N 50u
static void carry_residuals(struct vpms_sys *s, const vpms_ns_sample_t *nx)
{
    const double dt = (double)(nx->t_us - s->ns.t_us) * 1e-6;
    double phi[3], rot[3][3], p1[3][3], p2[3][3], m1[3][3], d[3][3], r[3];
    vpms_v3_scale(s->ns_rate_ecef, dt, phi);
    vpms_m3_exp(phi, rot);
    vpms_m3_mul(CM3(rot), CM3(s->ns.a_ns_to_ecef), p1);
    m1_at(s, nx->t_us, m1);
    vpms_m3_mult(CM3(m1), CM3(s->a_m1_at_ns), rot);
    vpms_m3_mul(CM3(rot), CM3(s->ns.a_ns_to_ecef), p2);
    if (s->carry_n < CARRY_N) {
        s->carry_n++;
    }
    const double g = 1.0 / (double)s->carry_n;
    vpms_m3_mult(CM3(nx->a_ns_to_ecef), CM3(p1), d);
    vpms_m3_log(CM3(d), r);
    s->carry_ms[0] += g * (vpms_v3_dot(r, r) - s->carry_ms[0]);
    vpms_m3_mult(CM3(nx->a_ns_to_ecef), CM3(p2), d);
    vpms_m3_log(CM3(d), r);
    s->carry_ms[1] += g * (vpms_v3_dot(r, r) - s->carry_ms[1]);
    const double v1 = s->carry_ms[0], v2 = s->carry_ms[1];
    s->carry_w = (v1 + v2 > 0.0) ? v1 / (v1 + v2) : 0.0;
    const double w = s->carry_w;
    /* per axis (the squares are over 3 axes) */
    s->carry_var = 0.5 * ((1.0 - w) * (1.0 - w) * v1 + w * w * v2) / 3.0;
}

/* Mode 3 of ns.attitude_carry: the IMU1 -> NS mounting D = A_M1^T A_NS at
 * the NS stamp, low-passed on SO(3) with time constant MOUNT_TAU_S (so the
 * flex about its mean, not its value at the last stamp, is what remains). */
#define MOUNT_TAU_S 1.0
static void mount_update(struct vpms_sys *s, double dt_ns)
{
    double d[3][3], e[3][3], phi[3], rot[3][3];
    vpms_m3_tmul(CM3(s->a_m1_at_ns), CM3(s->ns.a_ns_to_ecef), d);
    if (!s->have_mount) {
        vpms_m3_copy(CM3(d), s->d_mount);
        s->have_mount = 1;
        return;
    }
    double g = dt_ns / MOUNT_TAU_S;
    g = (g > 1.0) ? 1.0 : ((g < 0.0) ? 0.0 : g);
    vpms_m3_tmul(CM3(s->d_mount), CM3(d), e);
    vpms_m3_log(CM3(e), phi);
    vpms_v3_scale(phi, g, phi);
    vpms_m3_exp(phi, rot);
    vpms_m3_mul(CM3(s->d_mount), CM3(rot), e);
    vpms_m3_copy(CM3(e), s->d_mount);
}

void sys_ns_for_tick(struct vpms_sys *s, int64_t t_us)
{
    /* Take every NS sample due by now; the latest is the one used. */
    ring_t *r = &s->ring[VPMS_SENSOR_NS];
    const int64_t limit = t_us + (s->period_us - s->period_us / 2);
    for (uint32_t guard = 0; guard < VPMS_QUEUE_LEN && r->count > 0u; ++guard) {
        if (front_time(s, VPMS_SENSOR_NS) >= limit) {
            break;
        }
        const vpms_ns_sample_t *nx = &s->ns_q[r->head];
        if (s->have_ns && s->cfg.use_imu1 && s->cfg.ns.attitude_carry == 2 && nx->t_us > s->ns.t_us) {
            carry_residuals(s, nx);
        }
        if (s->have_ns) {
            /* Mean rotation rate of the NS axes over the last NS interval (ECS):
             * exp(K_w dt) = A_new A_old^T. */
            double d[3][3];
            vpms_m3_mult(CM3(nx->a_ns_to_ecef), CM3(s->ns.a_ns_to_ecef), d);
            vpms_m3_log(CM3(d), s->ns_rate_ecef);
            vpms_v3_scale(s->ns_rate_ecef, 1e6 / (double)(nx->t_us - s->ns.t_us), s->ns_rate_ecef);
        }
        const double dt_ns = s->have_ns ? (double)(nx->t_us - s->ns.t_us) * 1e-6 : 0.0;
        s->ns = *nx;
        ring_pop(r);
        s->have_ns = 1;
        s->ns_fresh = 1;
        s->health[VPMS_SENSOR_NS].accepted++;
        if (s->cfg.use_imu1) {
            m1_at(s, s->ns.t_us, s->a_m1_at_ns);
            mount_update(s, dt_ns);
        }
    }
}

void sys_m1_hist_record(struct vpms_sys *s, uint64_t k)
{
    vpms_m3_copy(CM3(s->mech[VPMS_IMU1].a_body_to_ecef), s->m1_hist[k % VPMS_ATT_HIST]);
    s->m1_hist_n = k + 1u;
}

void sys_m1_hist_rotate(struct vpms_sys *s, const double rot[3][3])
{
    const uint64_t n = s->m1_hist_n < VPMS_ATT_HIST ? s->m1_hist_n : VPMS_ATT_HIST;
    for (uint64_t i = 0; i < n; ++i) {
        double a[3][3];
        vpms_m3_mul(rot, CM3(s->m1_hist[i]), a);
        vpms_m3_copy(CM3(a), s->m1_hist[i]);
    }
}

void sys_ds_for_epoch(struct vpms_sys *s, int64_t t_us)
{
    /* expected when t is a multiple of the DS period */
    s->ep.have_ds = 0;
    const int64_t ds_period_us = 1000000 / (int64_t)s->cfg.ds_rate_hz;
    int ds_expected = ((t_us - s->cfg.t0_us) % ds_period_us) == 0;
    if (find_due(s, VPMS_SENSOR_DS, t_us)) {
        s->ep.ds = s->ds_q[s->ring[VPMS_SENSOR_DS].head];
        ring_pop(&s->ring[VPMS_SENSOR_DS]);
        s->ep.have_ds = 1;
    } else if (ds_expected) {
        s->health[VPMS_SENSOR_DS].missing++;
    }
}
