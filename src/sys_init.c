/*
 * Set-up: every argument of vpms_init is checked before the caller's object is
 * written; then the mechanisations, filters and high-pass are initialised.
 */
#include <string.h>

#include "sys.h"
#include "vpms/geodesy.h"

/* vpms_t reserves the private state (FreeRTOS StaticTask_t pattern). */
typedef char vpms_size_check[(sizeof(struct vpms_sys) <= sizeof(vpms_t)) ? 1 : -1];
typedef char vpms_size_tight[(sizeof(vpms_t) - sizeof(struct vpms_sys) < 4096u) ? 1 : -1];

static vpms_status_t filt_init(filt_t *f, double *ud_store, size_t ud_len, vpms_em_kind_t kind,
                               const vpms_config_t *cfg, int which)
{
    vpms_status_t st = vpms_em_model_init(&f->model, kind, &cfg->imu[which], &cfg->ds, &cfg->ns,
                                          &cfg->init[which]);
    if (st != VPMS_OK) {
        return st;
    }
    f->kind = kind;
    f->n = (size_t)f->model.n;
    st = vpms_ud_init(&f->ud, ud_store, ud_len, f->n, f->model.p0);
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
    return vpms_v3_isfinite(in->r_ecef_m) && vpms_v3_isfinite(in->u_ecef_mps) && vpms_m3_isfinite(CM3(in->a_body_to_ecef));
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

/* Parenthesised: vpms_init is also the ABI-checking macro of vpms.h. */
vpms_status_t (vpms_init)(vpms_t *sys, const vpms_config_t *cfg, const vpms_nav_init_t *init1,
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
    vpms_mech_config_t mc;
    (void)vpms_mech_config_default(&mc);
    mc.rate_hz = (double)cfg->imu_rate_hz;
    /* The sensor range is checked at push (cfg.imu[].max_*, validated to stay
     * below 90 % of the mechanisation's limits); the mechanisation gets its
     * hard limits, so a corrected in-range sample is never refused there. */
    mc.omega_max_rad_s = VPMS_MECH_OMEGA_LIMIT_RAD_S;
    mc.accel_max_m_s2 = VPMS_MECH_ACCEL_LIMIT_M_S2;
    /* What the parts check themselves (e.g. the gravity model's domain for an
     * initial position), tried on scratch copies first: a failure must leave
     * the caller's object untouched (a running system stays running). */
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        const vpms_nav_init_t *in = (i == VPMS_IMU1) ? init1 : init2;
        if (i == VPMS_IMU1 && !cfg->use_imu1) {
            continue;
        }
        vpms_status_t st;
        { /* one copy at a time: the scopes share their stack */
            vpms_mech_t m_try;
            st = vpms_mech_init(&m_try, &mc, in->r_ecef_m, in->u_ecef_mps, CM3(in->a_body_to_ecef));
        }
        if (st == VPMS_OK) {
            vpms_em_model_t em_try;
            st = vpms_em_model_init(&em_try, (i == VPMS_IMU1) ? VPMS_EM_IMU1 : VPMS_EM_IMU2,
                                    &cfg->imu[i], &cfg->ds, &cfg->ns, &cfg->init[i]);
        }
        if (st != VPMS_OK) {
            return st;
        }
    }
    {
        vpms_hp2_t hp_try;
        vpms_status_t st = vpms_hp2_init(&hp_try, cfg->hp_corner_hz, (double)cfg->imu_rate_hz);
        if (st != VPMS_OK) {
            return st;
        }
    }
    /* Every argument is checked: only now is the caller's object written. (A
     * failure below would be an internal inconsistency; it leaves the object
     * cleared, not half built.) */
    struct vpms_sys *s = sys_priv(sys);
    memset(s, 0, sizeof *s);
    s->cfg = *cfg;
    s->period_us = 1000000 / (int64_t)cfg->imu_rate_hz;
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        const vpms_nav_init_t *in = (i == VPMS_IMU1) ? init1 : init2;
        if (i == VPMS_IMU1 && !cfg->use_imu1) {
            continue;
        }
        vpms_status_t st = vpms_mech_init(&s->mech[i], &mc, in->r_ecef_m, in->u_ecef_mps,
                                          CM3(in->a_body_to_ecef));
        if (st == VPMS_OK) {
            st = (i == VPMS_IMU1)
                     ? filt_init(&s->filt[i], s->ud1, VPMS_UD_PACKED_LEN(VPMS_X1_N), VPMS_EM_IMU1, cfg, i)
                     : filt_init(&s->filt[i], s->ud2, VPMS_UD_PACKED_LEN(VPMS_X2_N), VPMS_EM_IMU2, cfg, i);
        }
        s->est_rt[i] = s->filt[i].est;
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
    s->last_ds_ok_us = cfg->t0_us;
    s->ag[VPMS_IMU1].last_ok_us = cfg->t0_us;
    s->ag[VPMS_IMU2].last_ok_us = cfg->t0_us;
    sys_integrity_handoff(s);
    s->magic = SYS_MAGIC;
    return VPMS_OK;
}

int64_t vpms_next_tick_us(const vpms_t *sys)
{
    if (sys == NULL || sys_cpriv(sys)->magic != SYS_MAGIC) {
        return 0;
    }
    return sys_tick_time_us(sys_cpriv(sys), sys_cpriv(sys)->tick);
}

