/*
 * The system layer (paper sections 7-8): sample queues aligned to fixed ticks,
 * two mechanisations, two UD filters, closed-loop (eq. 8.1) or open-loop
 * (eq. 7.9) correction, and the vibration outputs of eq. 8.2.
 *
 * Data flow per tick: samples -> sensor-error correction -> mechanisation ->
 * (every filter_divisor ticks) time update -> measurement updates -> feedback
 * -> outputs.
 */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "vpms/errmodel.h"
#include "vpms/geodesy.h"
#include "vpms/hal.h"
#include "vpms/hpf.h"
#include "vpms/mech.h"
#include "vpms/ud.h"
#include "vpms/vmath.h"
#include "vpms/vpms.h"

#define SYS_MAGIC 0x56504d53u /* "VPMS" */
/* C99 does not convert double (*)[3] to const double (*)[3] implicitly. */
#define CM3(m) ((const double (*)[3])(m))
#define N_MAX VPMS_EM_N_MAX
#define WORK_LEN (VPMS_UD_WORK_LEN(VPMS_EM_N_MAX, VPMS_EM_NA, VPMS_EM_QW) + 3u * VPMS_EM_N_MAX)

/* ---- fixed-capacity rings (one index helper, typed storage) --------------- */

typedef struct {
    uint32_t head;  /* index of the oldest element */
    uint32_t count;
} ring_t;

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

/* ---- one filter ------------------------------------------------------------ */

typedef struct {
    vpms_em_kind_t kind;
    size_t n;
    vpms_em_model_t model;
    vpms_em_estimates_t est;   /* closed loop: accumulated sensor-error estimates */
    vpms_em_accum_t acc;       /* linearisation point of the current interval */
    vpms_em_disc_t disc;       /* Phi, Gamma, Q1 of the last interval */
    vpms_ud_t ud;
    double ud_store[VPMS_UD_PACKED_LEN(N_MAX)];
    double dx[N_MAX];          /* open loop: the state estimate (internal order) */
    double nav_dx[VPMS_EM_NA]; /* open loop: theta, dU, dR of dx carried tick by tick */
    vpms_em_estimates_t open_est; /* open loop: the sensor-error part of dx, in physical form */
    double last_dr[3];         /* closed loop: the last position correction fed back */
    double innov[3], nis[3];
    int bad;                   /* covariance failed its check: updates stopped */
} filt_t;

/* ---- the system ------------------------------------------------------------ */

struct vpms_sys {
    uint32_t magic;
    vpms_config_t cfg;
    int64_t period_us;
    uint64_t tick;                       /* next tick to process */
    vpms_imu_sample_t imu_q[VPMS_N_IMU][VPMS_QUEUE_LEN];
    vpms_ds_sample_t ds_q[VPMS_QUEUE_LEN];
    vpms_ns_sample_t ns_q[VPMS_QUEUE_LEN];
    ring_t ring[VPMS_N_SENSORS];
    int64_t last_push_us[VPMS_N_SENSORS];
    int pushed_any[VPMS_N_SENSORS];
    vpms_imu_sample_t held[VPMS_N_IMU];  /* last accepted sample: held when one is missing */
    int have_held[VPMS_N_IMU];
    vpms_mech_t mech[VPMS_N_IMU];
    filt_t filt[VPMS_N_IMU];
    double work[WORK_LEN];               /* shared scratch: the filters run one after another */
    double ud_snapshot[VPMS_UD_PACKED_LEN(N_MAX)]; /* restore point for a gated measurement */
    vpms_hp2_t hp;
    vpms_ns_sample_t ns;                 /* latest accepted NS sample */
    double ns_rate_ecef[3];              /* NS attitude rate from its last two samples, rad/s */
    double a_m1_at_ns[3][3];             /* IMU1 attitude when it arrived */
    int have_ns;
    int ns_fresh;                        /* an NS sample arrived since the last epoch */
    vpms_ds_sample_t ds;                 /* DS sample of the current epoch */
    int have_ds;
    vpms_sensor_health_t health[VPMS_N_SENSORS];
    /* covariances of the outputs, refreshed at each filter update */
    double dispvel_cov[6][6];
    double acc_var[3];
    vpms_filter_report_t report[VPMS_N_IMU];
};

/* vpms_t reserves the private state (FreeRTOS StaticTask_t pattern). */
typedef char vpms_size_check[(sizeof(struct vpms_sys) <= sizeof(vpms_t)) ? 1 : -1];
typedef char vpms_size_tight[(sizeof(vpms_t) - sizeof(struct vpms_sys) < 4096u) ? 1 : -1];

static struct vpms_sys *priv(vpms_t *s) { return (struct vpms_sys *)(void *)s->opaque.bytes; }
static const struct vpms_sys *cpriv(const vpms_t *s)
{
    return (const struct vpms_sys *)(const void *)s->opaque.bytes;
}

/* ---- small helpers ----------------------------------------------------------- */

static int finite3(const double v[3]) { return vpms_v3_isfinite(v); }

static int64_t tick_time_us(const struct vpms_sys *s, uint64_t k)
{
    return s->cfg.t0_us + (int64_t)k * s->period_us;
}

static double filter_step_s(const struct vpms_sys *s)
{
    return (double)s->cfg.filter_divisor / (double)s->cfg.imu_rate_hz;
}

/* Covariance block P[idx][idx] from U-D without forming P (telemetry):
 * P_block = sum_k D_k u_k u_k^T with u_k = (U(idx_a, k))_a, U_kk = 1 and
 * U(i, k) = 0 for k < i. idx ascending, so the nonzero part of u_k is a
 * prefix. Cost below n m (m + 1) / 2 multiply-adds, m <= COV_BLK. */
#define COV_BLK 15
static void cov_block(const vpms_ud_t *f, const int *idx, int m, double out[COV_BLK][COV_BLK])
{
    memset(out, 0, sizeof(double) * COV_BLK * COV_BLK);
    int active = 0;
    for (size_t k = 0; k < f->n; ++k) {
        double u[COV_BLK];
        const double d = f->ud[VPMS_UD_IDX(k, k)];
        while (active < m && (size_t)idx[active] <= k) {
            ++active;
        }
        for (int a = 0; a < active; ++a) {
            const size_t i = (size_t)idx[a];
            u[a] = (i < k) ? f->ud[VPMS_UD_IDX(i, k)] : 1.0;
        }
        for (int a = 0; a < active; ++a) {
            const double du = d * u[a];
            for (int b = a; b < active; ++b) {
                out[a][b] += du * u[b];
            }
        }
    }
    for (int a = 0; a < m; ++a) {
        for (int b = 0; b < a; ++b) {
            out[a][b] = out[b][a];
        }
    }
}

/* ---- init ------------------------------------------------------------------- */

static vpms_status_t filt_init(filt_t *f, vpms_em_kind_t kind, const vpms_config_t *cfg, int which)
{
    vpms_status_t st = vpms_em_model_init(&f->model, kind, &cfg->imu[which], &cfg->ds, &cfg->ns,
                                          &cfg->init[which]);
    if (st != VPMS_OK) {
        return st;
    }
    f->kind = kind;
    f->n = (size_t)f->model.n;
    st = vpms_ud_init(&f->ud, f->ud_store, VPMS_UD_PACKED_LEN(N_MAX), f->n, f->model.p0);
    if (st != VPMS_OK) {
        return st;
    }
    st = vpms_em_estimates_init(&f->est, &f->model);
    if (st != VPMS_OK) {
        return st;
    }
    vpms_em_accum_reset(&f->acc);
    memset(f->dx, 0, sizeof f->dx);
    return VPMS_OK;
}

static int nav_init_ok(const vpms_nav_init_t *in)
{
    return finite3(in->r_ecef_m) && finite3(in->u_ecef_mps) && vpms_m3_isfinite(CM3(in->a_body_to_ecef));
}

/* What vpms_mech_init will accept: a proper rotation, a position where the
 * gravity model holds. */
static int nav_init_in_range(const vpms_nav_init_t *in)
{
    const double rn = vpms_v3_norm(in->r_ecef_m);
    return vpms_m3_orth_error(CM3(in->a_body_to_ecef)) <= VPMS_MECH_INIT_ORTH_TOL &&
           vpms_m3_det(CM3(in->a_body_to_ecef)) > 0.0 && rn >= VPMS_GEO_MIN_RADIUS_M &&
           rn <= VPMS_GEO_MAX_RADIUS_M;
}

vpms_status_t vpms_init(vpms_t *sys, const vpms_config_t *cfg, const vpms_nav_init_t *init1,
                        const vpms_nav_init_t *init2)
{
    if (sys == NULL || cfg == NULL || init2 == NULL || (cfg->use_imu1 && init1 == NULL)) {
        return VPMS_E_NULL;
    }
    if (vpms_config_validate(cfg, NULL) != VPMS_OK) {
        return VPMS_E_CONFIG;
    }
    if (!nav_init_ok(init2) || (cfg->use_imu1 && !nav_init_ok(init1))) {
        return VPMS_E_NONFINITE;
    }
    if (!nav_init_in_range(init2) || (cfg->use_imu1 && !nav_init_in_range(init1))) {
        return VPMS_E_RANGE;
    }
    /* Every argument is checked: only now is the caller's object written. (A
     * failure below would be an internal inconsistency; it leaves the object
     * cleared, not half built.) */
    struct vpms_sys *s = priv(sys);
    memset(s, 0, sizeof *s);
    s->cfg = *cfg;
    s->period_us = 1000000 / (int64_t)cfg->imu_rate_hz;

    vpms_mech_config_t mc;
    (void)vpms_mech_config_default(&mc);
    mc.rate_hz = (double)cfg->imu_rate_hz;
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        const vpms_nav_init_t *in = (i == VPMS_IMU1) ? init1 : init2;
        if (i == VPMS_IMU1 && !cfg->use_imu1) {
            continue;
        }
        /* The sensor range is checked at push (cfg.imu[].max_*, validated to stay
         * below 90 % of the mechanisation's limits); the mechanisation gets its
         * hard limits, so a corrected in-range sample is never refused there. */
        mc.omega_max_rad_s = VPMS_MECH_OMEGA_LIMIT_RAD_S;
        mc.accel_max_m_s2 = VPMS_MECH_ACCEL_LIMIT_M_S2;
        vpms_status_t st = vpms_mech_init(&s->mech[i], &mc, in->r_ecef_m, in->u_ecef_mps,
                                          CM3(in->a_body_to_ecef));
        if (st == VPMS_OK) {
            st = filt_init(&s->filt[i], (i == VPMS_IMU1) ? VPMS_EM_IMU1 : VPMS_EM_IMU2, cfg, i);
        }
        if (st != VPMS_OK) {
            memset(s, 0, sizeof *s);
            return st;
        }
    }
    vpms_status_t st = vpms_hp2_init(&s->hp, cfg->hp_corner_hz, (double)cfg->imu_rate_hz);
    if (st != VPMS_OK) {
        memset(s, 0, sizeof *s);
        return st;
    }
    s->magic = SYS_MAGIC;
    return VPMS_OK;
}

int64_t vpms_next_tick_us(const vpms_t *sys)
{
    if (sys == NULL || cpriv(sys)->magic != SYS_MAGIC) {
        return 0;
    }
    return tick_time_us(cpriv(sys), cpriv(sys)->tick);
}

/* ---- push ------------------------------------------------------------------ */

/* Common time checks: strictly after the previous sample of this sensor, and not
 * older than the tick already processed (half a period of tolerance). */
/* Time stamps are accepted within this span around t0, so that no time
 * difference the system forms can overflow int64 (+-2^61 us is 73 000 years). */
#define TIME_SPAN_US ((int64_t)1 << 61)

static vpms_status_t check_time(struct vpms_sys *s, vpms_sensor_t id, int64_t t_us)
{
    vpms_sensor_health_t *h = &s->health[id];
    if (t_us < s->cfg.t0_us - TIME_SPAN_US || t_us > s->cfg.t0_us + TIME_SPAN_US ||
        (s->pushed_any[id] && t_us <= s->last_push_us[id])) {
        h->rejected_time++;
        return VPMS_E_TIME;
    }
    /* Late: its tick [t_k - P/2, t_k + P - P/2) is already processed. The NS is
     * exempt: it is held and extrapolated from its own time stamp (ns_at), so
     * a latency of a few ticks costs nothing (its age is checked instead). */
    if (id != VPMS_SENSOR_NS && t_us < tick_time_us(s, s->tick) - s->period_us / 2) {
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
    struct vpms_sys *s = priv(sys);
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
    if (!finite3(smp->w_body_rad_s) || !finite3(smp->f_body_mps2)) {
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
    struct vpms_sys *s = priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    vpms_sensor_health_t *h = &s->health[VPMS_SENSOR_DS];
    if (!finite3(smp->r_k2_ns_m)) {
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
    struct vpms_sys *s = priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    vpms_sensor_health_t *h = &s->health[VPMS_SENSOR_NS];
    if (!finite3(smp->r_ecef_m) || !finite3(smp->u_ecef_mps) || !vpms_m3_isfinite(CM3(smp->a_ns_to_ecef))) {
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

/* ---- per-tick sample selection ---------------------------------------------------- */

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

/* The IMU sample of this tick: the due one, else the held one (counted missing),
 * else a stationary-Earth sample at the current attitude. */
static void imu_sample_for_tick(struct vpms_sys *s, int which, int64_t t_us, double w[3], double f[3])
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

static void ns_for_tick(struct vpms_sys *s, int64_t t_us)
{
    /* Take every NS sample due by now; the latest is the one used. */
    ring_t *r = &s->ring[VPMS_SENSOR_NS];
    const int64_t limit = t_us + (s->period_us - s->period_us / 2);
    for (uint32_t guard = 0; guard < VPMS_QUEUE_LEN && r->count > 0u; ++guard) {
        if (front_time(s, VPMS_SENSOR_NS) >= limit) {
            break;
        }
        const vpms_ns_sample_t *nx = &s->ns_q[r->head];
        if (s->have_ns) {
            /* Mean rotation rate of the NS axes over the last NS interval (ECS):
             * exp(K_w dt) = A_new A_old^T. */
            double d[3][3];
            vpms_m3_mult(CM3(nx->a_ns_to_ecef), CM3(s->ns.a_ns_to_ecef), d);
            vpms_m3_log(CM3(d), s->ns_rate_ecef);
            vpms_v3_scale(s->ns_rate_ecef, 1e6 / (double)(nx->t_us - s->ns.t_us), s->ns_rate_ecef);
        }
        s->ns = *nx;
        ring_pop(r);
        s->have_ns = 1;
        s->ns_fresh = 1;
        s->health[VPMS_SENSOR_NS].accepted++;
        if (s->cfg.use_imu1) {
            vpms_m3_copy(CM3(s->mech[VPMS_IMU1].a_body_to_ecef), s->a_m1_at_ns);
        }
    }
}

/* ---- filter steps ------------------------------------------------------------ */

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
    vpms_status_t st = vpms_em_accum_mean(&f->acc, &lin);
    if (st == VPMS_OK) {
        st = vpms_em_discretize(&f->model, &lin, filter_step_s(s), (int)s->cfg.phi_order, &f->disc);
    }
    if (st == VPMS_OK) {
        st = vpms_em_ud_model(&f->disc, &um);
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
        (void)vpms_em_propagate_estimates(&f->est, filter_step_s(s));
    }
    return VPMS_OK;
}

/*
 * Vector position measurement z with rows h and covariance l1: decorrelate into
 * scalars, update one by one (innovation z_i - h_i dx), gate each scalar on its
 * NIS. A failed gate restores U-D and rejects the whole vector.
 * dx: in/out, internal order (zero on entry in closed loop).
 */
static vpms_status_t measure(struct vpms_sys *s, filt_t *f, double z[3], double h[3][N_MAX],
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

/* Closed loop: feed dx back into the mechanisation and the estimates (eq. 8.1). */
static vpms_status_t feedback(struct vpms_sys *s, int which, double dx[N_MAX])
{
    filt_t *f = &s->filt[which];
    /* U-D already holds the update; if the correction cannot be applied the
     * filter's "error is zero" premise is false: mark it failed (below). */
    vpms_status_t st = vpms_mech_correct(&s->mech[which], &dx[VPMS_EM_THETA], &dx[VPMS_EM_DU],
                                         &dx[VPMS_EM_DR]);
    if (st == VPMS_OK) {
        st = vpms_em_apply_correction(&f->est, dx);
    }
    if (st != VPMS_OK) {
        f->bad = 1;
        return st;
    }
    vpms_v3_copy(&dx[VPMS_EM_DR], f->last_dr);
    if (which == VPMS_IMU1) {
        /* IMU1's attitude at the NS sample is compared with the NS attitude at
         * the next epoch (attitude_update): it takes the correction too. */
        double rot[3][3], a[3][3];
        vpms_m3_exp(&dx[VPMS_EM_THETA], rot);
        vpms_m3_mul(CM3(rot), CM3(s->a_m1_at_ns), a);
        vpms_m3_copy(CM3(a), s->a_m1_at_ns);
    }
    return st;
}

/* NS position and attitude extrapolated to time t, from NS data only: position
 * with the NS velocity (issue 4), attitude with the NS's own mean rate over its
 * last interval. (IMU1's rotation would carry the fuselage flex between the NS
 * and IMU1 into the NS axes, in which the DS measures: a 3-12 Hz modulation
 * that the filter would read as information on the DS bias.) */
static void ns_at(const struct vpms_sys *s, int64_t t_us, double r_n[3], double a_ns[3][3])
{
    double dt = (double)(t_us - s->ns.t_us) * 1e-6;
    double phi[3], rot[3][3];
    vpms_v3_axpy(s->ns.r_ecef_m, dt, s->ns.u_ecef_mps, r_n);
    vpms_v3_scale(s->ns_rate_ecef, dt, phi);
    vpms_m3_exp(phi, rot);
    vpms_m3_mul(CM3(rot), CM3(s->ns.a_ns_to_ecef), a_ns);
}

/*
 * IMU1 attitude measured by the NS: with A_M1 = (E - K_theta) A_true and the
 * NS attitude standing for A_true, M = A_M1 A_NS^T = E - K_theta, so
 * theta = vee of -(M - M^T)/2; H = E on theta, L1 = sigma^2 E. Both attitudes
 * are taken at the NS sample's tick.
 */
static vpms_status_t attitude_update(struct vpms_sys *s, filt_t *f)
{
    const int closed = (s->cfg.correction == VPMS_CLOSED_LOOP);
    double m[3][3], z[3], h[3][N_MAX], l1[3][3], dx[N_MAX];
    int gated = 0;
    vpms_m3_mult(CM3(s->a_m1_at_ns), CM3(s->ns.a_ns_to_ecef), m);
    z[0] = 0.5 * (m[1][2] - m[2][1]);
    z[1] = 0.5 * (m[2][0] - m[0][2]);
    z[2] = 0.5 * (m[0][1] - m[1][0]);
    memset(h, 0, sizeof h);
    memset(l1, 0, sizeof l1);
    const double var = s->cfg.ns.attitude_sigma_rad * s->cfg.ns.attitude_sigma_rad;
    for (int i = 0; i < 3; ++i) {
        h[i][VPMS_EM_THETA + i] = 1.0;
        l1[i][i] = var;
    }
    if (closed) {
        memset(dx, 0, sizeof dx);
    } else {
        memcpy(dx, f->dx, sizeof dx);
    }
    vpms_status_t st = measure(s, f, z, h, l1, dx, &gated);
    if (st != VPMS_OK) {
        return st;
    }
    if (gated) {
        s->health[VPMS_SENSOR_NS].rejected_gate++;
        return VPMS_OK;
    }
    if (closed) {
        return feedback(s, VPMS_IMU1, dx);
    }
    memcpy(f->dx, dx, sizeof dx);
    return VPMS_OK;
}

/* One Kalman epoch: time update (none at tick 0: the filters start there),
 * then the measurements of this epoch and the correction. */
static void filter_epoch(struct vpms_sys *s, int64_t t_us, int time_update_due, vpms_status_t *worst)
{
    const int closed = (s->cfg.correction == VPMS_CLOSED_LOOP);
    for (int i = 0; i < VPMS_N_IMU && time_update_due; ++i) {
        if (i == VPMS_IMU1 && !s->cfg.use_imu1) {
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

    /* DS of this epoch (expected when t is a multiple of the DS period). */
    s->have_ds = 0;
    const int64_t ds_period_us = 1000000 / (int64_t)s->cfg.ds_rate_hz;
    int ds_expected = ((t_us - s->cfg.t0_us) % ds_period_us) == 0;
    if (find_due(s, VPMS_SENSOR_DS, t_us)) {
        s->ds = s->ds_q[s->ring[VPMS_SENSOR_DS].head];
        ring_pop(&s->ring[VPMS_SENSOR_DS]);
        s->have_ds = 1;
    } else if (ds_expected) {
        s->health[VPMS_SENSOR_DS].missing++;
    }

    int ns_ok = s->have_ns && (double)(t_us - s->ns.t_us) * 1e-6 <= s->cfg.ns.max_age_s;
    if (!ns_ok) {
        s->health[VPMS_SENSOR_NS].missing++;
        if (s->have_ds) {
            s->health[VPMS_SENSOR_DS].rejected_gate++; /* nothing to compare it with */
        }
        return;
    }
    double r_n[3], a_ns[3][3];
    ns_at(s, t_us, r_n, a_ns);
    double h[3][N_MAX], l1[3][3], z[3], dx[N_MAX];
    int gated = 0;

    /* IMU1 attitude from the NS (beyond the paper, see vpms_ns_spec_t). */
    if (s->cfg.use_imu1 && !s->filt[VPMS_IMU1].bad && s->ns_fresh &&
        s->cfg.ns.attitude_sigma_rad > 0.0) {
        vpms_status_t st = attitude_update(s, &s->filt[VPMS_IMU1]);
        if (st != VPMS_OK) {
            *worst = st;
        }
    }
    s->ns_fresh = 0;

    /* IMU1: z = R_M1 - (R_N + A_NS (R_K1 - dR_IS)) */
    double r_k1c[3];
    vpms_v3_copy(s->cfg.r_k1_ns_m, r_k1c);
    if (s->cfg.use_imu1 && !s->filt[VPMS_IMU1].bad) {
        filt_t *f = &s->filt[VPMS_IMU1];
        double r1[3];
        vpms_v3_copy(s->mech[VPMS_IMU1].r_ecef, r1);
        vpms_status_t st = vpms_em_innovation_imu1(&f->est, r1, r_n, CM3(a_ns), s->cfg.r_k1_ns_m, z);
        if (st == VPMS_OK) {
            st = vpms_em_measurement(&f->model, CM3(a_ns), NULL, h, l1);
        }
        if (st == VPMS_OK) {
            if (closed) {
                memset(dx, 0, sizeof dx);
            } else {
                memcpy(dx, f->dx, sizeof dx);
            }
            st = measure(s, f, z, h, l1, dx, &gated);
        }
        if (st == VPMS_OK && gated) {
            s->health[VPMS_SENSOR_NS].rejected_gate++;
        } else if (st == VPMS_OK && closed) {
            st = feedback(s, VPMS_IMU1, dx);
        } else if (st == VPMS_OK) {
            memcpy(f->dx, dx, sizeof dx);
        }
        if (st != VPMS_OK) {
            *worst = st;
        }
        (void)vpms_em_correct_lever(&f->est, s->cfg.r_k1_ns_m, r_k1c);
        if (!closed) {
            int is = VPMS_EM1_IS;
            for (int k = 0; k < 3; ++k) {
                r_k1c[k] = s->cfg.r_k1_ns_m[k] - f->dx[is + k];
            }
        }
    }

    /* IMU2: z = R_M2 - (R_N + A_NS (R_K2c + R_K1c)) */
    if (!s->have_ds) {
        return;
    }
    filt_t *f2 = &s->filt[VPMS_IMU2];
    if (f2->bad) {
        s->health[VPMS_SENSOR_DS].rejected_gate++; /* no working filter to take it */
        return;
    }
    double r_k2c[3];
    vpms_status_t st = vpms_em_innovation_imu2(&f2->est, s->mech[VPMS_IMU2].r_ecef, r_n, CM3(a_ns),
                                               s->ds.r_k2_ns_m, r_k1c, z, r_k2c);
    if (st == VPMS_OK) {
        st = vpms_em_measurement(&f2->model, CM3(a_ns), r_k2c, h, l1);
    }
    if (st == VPMS_OK) {
        if (closed) {
            memset(dx, 0, sizeof dx);
        } else {
            memcpy(dx, f2->dx, sizeof dx);
        }
        st = measure(s, f2, z, h, l1, dx, &gated);
    }
    if (st == VPMS_OK && gated) {
        s->health[VPMS_SENSOR_DS].rejected_gate++;
    } else if (st == VPMS_OK) {
        if (closed) {
            st = feedback(s, VPMS_IMU2, dx);
        } else {
            memcpy(f2->dx, dx, sizeof dx);
        }
    }
    /* every DS sample taken at this epoch ends in exactly one counter */
    if (st == VPMS_OK && !gated) {
        s->health[VPMS_SENSOR_DS].accepted++;
    } else if (st != VPMS_OK) {
        s->health[VPMS_SENSOR_DS].rejected_range++; /* could not be processed */
        *worst = st;
    }
}

/*
 * Open loop: the navigation part of the estimate, carried from the last Kalman
 * epoch to the current tick by eq. 5.1 (Euler, one IMU tick): the
 * uncorrected mechanisation drifts by metres per second within minutes, and
 * an estimate held for a whole filter step would leave a 100 Hz sawtooth in
 * the corrected outputs.
 */
/* Open loop: the estimated errors of the IMU's current sample, eq. 5.1's
 * sys + stoc + dK * raw for gyro and accelerometer (body axes). */
static void open_sensor_err(const struct vpms_sys *s, int which, double dw[3], double dn[3])
{
    const filt_t *f = &s->filt[which];
    const vpms_mech_t *m = &s->mech[which];
    double wc[3], nc[3];
    if (vpms_em_correct_imu(&f->open_est, m->omega_body, m->n_body, wc, nc) != VPMS_OK) {
        vpms_v3_zero(dw);
        vpms_v3_zero(dn);
        return;
    }
    vpms_v3_sub(m->omega_body, wc, dw);
    vpms_v3_sub(m->n_body, nc, dn);
}

static void propagate_nav_dx(struct vpms_sys *s, int which)
{
    filt_t *f = &s->filt[which];
    const vpms_mech_t *m = &s->mech[which];
    const double T = m->dt_s;
    double *th = &f->nav_dx[VPMS_EM_THETA], *du = &f->nav_dx[VPMS_EM_DU], *dr = &f->nav_dx[VPMS_EM_DR];
    double u[3], dw[3], dn[3], adw[3], adn[3], f_e[3], c1[3], c2[3], c3[3], ir[3];
    vpms_geo_earth_rate_ecef(u);
    open_sensor_err(s, which, dw, dn);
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

/* ---- outputs ----------------------------------------------------------------- */

/* Navigation solution of one IMU as corrected: closed loop it is the
 * mechanisation; open loop eq. 7.9 applies the estimate. */
typedef struct {
    double a[3][3];
    double r[3], u[3], du[3];
} nav_t;

static void nav_of(const struct vpms_sys *s, int which, nav_t *nv)
{
    const vpms_mech_t *m = &s->mech[which];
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
    open_sensor_err(s, which, dw, dn);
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

/* Base (IMU1) solution; without IMU1 the NS stands in (eq. 8.2 with A_NS).
 * @return 0 when there is no base yet (no IMU1 and no usable NS sample). */
static int base_of(const struct vpms_sys *s, int64_t t_us, nav_t *nv)
{
    if (s->cfg.use_imu1) {
        nav_of(s, VPMS_IMU1, nv);
        return 1;
    }
    memset(nv, 0, sizeof *nv);
    if (!s->have_ns || (double)(t_us - s->ns.t_us) * 1e-6 > s->cfg.ns.max_age_s) {
        vpms_m3_identity(nv->a);
        return 0;
    }
    double r_n[3], lever[3];
    ns_at(s, t_us, r_n, nv->a);
    vpms_m3_mul_v(CM3(nv->a), s->cfg.r_k1_ns_m, lever);
    vpms_v3_add(r_n, lever, nv->r);
    vpms_v3_copy(s->ns.u_ecef_mps, nv->u);
    return 1;
}

/* Output covariances from both filters (treated as independent): one 15-state
 * block per filter (theta, dU, dR, accelerometer systematic and Markov). */
static void refresh_output_cov(struct vpms_sys *s, const nav_t *b, const nav_t *t)
{
    double p[VPMS_N_IMU][COV_BLK][COV_BLK];
    memset(p, 0, sizeof p);
    for (int w = 0; w < VPMS_N_IMU; ++w) {
        if (w == VPMS_IMU1 && !s->cfg.use_imu1) {
            continue;
        }
        const int sys = (w == VPMS_IMU1) ? VPMS_EM1_ACC_SYS : VPMS_EM2_ACC_SYS;
        const int stoc = (w == VPMS_IMU1) ? VPMS_EM1_ACC_STOC : VPMS_EM2_ACC_STOC;
        /* ascending internal indices (cov_block): the Markov states precede
         * the constants */
        const int idx[COV_BLK] = {0, 1, 2, 3, 4, 5, 6, 7, 8,
                                  stoc, stoc + 1, stoc + 2, sys, sys + 1, sys + 2};
        cov_block(&s->filt[w].ud, idx, COV_BLK, p[w]);
    }
    if (!s->cfg.use_imu1) {
        /* the NS as base: its position noise and attitude sigma (its velocity
         * error is not specified, so the velocity sigma leaves it out) */
        const double va = s->cfg.ns.attitude_sigma_rad * s->cfg.ns.attitude_sigma_rad;
        const double vr = s->cfg.ns.position_sigma_m * s->cfg.ns.position_sigma_m;
        for (int k = 0; k < 3; ++k) {
            p[VPMS_IMU1][VPMS_EM_THETA + k][VPMS_EM_THETA + k] = va;
            p[VPMS_IMU1][VPMS_EM_DR + k][VPMS_EM_DR + k] = vr;
        }
    }
    /* d = A1^T (R2 - R1): dd = A1^T (dR2 - dR1 - [D x] theta1), D = R2 - R1
     * (A1_C^T = A1^T (E + K_theta1)); v likewise with U. J (6x9) in ECS over
     * the first 9 states of each filter, then rotated into body1. */
    double dpos[3], dvel[3], kd[3][3], kv[3][3];
    vpms_v3_sub(t->r, b->r, dpos);
    vpms_v3_sub(t->u, b->u, dvel);
    vpms_m3_skew(dpos, kd);
    vpms_m3_skew(dvel, kv);
    double j1[6][9], j2[6][9];
    memset(j1, 0, sizeof j1);
    memset(j2, 0, sizeof j2);
    for (int r = 0; r < 3; ++r) {
        j2[r][6 + r] = 1.0;
        j2[3 + r][3 + r] = 1.0;
        j1[r][6 + r] = -1.0;
        j1[3 + r][3 + r] = -1.0;
        for (int c = 0; c < 3; ++c) {
            j1[r][c] = -kd[r][c];
            j1[3 + r][c] = -kv[r][c];
        }
    }
    double cov_e[6][6], jp1[6][9], jp2[6][9];
    for (int a = 0; a < 6; ++a) {
        for (int j = 0; j < 9; ++j) {
            double s1 = 0.0, s2 = 0.0;
            for (int i = 0; i < 9; ++i) {
                s1 += j1[a][i] * p[VPMS_IMU1][i][j];
                s2 += j2[a][i] * p[VPMS_IMU2][i][j];
            }
            jp1[a][j] = s1;
            jp2[a][j] = s2;
        }
    }
    for (int a = 0; a < 6; ++a) {
        for (int bb = 0; bb < 6; ++bb) {
            double sum = 0.0;
            for (int j = 0; j < 9; ++j) {
                sum += jp1[a][j] * j1[bb][j] + jp2[a][j] * j2[bb][j];
            }
            cov_e[a][bb] = sum;
        }
    }
    /* rotate: C = blkdiag(A1^T, A1^T) cov_e blkdiag(A1, A1) */
    for (int a = 0; a < 6; ++a) {
        for (int bb = 0; bb < 6; ++bb) {
            double sum = 0.0;
            for (int i = 0; i < 3; ++i) {
                for (int j = 0; j < 3; ++j) {
                    sum += b->a[i][a % 3] * cov_e[(a / 3) * 3 + i][(bb / 3) * 3 + j] * b->a[j][bb % 3];
                }
            }
            s->dispvel_cov[a][bb] = sum;
        }
    }
    /* acceleration: dU' = A dn + [f x] theta per IMU (accelerometer
     * systematic + Markov, tilt), rotated into body1; the diagonal only. */
    /* the accelerometers' white noise goes straight into U' (per-sample
     * variance = density^2 x rate), both IMUs, isotropic */
    double white = 0.0;
    for (int w = 0; w < VPMS_N_IMU; ++w) {
        if (w == VPMS_IMU2 || s->cfg.use_imu1) {
            const double d = s->cfg.imu[w].acc_vrw_mps2_rthz;
            white += d * d * (double)s->cfg.imu_rate_hz;
        }
    }
    for (int k = 0; k < 3; ++k) {
        s->acc_var[k] = white;
    }
    for (int w = 0; w < VPMS_N_IMU; ++w) {
        if (w == VPMS_IMU1 && !s->cfg.use_imu1) {
            continue;
        }
        const vpms_mech_t *m = &s->mech[w];
        double fe[3], kf[3][3], jj[3][COV_BLK], jb[3][COV_BLK];
        vpms_m3_mul_v(CM3(m->a_body_to_ecef), m->n_body, fe);
        vpms_m3_skew(fe, kf);
        memset(jj, 0, sizeof jj);
        for (int r = 0; r < 3; ++r) { /* columns: theta, (dU, dR: 0), Markov, systematic */
            for (int c = 0; c < 3; ++c) {
                jj[r][c] = kf[r][c];
                jj[r][9 + c] = m->a_body_to_ecef[r][c];
                jj[r][12 + c] = m->a_body_to_ecef[r][c];
            }
        }
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < COV_BLK; ++c) {
                jb[r][c] = b->a[0][r] * jj[0][c] + b->a[1][r] * jj[1][c] + b->a[2][r] * jj[2][c];
            }
        }
        for (int r = 0; r < 3; ++r) {
            double sum = 0.0;
            for (int i = 0; i < COV_BLK; ++i) {
                double pj = 0.0;
                for (int j = 0; j < COV_BLK; ++j) {
                    pj += p[w][i][j] * jb[r][j];
                }
                sum += jb[r][i] * pj;
            }
            s->acc_var[r] += sum;
        }
    }
}

static void fill_report(const struct vpms_sys *s, int which, vpms_filter_report_t *rep)
{
    const filt_t *f = &s->filt[which];
    double d[N_MAX];
    memset(rep, 0, sizeof *rep);
    if (which == VPMS_IMU1 && !s->cfg.use_imu1) {
        return;
    }
    (void)vpms_ud_cov_diag(&f->ud, d);
    const int i1 = (which == VPMS_IMU1);
    const int gs = i1 ? VPMS_EM1_GYRO_SYS : VPMS_EM2_GYRO_SYS;
    const int as = i1 ? VPMS_EM1_ACC_SYS : VPMS_EM2_ACC_SYS;
    const int gm = i1 ? VPMS_EM1_GYRO_STOC : VPMS_EM2_GYRO_STOC;
    const int am = i1 ? VPMS_EM1_ACC_STOC : VPMS_EM2_ACC_STOC;
    const int gk = i1 ? VPMS_EM1_GYRO_SCALE : VPMS_EM2_GYRO_SCALE;
    const int ak = i1 ? VPMS_EM1_ACC_SCALE : VPMS_EM2_ACC_SCALE;
    const int xs = i1 ? VPMS_EM1_IS : VPMS_EM2_DS_SYS;
    const int open = (s->cfg.correction == VPMS_OPEN_LOOP);
    for (int k = 0; k < 3; ++k) {
        if (open) {
            rep->gyro_sys_rad_s[k] = f->dx[gs + k];
            rep->acc_sys_mps2[k] = f->dx[as + k];
            rep->gyro_stoc_rad_s[k] = f->dx[gm + k];
            rep->acc_stoc_mps2[k] = f->dx[am + k];
            rep->gyro_scale[k] = f->dx[gk + k];
            rep->acc_scale[k] = f->dx[ak + k];
            rep->extra_sys_m[k] = f->dx[xs + k];
        } else {
            rep->gyro_sys_rad_s[k] = f->est.gyro_sys_rad_s[k];
            rep->acc_sys_mps2[k] = f->est.acc_sys_mps2[k];
            rep->gyro_stoc_rad_s[k] = f->est.gyro_stoc_rad_s[k];
            rep->acc_stoc_mps2[k] = f->est.acc_stoc_mps2[k];
            rep->gyro_scale[k] = f->est.gyro_dk[k][k];
            rep->acc_scale[k] = f->est.acc_dk[k][k];
            rep->extra_sys_m[k] = i1 ? f->est.is_sys_m[k] : f->est.ds_sys_m[k];
        }
        rep->gyro_sys_sigma[k] = sqrt(d[gs + k]);
        rep->acc_sys_sigma[k] = sqrt(d[as + k]);
        rep->extra_sys_sigma[k] = sqrt(d[xs + k]);
        rep->theta_sigma_rad[k] = sqrt(d[VPMS_EM_THETA + k]);
        rep->vel_sigma_mps[k] = sqrt(d[VPMS_EM_DU + k]);
        rep->pos_sigma_m[k] = sqrt(d[VPMS_EM_DR + k]);
        rep->innovation_m[k] = f->innov[k];
        rep->ins_pos_err_m[k] = open ? f->nav_dx[VPMS_EM_DR + k] : f->last_dr[k];
        rep->nis[k] = f->nis[k];
    }
}

/* ---- step -------------------------------------------------------------------- */

vpms_status_t vpms_step(vpms_t *sys, vpms_output_t *out)
{
    if (sys == NULL) {
        return VPMS_E_NULL;
    }
    struct vpms_sys *s = priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    const uint64_t k = s->tick;
    const int64_t t_us = tick_time_us(s, k);
    vpms_status_t worst = VPMS_OK;

    for (int i = 0; i < VPMS_N_IMU; ++i) {
        if (i == VPMS_IMU1 && !s->cfg.use_imu1) {
            continue;
        }
        double w[3], f[3];
        imu_sample_for_tick(s, i, t_us, w, f);
        filt_t *fl = &s->filt[i];
        /* the stationary stand-in before the first sample is already error-free */
        if (s->cfg.correction == VPMS_CLOSED_LOOP && s->have_held[i]) {
            (void)vpms_em_correct_imu(&fl->est, w, f, w, f);
        }
        vpms_mech_t *m = &s->mech[i];
        vpms_status_t st = vpms_mech_step(m, w, f);
        if (st != VPMS_OK) {
            worst = st;
        }
        if (k > 0u) {
            (void)vpms_em_accum_add(&fl->acc, CM3(m->a_body_to_ecef), m->omega_body, m->n_body, m->r_ecef);
        }
    }
    ns_for_tick(s, t_us);

    int updated = 0;
    const int open = (s->cfg.correction == VPMS_OPEN_LOOP);
    if (k % s->cfg.filter_divisor == 0u) {
        filter_epoch(s, t_us, k > 0u, &worst);
        updated = 1;
        for (int i = 0; i < VPMS_N_IMU && open; ++i) {
            filt_t *f = &s->filt[i];
            memcpy(f->nav_dx, f->dx, sizeof f->nav_dx);
            if (vpms_em_estimates_init(&f->open_est, &f->model) == VPMS_OK) {
                (void)vpms_em_apply_correction(&f->open_est, f->dx);
            }
        }
        for (int i = 0; i < VPMS_N_IMU; ++i) {
            size_t bad_index = 0;
            if ((i == VPMS_IMU2 || s->cfg.use_imu1) && !s->filt[i].bad &&
                vpms_ud_check(&s->filt[i].ud, &bad_index) != VPMS_OK) {
                s->filt[i].bad = 1;
            }
        }
    }
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        if (s->filt[i].bad) {
            worst = VPMS_E_NOT_POSDEF; /* every tick, not only at epochs */
        }
    }

    if (open && !updated) {
        for (int i = 0; i < VPMS_N_IMU; ++i) {
            if (i == VPMS_IMU2 || s->cfg.use_imu1) {
                propagate_nav_dx(s, i);
            }
        }
    }
    nav_t b, t;
    const int have_base = base_of(s, t_us, &b);
    nav_of(s, VPMS_IMU2, &t);
    if (updated && have_base) {
        refresh_output_cov(s, &b, &t);
        for (int i = 0; i < VPMS_N_IMU; ++i) {
            fill_report(s, i, &s->report[i]);
        }
    }
    double d_e[3], disp[3], dyn[3];
    vpms_v3_sub(t.r, b.r, d_e);
    vpms_m3_tmul_v(CM3(b.a), d_e, disp);
    if (have_base) {
        (void)vpms_hp2_step(&s->hp, disp, dyn);
    } else {
        /* no base yet: nothing to report, and the high-pass must not take a
         * meaningless first sample as its steady state */
        memset(&b, 0, sizeof b);
        memset(&t, 0, sizeof t);
        vpms_m3_identity(b.a);
        vpms_v3_zero(disp);
        vpms_v3_zero(dyn);
    }
    s->tick = k + 1u;

    if (out != NULL) {
        double v_e[3], a_e[3];
        out->t_us = t_us;
        out->tick = k;
        out->filter_updated = updated;
        vpms_v3_copy(disp, out->disp_body1_m);
        vpms_v3_copy(dyn, out->dyn_disp_body1_m);
        vpms_v3_sub(t.u, b.u, v_e);
        vpms_m3_tmul_v(CM3(b.a), v_e, out->vel_body1_mps);
        vpms_v3_sub(t.du, b.du, a_e);
        vpms_m3_tmul_v(CM3(b.a), a_e, out->acc_body1_mps2);
        memcpy(out->dispvel_cov, s->dispvel_cov, sizeof out->dispvel_cov);
        for (int i = 0; i < 3; ++i) {
            out->disp_sigma_m[i] = sqrt(s->dispvel_cov[i][i]);
            out->vel_sigma_mps[i] = sqrt(s->dispvel_cov[3 + i][3 + i]);
            out->acc_sigma_mps2[i] = sqrt(s->acc_var[i]);
        }
        memcpy(out->filter, s->report, sizeof out->filter);
        memcpy(out->health, s->health, sizeof out->health);
    }
    return worst;
}

/* ---- HAL --------------------------------------------------------------------- */

vpms_status_t vpms_run_tick(vpms_t *sys, const vpms_hal_t *hal, vpms_output_t *out)
{
    if (sys == NULL || hal == NULL) {
        return VPMS_E_NULL;
    }
    struct vpms_sys *s = priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    const int64_t due = tick_time_us(s, s->tick) + (s->period_us - s->period_us / 2) - 1;
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        vpms_imu_sample_t smp;
        if (i == VPMS_IMU1 && !s->cfg.use_imu1) {
            continue;
        }
        for (uint32_t n = 0; hal->read_imu != NULL && n < VPMS_QUEUE_LEN; ++n) {
            const vpms_status_t rs = hal->read_imu(hal->ctx, i, due, &smp);
            if (rs == VPMS_E_FORMAT) {
                continue; /* dropped (and counted) by the port: read on */
            }
            if (rs != VPMS_OK) {
                break;
            }
            (void)vpms_push_imu(sys, i, &smp);
        }
    }
    vpms_ds_sample_t ds;
    for (uint32_t n = 0; hal->read_ds != NULL && n < VPMS_QUEUE_LEN; ++n) {
        const vpms_status_t rs = hal->read_ds(hal->ctx, due, &ds);
        if (rs == VPMS_E_FORMAT) {
            continue;
        }
        if (rs != VPMS_OK) {
            break;
        }
        (void)vpms_push_ds(sys, &ds);
    }
    vpms_ns_sample_t ns;
    for (uint32_t n = 0; hal->read_ns != NULL && n < VPMS_QUEUE_LEN; ++n) {
        const vpms_status_t rs = hal->read_ns(hal->ctx, due, &ns);
        if (rs == VPMS_E_FORMAT) {
            continue;
        }
        if (rs != VPMS_OK) {
            break;
        }
        (void)vpms_push_ns(sys, &ns);
    }
    vpms_status_t st = vpms_step(sys, out);
    if (hal->publish != NULL && out != NULL) {
        hal->publish(hal->ctx, out);
    }
    return st;
}
