/* HAL over LCM: decode, check, sequence-check and queue sensor samples;
 * publish outputs and health. See lcm_port.h for the rules. */
#include "lcm/lcm_port.h"

#include <stdio.h>
#include <string.h>
#include <time.h>

static const char *const k_suffix[7] = {"IMU1", "IMU2", "DS", "NS", "OUTPUT", "HEALTH", "MODES"};

enum { CH_OUTPUT = 4, CH_HEALTH = 5, CH_MODES = 6 };

int64_t vlcm_realtime_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int64_t vlcm_monotonic_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

void vlcm_channels_default(vlcm_channels_t *ch, const char *prefix)
{
    if (ch == NULL) {
        return;
    }
    if (prefix == NULL) {
        prefix = "VPMS_";
    }
    for (int i = 0; i < 7; ++i) {
        snprintf(ch->name[i], sizeof ch->name[i], "%s%s", prefix, k_suffix[i]);
    }
}

/* Decode one sensor message into slot; counts and returns 0 when dropped. */
static int decode_sensor(vlcm_port_t *p, int k, const lcm_recv_buf_t *rbuf, vlcm_slot_t *slot,
                         int64_t *seq)
{
    vlcm_counters_t *n = &p->cnt[k];
    const int len = rbuf->data_size > 0x7fffffffu ? 0x7fffffff : (int)rbuf->data_size;
    if (k == VLCM_IMU1 || k == VLCM_IMU2) {
        vpms_imu_msg_t m;
        if (vpms_imu_msg_t_decode(rbuf->data, 0, len, &m) < 0) {
            ++n->decode_errors;
            return 0;
        }
        if (m.status != 0 || m.sensor_id != k) {
            ++n->status_bad;
            return 0;
        }
        if (!vlcm_imu_msg_finite(&m)) {
            ++n->nonfinite;
            return 0;
        }
        vlcm_imu_from_msg(&m, &slot->s.imu);
        *seq = m.seq;
    } else if (k == VLCM_DS) {
        vpms_ds_msg_t m;
        if (vpms_ds_msg_t_decode(rbuf->data, 0, len, &m) < 0) {
            ++n->decode_errors;
            return 0;
        }
        if (m.status != 0) {
            ++n->status_bad;
            return 0;
        }
        if (!vlcm_ds_msg_finite(&m)) {
            ++n->nonfinite;
            return 0;
        }
        vlcm_ds_from_msg(&m, &slot->s.ds);
        *seq = m.seq;
    } else {
        vpms_ns_msg_t m;
        if (vpms_ns_msg_t_decode(rbuf->data, 0, len, &m) < 0) {
            ++n->decode_errors;
            return 0;
        }
        if (m.status != 0) {
            ++n->status_bad;
            return 0;
        }
        if (!vlcm_ns_msg_finite(&m)) {
            ++n->nonfinite;
            return 0;
        }
        vlcm_ns_from_msg(&m, &slot->s.ns);
        *seq = m.seq;
    }
    return 1;
}

static int64_t slot_t_us(const vlcm_slot_t *s, int k)
{
    return (k == VLCM_DS) ? s->s.ds.t_us : (k == VLCM_NS) ? s->s.ns.t_us : s->s.imu.t_us;
}

static void on_sensor(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    vlcm_sub_ctx_t *c = user;
    vlcm_port_t *p = c->port;
    const int k = c->sensor;
    vlcm_counters_t *n = &p->cnt[k];
    ++n->received;
    ++p->messages;
    p->last_rx_mono_us = vlcm_monotonic_us();
    vlcm_slot_t slot;
    int64_t seq = 0;
    if (!decode_sensor(p, k, rbuf, &slot, &seq)) {
        return;
    }
    if (seq < p->next_seq[k]) {
        ++n->seq_rejected;
        return;
    }
    n->seq_gaps += (uint64_t)(seq - p->next_seq[k]);
    p->next_seq[k] = seq + 1;
    if (p->count[k] >= VLCM_RING) {
        ++n->overflow;
        return;
    }
    slot.recv_utime = rbuf->recv_utime;
    p->ring[k][(p->head[k] + p->count[k]) % VLCM_RING] = slot;
    ++p->count[k];
    const int64_t t = slot_t_us(&slot, k);
    if (!p->seen[k] || t > p->newest_t_us[k]) {
        p->newest_t_us[k] = t;
    }
    p->seen[k] = 1;
}

/* Pop the front sample of sensor k if it is due; 0 when none. */
static const vlcm_slot_t *pop_due(vlcm_port_t *p, int k, int64_t up_to_us)
{
    if (p->count[k] == 0u) {
        return NULL;
    }
    const vlcm_slot_t *s = &p->ring[k][p->head[k]];
    if (slot_t_us(s, k) > up_to_us) {
        return NULL;
    }
    p->head[k] = (p->head[k] + 1u) % VLCM_RING;
    --p->count[k];
    ++p->cnt[k].delivered;
    if (p->n_tick_arrivals < VLCM_MAX_TICK_ARRIVALS) {
        p->tick_arrival_us[p->n_tick_arrivals++] = s->recv_utime;
    }
    return s;
}

static int64_t now_cb(void *ctx)
{
    (void)ctx;
    return vlcm_monotonic_us();
}

static vpms_status_t read_imu_cb(void *ctx, int which, int64_t up_to_us, vpms_imu_sample_t *s)
{
    if (which != VPMS_IMU1 && which != VPMS_IMU2) {
        return VPMS_E_EMPTY;
    }
    const vlcm_slot_t *sl = pop_due(ctx, which, up_to_us);
    if (sl == NULL) {
        return VPMS_E_EMPTY;
    }
    *s = sl->s.imu;
    return VPMS_OK;
}

static vpms_status_t read_ds_cb(void *ctx, int64_t up_to_us, vpms_ds_sample_t *s)
{
    const vlcm_slot_t *sl = pop_due(ctx, VLCM_DS, up_to_us);
    if (sl == NULL) {
        return VPMS_E_EMPTY;
    }
    *s = sl->s.ds;
    return VPMS_OK;
}

static vpms_status_t read_ns_cb(void *ctx, int64_t up_to_us, vpms_ns_sample_t *s)
{
    const vlcm_slot_t *sl = pop_due(ctx, VLCM_NS, up_to_us);
    if (sl == NULL) {
        return VPMS_E_EMPTY;
    }
    *s = sl->s.ns;
    return VPMS_OK;
}

static void publish_cb(void *ctx, const vpms_output_t *out)
{
    vlcm_port_t *p = ctx;
    if (p->ch.name[CH_OUTPUT][0] != '\0' && out->tick % p->output_every == 0u) {
        vpms_output_msg_t m;
        vlcm_output_to_msg(out, p->out_seq++, &m);
        vpms_output_msg_t_publish(p->lcm, p->ch.name[CH_OUTPUT], &m);
        ++p->ticks_published;
    }
    if (p->ch.name[CH_MODES][0] != '\0' && out->modal.attached && out->modal.fresh) {
        vpms_modes_msg_t m;
        vlcm_modes_to_msg(out, p->modes_seq++, &m);
        vpms_modes_msg_t_publish(p->lcm, p->ch.name[CH_MODES], &m);
    }
    p->last_publish_utime = vlcm_realtime_us();
}

void vlcm_port_publish_health(vlcm_port_t *p, const vpms_output_t *out, vpms_status_t step)
{
    if (p == NULL || out == NULL || p->health_every == 0u || p->ch.name[CH_HEALTH][0] == '\0' ||
        out->tick % p->health_every != 0u) {
        return;
    }
    static vpms_health_msg_t m; /* large; host tool, single port per process */
    vlcm_health_to_msg(out, p->cnt, (int32_t)step, p->health_seq++, &m);
    vpms_health_msg_t_publish(p->lcm, p->ch.name[CH_HEALTH], &m);
}

static int period_of(uint32_t rate_hz, int64_t *period)
{
    if (rate_hz == 0u || 1000000u % rate_hz != 0u) {
        return 0;
    }
    *period = (int64_t)(1000000u / rate_hz);
    return 1;
}

vpms_status_t vlcm_port_init(vlcm_port_t *p, lcm_t *lcm, const vlcm_channels_t *ch,
                             const vpms_config_t *cfg, vpms_hal_t *hal)
{
    if (p == NULL || lcm == NULL || ch == NULL || cfg == NULL || hal == NULL) {
        return VPMS_E_NULL;
    }
    int64_t per[VLCM_N_SENSORS];
    if (!period_of(cfg->imu_rate_hz, &per[VLCM_IMU1]) || !period_of(cfg->ds_rate_hz, &per[VLCM_DS]) ||
        !period_of(cfg->ns_rate_hz, &per[VLCM_NS])) {
        return VPMS_E_CONFIG;
    }
    per[VLCM_IMU2] = per[VLCM_IMU1];
    memset(p, 0, sizeof *p);
    p->lcm = lcm;
    p->ch = *ch;
    p->output_every = 1u;
    p->health_every = cfg->filter_divisor;
    for (int k = 0; k < VLCM_N_SENSORS; ++k) {
        p->period_us[k] = per[k];
        if (p->ch.name[k][0] == '\0') {
            continue;
        }
        p->sub_ctx[k].port = p;
        p->sub_ctx[k].sensor = k;
        p->sub[k] = lcm_subscribe(lcm, p->ch.name[k], on_sensor, &p->sub_ctx[k]);
        if (p->sub[k] == NULL) {
            vlcm_port_close(p);
            return VPMS_E_STATE;
        }
        lcm_subscription_set_queue_capacity(p->sub[k], VLCM_LCM_QUEUE);
    }
    hal->ctx = p;
    hal->now_us = now_cb;
    hal->read_imu = (p->ch.name[VLCM_IMU1][0] || p->ch.name[VLCM_IMU2][0]) ? read_imu_cb : NULL;
    hal->read_ds = p->ch.name[VLCM_DS][0] ? read_ds_cb : NULL;
    hal->read_ns = p->ch.name[VLCM_NS][0] ? read_ns_cb : NULL;
    hal->publish = publish_cb;
    return VPMS_OK;
}

void vlcm_port_close(vlcm_port_t *p)
{
    if (p == NULL || p->lcm == NULL) {
        return;
    }
    for (int k = 0; k < VLCM_N_SENSORS; ++k) {
        if (p->sub[k] != NULL) {
            lcm_unsubscribe(p->lcm, p->sub[k]);
            p->sub[k] = NULL;
        }
    }
}

static int sensor_ready(const vlcm_port_t *p, int k, int64_t due_us)
{
    if (p->ch.name[k][0] == '\0') {
        return 1;
    }
    return p->seen[k] && p->newest_t_us[k] + p->period_us[k] > due_us;
}

int vlcm_port_ready(const vlcm_port_t *p, int64_t due_us)
{
    if (p == NULL) {
        return 0;
    }
    for (int k = 0; k < VLCM_N_SENSORS; ++k) {
        if (!sensor_ready(p, k, due_us)) {
            return 0;
        }
    }
    return 1;
}

int64_t vlcm_port_due_us(const vpms_t *sys, const vpms_config_t *cfg)
{
    const int64_t period = (int64_t)(1000000u / cfg->imu_rate_hz);
    return vpms_next_tick_us(sys) + (period - period / 2) - 1;
}

vpms_status_t vlcm_port_wait_tick(vlcm_port_t *p, int64_t due_us, int timeout_ms)
{
    if (p == NULL) {
        return VPMS_E_NULL;
    }
    const int64_t start = vlcm_monotonic_us();
    for (;;) {
        if (vlcm_port_ready(p, due_us)) {
            return VPMS_OK;
        }
        int wait_ms = 1000;
        if (timeout_ms >= 0) {
            const int64_t left = (int64_t)timeout_ms * 1000 - (vlcm_monotonic_us() - start);
            wait_ms = left <= 0 ? 0 : (int)((left + 999) / 1000);
        }
        const int r = lcm_handle_timeout(p->lcm, wait_ms);
        if (r < 0) {
            return VPMS_E_EMPTY;
        }
        if (r == 0 && wait_ms == 0) {
            if (vlcm_port_ready(p, due_us)) {
                return VPMS_OK;
            }
            for (int k = 0; k < VLCM_N_SENSORS; ++k) {
                if (!sensor_ready(p, k, due_us)) {
                    ++p->cnt[k].timeouts;
                }
            }
            return VPMS_E_TIME;
        }
    }
}

void vlcm_port_tick_begin(vlcm_port_t *p)
{
    if (p != NULL) {
        p->n_tick_arrivals = 0;
    }
}
