/*
 * The fixed tick (1 kHz by default): each IMU's sample of the tick, corrected
 * by the sensor-error estimates (closed loop), drives its mechanisation (eq.
 * 4.1); every filter_divisor ticks a Kalman epoch is captured (sys_filter.c)
 * and run, at once (vpms_step) or by the filter task (vpms_epoch), its
 * corrections applied at a tick boundary; then the outputs. vpms_run_tick
 * polls a HAL port for the samples first.
 */
#include <string.h>

#include "sys.h"
#include "vpms/hal.h"

/* The tick. inline_epoch: vpms_step (the epoch runs and is applied at its own
 * tick); else vpms_tick (it runs in vpms_epoch and is applied D ticks later). */
static vpms_status_t tick(struct vpms_sys *s, vpms_output_t *out, int inline_epoch)
{
    const uint64_t k = s->tick;
    const int64_t t_us = sys_tick_time_us(s, k);
    vpms_status_t worst = VPMS_OK;

    for (int i = 0; i < VPMS_N_IMU; ++i) {
        if (!sys_has_imu(s, i)) {
            continue;
        }
        double w[3], f[3];
        sys_imu_sample_for_tick(s, i, t_us, w, f);
        filt_t *fl = &s->filt[i];
        /* the stationary stand-in before the first sample is already error-free */
        if (s->cfg.correction == VPMS_CLOSED_LOOP && s->have_held[i]) {
            (void)vpms_em_correct_imu(&s->est_rt[i], w, f, w, f);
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
    if (s->cfg.use_imu1) {
        sys_m1_hist_record(s, k);
    }
    sys_ns_for_tick(s, t_us);

    int updated = 0;
    if (!inline_epoch && s->ep.state != EPOCH_IDLE && k >= s->apply_tick) {
        if (s->ep.state == EPOCH_DONE) {
            sys_epoch_apply(s, k, 0, &worst);
            updated = 1;
        } else if (k == s->apply_tick) {
            s->sched.epochs_late++; /* applied when done */
        }
    }
    if (k % s->cfg.filter_divisor == 0u) {
        if (s->ep.state != EPOCH_IDLE) {
            s->sched.epochs_skipped++; /* the interval joins the next epoch's */
        } else {
            sys_epoch_capture(s, k, t_us);
            if (inline_epoch) {
                sys_epoch_run(s);
                sys_epoch_apply(s, k, 1, &worst);
                updated = 1;
            } else {
                const uint32_t d = s->cfg.epoch_apply_ticks;
                s->apply_tick = k + (d > 0u ? d : (s->cfg.filter_divisor > 1u ? s->cfg.filter_divisor / 2u : 1u));
            }
        }
    }
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        if (s->bad_rt[i]) {
            worst = VPMS_E_NOT_POSDEF; /* every tick, not only at epochs */
        }
    }
    if (s->cfg.correction == VPMS_OPEN_LOOP && !updated) {
        for (int i = 0; i < VPMS_N_IMU; ++i) {
            if (sys_has_imu(s, i)) {
                sys_propagate_nav_dx(s, i);
            }
        }
    }
    double dyn[3];
    int dyn_valid = 0;
    sys_outputs(s, k, t_us, updated, out, dyn, &dyn_valid);
    sys_modal_feed(s, dyn, dyn_valid);
    sys_modal_tick(s, out, inline_epoch);
    s->tick = k + 1u;
    return worst;
}

vpms_status_t vpms_step(vpms_t *sys, vpms_output_t *out)
{
    if (sys == NULL) {
        return VPMS_E_NULL;
    }
    struct vpms_sys *s = sys_priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    return tick(s, out, 1);
}

vpms_status_t vpms_tick(vpms_t *sys, vpms_output_t *out)
{
    if (sys == NULL) {
        return VPMS_E_NULL;
    }
    struct vpms_sys *s = sys_priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    if (s->cfg.correction != VPMS_CLOSED_LOOP) {
        return VPMS_E_CONFIG;
    }
    return tick(s, out, 0);
}

vpms_status_t vpms_epoch(vpms_t *sys)
{
    if (sys == NULL) {
        return VPMS_E_NULL;
    }
    struct vpms_sys *s = sys_priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    if (s->cfg.correction != VPMS_CLOSED_LOOP) {
        return VPMS_E_CONFIG;
    }
    if (s->ep.state == EPOCH_PENDING) {
        sys_epoch_run(s);
    }
    sys_modal_epoch(s);
    return VPMS_OK;
}

/* Read and push every due sample of each sensor (bounded: at most
 * VPMS_QUEUE_LEN per sensor). */
static void poll(vpms_t *sys, const struct vpms_sys *s, const vpms_hal_t *hal)
{
    const int64_t due = sys_tick_time_us(s, s->tick) + (s->period_us - s->period_us / 2) - 1;
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        vpms_imu_sample_t smp;
        if (!sys_has_imu(s, i)) {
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
}

static vpms_status_t run_tick(vpms_t *sys, const vpms_hal_t *hal, vpms_output_t *out, int split)
{
    if (sys == NULL || hal == NULL) {
        return VPMS_E_NULL;
    }
    const struct vpms_sys *s = sys_cpriv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    poll(sys, s, hal);
    vpms_status_t st = split ? vpms_tick(sys, out) : vpms_step(sys, out);
    if (hal->publish != NULL && out != NULL) {
        hal->publish(hal->ctx, out);
    }
    return st;
}

vpms_status_t vpms_run_tick(vpms_t *sys, const vpms_hal_t *hal, vpms_output_t *out)
{
    return run_tick(sys, hal, out, 0);
}

vpms_status_t vpms_run_tick_split(vpms_t *sys, const vpms_hal_t *hal, vpms_output_t *out)
{
    return run_tick(sys, hal, out, 1);
}
