/* Scenario -> LCM streamer, paced in (scaled) real time. */
#include "lcm/lcm_stream.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#ifdef __linux__
#include <sys/prctl.h>
#endif

void vlcm_stream_config_default(vlcm_stream_config_t *c)
{
    if (c == NULL) {
        return;
    }
    memset(c, 0, sizeof *c);
    c->preset = &sim_preset_paper;
    c->seed = 1u;
    c->duration_s = 30.0;
    c->hp_corner_hz = 0.1;
    c->speed = 1.0;
    c->truth = 1;
    c->prefix = "VPMS_";
}

static int period_of(uint32_t rate_hz, int64_t *period)
{
    if (rate_hz == 0u || 1000000u % rate_hz != 0u) {
        return 0;
    }
    *period = (int64_t)(1000000u / rate_hz);
    return 1;
}

vpms_status_t vlcm_stream_init(vlcm_stream_t *s, const vlcm_stream_config_t *c)
{
    if (s == NULL || c == NULL || c->preset == NULL) {
        return VPMS_E_NULL;
    }
    const sim_preset_t *p = c->preset;
    int64_t per[VLCM_N_SENSORS];
    if (!period_of(p->imu_rate_hz, &per[VLCM_IMU1]) || !period_of(p->ds_rate_hz, &per[VLCM_DS]) ||
        !period_of(p->ns_rate_hz, &per[VLCM_NS]) || !(c->duration_s > 0.0 && c->duration_s <= 1e6) ||
        !(c->speed >= 0.0) || !isfinite(c->speed)) {
        return VPMS_E_CONFIG;
    }
    per[VLCM_IMU2] = per[VLCM_IMU1];
    memset(s, 0, sizeof *s);
    s->cfg = *c;
    const vpms_status_t st =
        sim_scenario_init(&s->sc, p, c->seed, c->hp_corner_hz, (double)p->imu_rate_hz);
    if (st != VPMS_OK) {
        return st;
    }
    vlcm_channels_default(&s->ch, c->prefix);
    snprintf(s->truth_ch, sizeof s->truth_ch, "%sTRUTH", c->prefix != NULL ? c->prefix : "VPMS_");
    s->tick_us = per[VLCM_IMU1];
    s->n_ticks = (int64_t)llround(c->duration_s * (double)p->imu_rate_hz);
    s->end_us = s->n_ticks * s->tick_us;
    for (int k = 0; k < VLCM_N_SENSORS; ++k) {
        s->period_us[k] = per[k];
    }
    return VPMS_OK;
}

static void count(vlcm_stream_t *s, int k, int rc)
{
    if (rc == 0) {
        ++s->res.sent[k];
    } else {
        ++s->res.publish_errors;
    }
}

vpms_status_t vlcm_stream_tick(vlcm_stream_t *s, lcm_t *lcm)
{
    if (s == NULL || lcm == NULL) {
        return VPMS_E_NULL;
    }
    if (s->k > s->n_ticks) {
        return VPMS_E_EMPTY;
    }
    const int64_t t_k = s->k * s->tick_us;
    /* the samples vpms_run_tick asks for at this tick (see vpms_run_tick) */
    const int64_t due = t_k + (s->tick_us - s->tick_us / 2) - 1;
    for (int k = 0; k < VLCM_N_SENSORS; ++k) {
        for (;;) {
            const int64_t t = s->next_i[k] * s->period_us[k];
            if (t > due || t > s->end_us) {
                break;
            }
            const int64_t seq = s->next_i[k];
            vpms_status_t st;
            if (k == VLCM_IMU1 || k == VLCM_IMU2) {
                vpms_imu_sample_t smp;
                vpms_imu_msg_t m;
                st = sim_imu_sample(&s->sc, k, t, &smp);
                if (st == VPMS_OK) {
                    vlcm_imu_to_msg(&smp, k, seq, &m);
                    count(s, k, vpms_imu_msg_t_publish(lcm, s->ch.name[k], &m));
                }
            } else if (k == VLCM_DS) {
                vpms_ds_sample_t smp;
                vpms_ds_msg_t m;
                st = sim_ds_sample(&s->sc, t, &smp);
                if (st == VPMS_OK) {
                    vlcm_ds_to_msg(&smp, seq, &m);
                    count(s, k, vpms_ds_msg_t_publish(lcm, s->ch.name[k], &m));
                }
            } else {
                vpms_ns_sample_t smp;
                vpms_ns_msg_t m;
                st = sim_ns_sample(&s->sc, t, &smp);
                if (st == VPMS_OK) {
                    vlcm_ns_to_msg(&smp, seq, &m);
                    count(s, k, vpms_ns_msg_t_publish(lcm, s->ch.name[k], &m));
                }
            }
            if (st != VPMS_OK) {
                return st;
            }
            ++s->next_i[k];
        }
    }
    sim_truth_t tr;
    const vpms_status_t st = sim_truth_tick(&s->sc, t_k, &tr);
    if (st != VPMS_OK) {
        return st;
    }
    if (s->cfg.truth) {
        vpms_truth_msg_t m;
        memset(&m, 0, sizeof m);
        m.t_us = tr.t_us;
        m.seq = s->k;
        memcpy(m.disp_body1_m, tr.disp_body1_m, sizeof m.disp_body1_m);
        memcpy(m.vel_body1_mps, tr.vel_body1_mps, sizeof m.vel_body1_mps);
        memcpy(m.acc_body1_mps2, tr.acc_body1_mps2, sizeof m.acc_body1_mps2);
        memcpy(m.dyn_disp_body1_m, tr.dyn_disp_body1_m, sizeof m.dyn_disp_body1_m);
        memcpy(m.r_k1_ns_m, tr.r_k1_ns_m, sizeof m.r_k1_ns_m);
        memcpy(m.r_k2_ns_m, tr.r_k2_ns_m, sizeof m.r_k2_ns_m);
        for (int i = 0; i < VPMS_N_IMU; ++i) {
            memcpy(m.gyro_sys_rad_s[i], s->sc.imu_err[i].gyro_sys, sizeof m.gyro_sys_rad_s[i]);
            memcpy(m.acc_sys_mps2[i], s->sc.imu_err[i].acc_sys, sizeof m.acc_sys_mps2[i]);
        }
        count(s, VLCM_STREAM_TRUTH, vpms_truth_msg_t_publish(lcm, s->truth_ch, &m));
    }
    ++s->k;
    ++s->res.ticks;
    return VPMS_OK;
}

static int64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void sleep_until_ns(int64_t t_ns)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(t_ns / 1000000000);
    ts.tv_nsec = (long)(t_ns % 1000000000);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}

vpms_status_t vlcm_stream_run(lcm_t *lcm, const vlcm_stream_config_t *c, vlcm_stream_result_t *r)
{
    static vlcm_stream_t s; /* holds a scenario: large; not reentrant */
    if (lcm == NULL || c == NULL || r == NULL) {
        return VPMS_E_NULL;
    }
    vpms_status_t st = vlcm_stream_init(&s, c);
    if (st != VPMS_OK) {
        return st;
    }
#ifdef PR_SET_TIMERSLACK
    /* sleeps of ~100 us at 10x: the default 50 us timer slack would halve the pace */
    (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
#endif
    const int64_t start = mono_ns();
    /* After a stall (the sender was descheduled) catch up at twice the pace,
     * not in one burst: a burst overflows the receiver's socket buffer. */
    const int64_t min_gap_ns =
        c->speed > 0.0 ? (int64_t)llround((double)s.tick_us * 1e3 / c->speed / 2.0) : 0;
    int64_t last_ns = start - min_gap_ns;
    for (;;) {
        const int64_t t_k_us = s.k * s.tick_us;
        if (s.k > s.n_ticks) {
            break;
        }
        if (c->speed > 0.0) {
            int64_t at = start + (int64_t)llround((double)t_k_us * 1e3 / c->speed);
            const int64_t now = mono_ns();
            if ((now - at) / 1000 > s.res.max_lag_us) {
                s.res.max_lag_us = (now - at) / 1000;
            }
            if (at < last_ns + min_gap_ns) {
                at = last_ns + min_gap_ns;
            }
            if (now < at) {
                sleep_until_ns(at);
            }
            last_ns = mono_ns();
        }
        st = vlcm_stream_tick(&s, lcm);
        if (st != VPMS_OK) {
            break;
        }
        if (c->progress && t_k_us % 10000000 == 0) {
            fprintf(stderr, "vpms-sim --lcm: t = %.0f / %.0f s\n", (double)t_k_us * 1e-6,
                    c->duration_s);
        }
    }
    s.res.wall_s = (double)(mono_ns() - start) * 1e-9;
    *r = s.res;
    return (st == VPMS_E_EMPTY || st == VPMS_OK) ? VPMS_OK : st;
}
