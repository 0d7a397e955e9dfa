/*
 * The fixed tick (1 kHz by default): each IMU's sample of the tick, corrected
 * by the sensor-error estimates (closed loop), drives its mechanisation (eq.
 * 4.1); every filter_divisor ticks the Kalman epoch runs (sys_filter.c); then
 * the outputs. vpms_run_tick polls a HAL port for the samples first.
 */
#include <string.h>

#include "sys.h"
#include "vpms/hal.h"

vpms_status_t vpms_step(vpms_t *sys, vpms_output_t *out)
{
    if (sys == NULL) {
        return VPMS_E_NULL;
    }
    struct vpms_sys *s = sys_priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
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
    if (s->cfg.use_imu1) {
        sys_m1_hist_record(s, k);
    }
    sys_ns_for_tick(s, t_us);

    int updated = 0;
    const int open = (s->cfg.correction == VPMS_OPEN_LOOP);
    if (k % s->cfg.filter_divisor == 0u) {
        sys_filter_epoch(s, t_us, k > 0u, &worst);
        updated = 1;
        if (open) {
            sys_open_loop_after_epoch(s);
        }
    }
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        if (s->filt[i].bad) {
            worst = VPMS_E_NOT_POSDEF; /* every tick, not only at epochs */
        }
    }
    if (open && !updated) {
        for (int i = 0; i < VPMS_N_IMU; ++i) {
            if (sys_has_imu(s, i)) {
                sys_propagate_nav_dx(s, i);
            }
        }
    }
    sys_outputs(s, k, t_us, updated, out);
    s->tick = k + 1u;
    return worst;
}

vpms_status_t vpms_run_tick(vpms_t *sys, const vpms_hal_t *hal, vpms_output_t *out)
{
    if (sys == NULL || hal == NULL) {
        return VPMS_E_NULL;
    }
    struct vpms_sys *s = sys_priv(sys);
    if (s->magic != SYS_MAGIC) {
        return VPMS_E_STATE;
    }
    const int64_t due = sys_tick_time_us(s, s->tick) + (s->period_us - s->period_us / 2) - 1;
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
