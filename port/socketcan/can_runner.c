/* Lockstep HAL port over a CAN bus (can_runner.h). */
#include "socketcan/can_runner.h"

#include <stddef.h>
#include <string.h>

static int sensor_of(const vpms_can_sample_t *s)
{
    switch (s->kind) {
    case VPMS_CAN_SAMPLE_IMU: return s->which == VPMS_IMU1 ? CAN_S_IMU1 : CAN_S_IMU2;
    case VPMS_CAN_SAMPLE_DS: return CAN_S_DS;
    case VPMS_CAN_SAMPLE_NS: return CAN_S_NS;
    default: return -1;
    }
}

static int64_t sample_t(const can_queue_t *q, int s, unsigned i)
{
    switch (s) {
    case CAN_S_DS: return q->ds[i].t_us;
    case CAN_S_NS: return q->ns[i].t_us;
    default: return q->imu[i].t_us;
    }
}

static void enqueue(can_runner_t *r, int s, const vpms_can_sample_t *smp)
{
    can_queue_t *q = &r->q[s];
    if (q->count >= CAN_RUNNER_QLEN) {
        ++r->queue_full;
        return;
    }
    const unsigned i = (q->head + q->count) % CAN_RUNNER_QLEN;
    if (s == CAN_S_DS) {
        q->ds[i] = smp->u.ds;
    } else if (s == CAN_S_NS) {
        q->ns[i] = smp->u.ns;
    } else {
        q->imu[i] = smp->u.imu;
    }
    ++q->count;
}

/* Index of the head sample if it is due (<= up_to_us), else -1. */
static int pop_due(can_runner_t *r, int s, int64_t up_to_us)
{
    can_queue_t *q = &r->q[s];
    if (q->count == 0u || sample_t(q, s, q->head) > up_to_us) {
        return -1;
    }
    const unsigned i = q->head;
    q->head = (q->head + 1u) % CAN_RUNNER_QLEN;
    --q->count;
    return (int)i;
}

static int64_t rt_slow(const can_runner_t *r)
{
    return r->cfg.rt_slow > 1u ? (int64_t)r->cfg.rt_slow : 1;
}

static void handle_frame(can_runner_t *r, const vpms_can_frame_t *f, int64_t rx_ns)
{
    const int64_t now = r->bus.wall_ns(r->bus.ctx);
    r->last_frame_wall_ns = now;
    r->deadlines_in_row = 0u;
    vpms_can_sample_t smp;
    if (vpms_can_rx_sample(&r->rx, f, &smp, NULL, NULL) != VPMS_OK) {
        return;   /* a part, a non-sensor PDU, or a fault the codec counted */
    }
    const int s = sensor_of(&smp);
    if (s < 0 || r->cfg.period_us[s] <= 0) {
        return;
    }
    const int64_t t = (s == CAN_S_DS) ? smp.u.ds.t_us
                      : (s == CAN_S_NS) ? smp.u.ns.t_us : smp.u.imu.t_us;
    if (t + r->cfg.period_us[s] > r->t_next_us[s]) {
        r->t_next_us[s] = t + r->cfg.period_us[s];
    }
    if (rx_ns != 0 && r->rx_last_ns[s] != 0 && rx_ns - r->rx_last_ns[s] > r->gap_max_ns[s]) {
        r->gap_max_ns[s] = rx_ns - r->rx_last_ns[s];
    }
    r->rx_last_ns[s] = rx_ns;
    if (s == CAN_S_IMU1 && r->cfg.rt_budget_us > 0 && r->wall0_ns == 0) {
        r->wall0_ns = now - t * 1000 * rt_slow(r);
    }
    ++r->samples_in;
    if (smp.status & VPMS_CAN_STATUS_FAULT) {
        ++r->sensor_fault;
        return;
    }
    enqueue(r, s, &smp);
}

static void on_bus(can_runner_t *r, int res, const vpms_can_frame_t *f, int64_t rx_ns)
{
    if (res == CAN_BUS_FRAME) {
        handle_frame(r, f, rx_ns);
    } else if (res == CAN_BUS_RESYNC) {
        vpms_can_rx_resync(&r->rx);
    }
}

void can_runner_poll(can_runner_t *r)
{
    if (r == NULL) {
        return;
    }
    for (unsigned n = 0; n < 4u * CAN_RUNNER_QLEN; ++n) {
        vpms_can_frame_t f;
        int64_t rx_ns = 0;
        const int res = r->bus.recv(r->bus.ctx, &f, &rx_ns, 0);
        if (res == CAN_BUS_TIMEOUT || res == CAN_BUS_ERROR) {
            return;
        }
        on_bus(r, res, &f, rx_ns);
    }
}

vpms_status_t can_runner_wait(can_runner_t *r, int64_t due_us)
{
    if (r == NULL) {
        return VPMS_E_NULL;
    }
    int drained = 0;
    for (;;) {
        int short_any = 0;
        for (int s = 0; s < CAN_N_S; ++s) {
            short_any |= (r->cfg.period_us[s] > 0 && r->t_next_us[s] <= due_us);
        }
        if (!short_any) {
            return VPMS_OK;
        }
        const int64_t now = r->bus.wall_ns(r->bus.ctx);
        int full = 0;
        for (int s = 0; s < CAN_N_S; ++s) {
            full |= r->q[s].count + 1u >= CAN_RUNNER_QLEN;
        }
        int64_t deadline;
        if (r->cfg.rt_budget_us > 0 && r->wall0_ns != 0) {
            deadline = r->wall0_ns + (due_us * rt_slow(r) + r->cfg.rt_budget_us) * 1000;
        } else {
            deadline = r->last_frame_wall_ns +
                       (r->deadlines_in_row >= 10u ? 0 : (int64_t)r->cfg.stall_timeout_ms * 1000000);
        }
        if (now >= deadline && !full && !drained && r->cfg.rt_budget_us > 0) {
            /* Real time, behind (a loaded CPU): frames the kernel already holds came
             * in time; take them before declaring anything missing. Without this a
             * consumer that once fell behind skipped samples waiting in its socket
             * and read them later as stale, the socket overflowing meanwhile. */
            drained = 1;
            for (unsigned n = 0; n < 4u * CAN_RUNNER_QLEN; ++n) {
                vpms_can_frame_t f;
                int64_t rx_ns = 0;
                const int res = r->bus.recv(r->bus.ctx, &f, &rx_ns, 0);
                if (res == CAN_BUS_TIMEOUT || res == CAN_BUS_ERROR) {
                    break;
                }
                on_bus(r, res, &f, rx_ns);
                int still = 0, q_full = 0;
                for (int s = 0; s < CAN_N_S; ++s) {
                    still |= (r->cfg.period_us[s] > 0 && r->t_next_us[s] <= due_us);
                    q_full |= r->q[s].count + 1u >= CAN_RUNNER_QLEN;
                }
                if (!still || q_full) {
                    break;
                }
            }
            continue;
        }
        if (now >= deadline || full) {   /* a full queue: the short sensor cannot catch up */
            for (int s = 0; s < CAN_N_S; ++s) {
                const int64_t p = r->cfg.period_us[s];
                for (unsigned n = 0; p > 0 && r->t_next_us[s] <= due_us && n < 1000000u; ++n) {
                    r->t_next_us[s] += p;
                    ++r->timeout_missing;
                }
            }
            r->last_frame_wall_ns = now;
            ++r->deadlines_in_row;
            return VPMS_E_EMPTY;
        }
        int64_t ms = (deadline - now + 999999) / 1000000;
        if (ms > 100) {
            ms = 100;
        }
        vpms_can_frame_t f;
        int64_t rx_ns = 0;
        const int res = r->bus.recv(r->bus.ctx, &f, &rx_ns, (int)ms);
        on_bus(r, res, &f, rx_ns);
        if (res == CAN_BUS_TIMEOUT && ms >= 100 && r->cfg.flow_every > 0u) {
            can_runner_send_flow(r, r->last_done_t_us);
        }
    }
}

/* ---- HAL callbacks ---------------------------------------------------------- */

static int64_t now_cb(void *ctx)
{
    const can_runner_t *r = ctx;
    return r->bus.wall_ns(r->bus.ctx) / 1000;
}

static vpms_status_t read_imu_cb(void *ctx, int which, int64_t up_to_us, vpms_imu_sample_t *s)
{
    can_runner_t *r = ctx;
    if (which != VPMS_IMU1 && which != VPMS_IMU2) {
        return VPMS_E_EMPTY;
    }
    const int k = which == VPMS_IMU1 ? CAN_S_IMU1 : CAN_S_IMU2;
    const int i = pop_due(r, k, up_to_us);
    if (i < 0) {
        return VPMS_E_EMPTY;
    }
    *s = r->q[k].imu[i];
    return VPMS_OK;
}

static vpms_status_t read_ds_cb(void *ctx, int64_t up_to_us, vpms_ds_sample_t *s)
{
    can_runner_t *r = ctx;
    const int i = pop_due(r, CAN_S_DS, up_to_us);
    if (i < 0) {
        return VPMS_E_EMPTY;
    }
    *s = r->q[CAN_S_DS].ds[i];
    return VPMS_OK;
}

static vpms_status_t read_ns_cb(void *ctx, int64_t up_to_us, vpms_ns_sample_t *s)
{
    can_runner_t *r = ctx;
    const int i = pop_due(r, CAN_S_NS, up_to_us);
    if (i < 0) {
        return VPMS_E_EMPTY;
    }
    *s = r->q[CAN_S_NS].ns[i];
    return VPMS_OK;
}

static void send_frames(can_runner_t *r, const vpms_can_frame_t *f, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        if (r->bus.send == NULL || r->bus.send(r->bus.ctx, &f[i]) != 0) {
            ++r->tx_failed;
        }
    }
}

static void publish_cb(void *ctx, const vpms_output_t *out)
{
    can_runner_t *r = ctx;
    r->last_out = *out;
    if (r->cfg.publish_outputs && out->filter_updated && r->bus.send != NULL) {
        const int health = r->cfg.health_every > 0u && r->updates % r->cfg.health_every == 0u;
        vpms_can_frame_t f[96];   /* classic with health: 5 x 10 + 8 + 4 x 8 = 90 frames */
        size_t n = 0;
        if (vpms_can_encode_output(&r->tx, out, health, r->cfg.classic_out, f, 96, &n) == VPMS_OK) {
            send_frames(r, f, n);
        }
        if (health) {
            vpms_can_payload_t p;
            memset(&p, 0, sizeof p);
            p.t_us = out->t_us;
            can_runner_health(r, p.u32);
            if (vpms_can_encode(&r->tx, VPMS_CAN_PDU_PORT_HEALTH, &p, r->cfg.classic_out, f, 96,
                                &n) == VPMS_OK) {
                send_frames(r, f, n);
            }
        }
        ++r->updates;
    }
    if (r->next_publish != NULL) {
        r->next_publish(r->next_ctx, out);
    }
}

/* ---- setup and ticking -------------------------------------------------------- */

void can_runner_config_default(can_runner_config_t *rc, const vpms_config_t *cfg)
{
    if (rc == NULL) {
        return;
    }
    memset(rc, 0, sizeof *rc);
    if (cfg != NULL) {
        rc->period_us[CAN_S_IMU1] = cfg->imu_rate_hz ? 1000000 / (int64_t)cfg->imu_rate_hz : 0;
        rc->period_us[CAN_S_IMU2] = rc->period_us[CAN_S_IMU1];
        rc->period_us[CAN_S_DS] = cfg->ds_rate_hz ? 1000000 / (int64_t)cfg->ds_rate_hz : 0;
        rc->period_us[CAN_S_NS] = cfg->ns_rate_hz ? 1000000 / (int64_t)cfg->ns_rate_hz : 0;
        rc->t_first_us = cfg->t0_us;
    }
    rc->stall_timeout_ms = 5000;
    rc->rt_budget_us = 0;
    rc->flow_every = 10u;
    rc->publish_outputs = 1;
    rc->health_every = 10u;
    rc->classic_out = 0;
}

vpms_status_t can_runner_init(can_runner_t *r, const can_runner_config_t *rc, const can_bus_t *bus,
                              vpms_hal_t *hal)
{
    if (r == NULL || rc == NULL || bus == NULL || hal == NULL || bus->recv == NULL ||
        bus->wall_ns == NULL) {
        return VPMS_E_NULL;
    }
    for (int s = 0; s < CAN_N_S; ++s) {
        if (rc->period_us[s] < 0) {
            return VPMS_E_CONFIG;
        }
    }
    if (rc->period_us[CAN_S_IMU1] == 0 || rc->stall_timeout_ms < 0) {
        return VPMS_E_CONFIG;
    }
    memset(r, 0, sizeof *r);
    r->cfg = *rc;
    r->bus = *bus;
    vpms_can_rx_init(&r->rx);
    vpms_can_tx_init(&r->tx);
    for (int s = 0; s < CAN_N_S; ++s) {
        r->t_next_us[s] = rc->t_first_us;
    }
    r->last_frame_wall_ns = bus->wall_ns(bus->ctx);
    r->last_done_t_us = rc->t_first_us - rc->period_us[CAN_S_IMU1];
    hal->ctx = r;
    hal->now_us = now_cb;
    hal->read_imu = read_imu_cb;
    hal->read_ds = rc->period_us[CAN_S_DS] > 0 ? read_ds_cb : NULL;
    hal->read_ns = rc->period_us[CAN_S_NS] > 0 ? read_ns_cb : NULL;
    hal->publish = publish_cb;
    return VPMS_OK;
}

void can_runner_chain(can_runner_t *r, void (*publish)(void *ctx, const vpms_output_t *out),
                      void *ctx)
{
    if (r != NULL) {
        r->next_publish = publish;
        r->next_ctx = ctx;
    }
}

void can_runner_send_flow(can_runner_t *r, int64_t t_us)
{
    if (r == NULL || r->bus.send == NULL) {
        return;
    }
    vpms_can_payload_t p;
    memset(&p, 0, sizeof p);
    p.t_us = t_us;
    vpms_can_frame_t f[2];
    size_t n = 0;
    if (vpms_can_encode(&r->tx, VPMS_CAN_PDU_FLOW, &p, 0, f, 2, &n) == VPMS_OK) {
        send_frames(r, f, n);
    }
}

vpms_status_t can_runner_tick(can_runner_t *r, vpms_t *sys, const vpms_hal_t *hal,
                              vpms_output_t *out)
{
    if (r == NULL || sys == NULL || hal == NULL) {
        return VPMS_E_NULL;
    }
    const int64_t p = r->cfg.period_us[CAN_S_IMU1];
    const int64_t t_k = vpms_next_tick_us(sys);
    (void)can_runner_wait(r, t_k + (p - p / 2) - 1);
    const vpms_status_t st = vpms_run_tick(sys, hal, out);
    ++r->ticks;
    r->last_done_t_us = t_k;
    if (r->cfg.flow_every > 0u && r->ticks % r->cfg.flow_every == 0u) {
        can_runner_send_flow(r, t_k);
    }
    return st;
}

void can_runner_health(const can_runner_t *r, uint32_t ph[VPMS_CAN_N_PH])
{
    if (r == NULL || ph == NULL) {
        return;
    }
    memset(ph, 0, sizeof(uint32_t) * VPMS_CAN_N_PH);
    vpms_can_rx_totals(&r->rx, ph);
    ph[VPMS_CAN_PH_TIMEOUT] = r->timeout_missing;
    ph[VPMS_CAN_PH_OVERFLOW] += r->queue_full;
    if (r->bus.counters != NULL) {
        r->bus.counters(r->bus.ctx, ph);
    }
}
