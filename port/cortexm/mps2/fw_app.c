/* The example firmware's application (fw_app.h): table HAL, tick loop, digest. */
#include "fw_app.h"

#include <string.h>

static int64_t now_cb(void *ctx)
{
    return ((const fw_table_hal_t *)ctx)->now_us;
}

static vpms_status_t read_imu_cb(void *ctx, int which, int64_t up_to_us, vpms_imu_sample_t *s)
{
    fw_table_hal_t *t = ctx;
    if (which != VPMS_IMU1 && which != VPMS_IMU2) {
        return VPMS_E_EMPTY;
    }
    const uint32_t k = t->next_imu[which];
    if (k >= t->st->n_imu[which] || t->st->imu[which][k].t_us > up_to_us) {
        return VPMS_E_EMPTY;
    }
    *s = t->st->imu[which][k];
    t->next_imu[which] = k + 1u;
    return VPMS_OK;
}

static vpms_status_t read_ds_cb(void *ctx, int64_t up_to_us, vpms_ds_sample_t *s)
{
    fw_table_hal_t *t = ctx;
    if (t->next_ds >= t->st->n_ds || t->st->ds[t->next_ds].t_us > up_to_us) {
        return VPMS_E_EMPTY;
    }
    *s = t->st->ds[t->next_ds++];
    return VPMS_OK;
}

static vpms_status_t read_ns_cb(void *ctx, int64_t up_to_us, vpms_ns_sample_t *s)
{
    fw_table_hal_t *t = ctx;
    if (t->next_ns >= t->st->n_ns || t->st->ns[t->next_ns].t_us > up_to_us) {
        return VPMS_E_EMPTY;
    }
    *s = t->st->ns[t->next_ns++];
    return VPMS_OK;
}

void fw_table_hal_init(fw_table_hal_t *t, const fw_stream_t *st, vpms_hal_t *hal)
{
    memset(t, 0, sizeof *t);
    t->st = st;
    hal->ctx = t;
    hal->now_us = now_cb;
    hal->read_imu = read_imu_cb;
    hal->read_ds = read_ds_cb;
    hal->read_ns = read_ns_cb;
    hal->publish = NULL;
}

uint64_t fw_fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; ++i) {
        h = (h ^ b[i]) * 1099511628211ull;
    }
    return h;
}

uint64_t fw_digest(uint64_t h, vpms_status_t st, const vpms_output_t *out)
{
    const int32_t status = (int32_t)st;
    h = fw_fnv(h, &status, sizeof status);
    h = fw_fnv(h, &out->t_us, sizeof out->t_us);
    h = fw_fnv(h, &out->tick, sizeof out->tick);
    h = fw_fnv(h, &out->filter_updated, sizeof out->filter_updated);
    const size_t from = offsetof(vpms_output_t, disp_body1_m);
    return fw_fnv(h, (const unsigned char *)out + from, sizeof *out - from);
}

static fw_table_hal_t g_table;

vpms_status_t fw_start(fw_ctx_t *c, const fw_stream_t *st, vpms_t *sys, vpms_output_t *out,
                       fw_mode_t mode)
{
    vpms_config_t cfg;
    memset(c, 0, sizeof *c);
    c->st = st;
    c->sys = sys;
    c->out = out;
    c->mode = mode;
    c->res.first_mismatch = -1;
    c->h = FW_DIGEST_SEED;
    st->config(&cfg);
    c->res.init_status = vpms_init(sys, &cfg, &st->init[VPMS_IMU1], &st->init[VPMS_IMU2]);
    if (c->res.init_status != VPMS_OK) {
        return c->res.init_status;
    }
    fw_table_hal_init(&g_table, st, &c->hal);
    c->t0_us = cfg.t0_us;
    c->period_us = 1000000 / (int64_t)cfg.imu_rate_hz;
    memset(out, 0, sizeof *out);
    return VPMS_OK;
}

int fw_tick(fw_ctx_t *c)
{
    if (c->k >= c->st->n_ticks || c->res.init_status != VPMS_OK) {
        return 0;
    }
    const uint32_t k = c->k;
    g_table.now_us = c->t0_us + (int64_t)k * c->period_us;
    fw_mark_tick_begin();
    const vpms_status_t s = (c->mode == FW_SPLIT) ? vpms_run_tick_split(c->sys, &c->hal, c->out)
                                                  : vpms_run_tick(c->sys, &c->hal, c->out);
    fw_mark_tick_end();
    if (c->out->filter_updated) {
        fw_mark_epoch();
        ++c->res.epochs;
    }
    if (s != VPMS_OK) {
        ++c->res.step_errors;
    }
    const uint64_t tick_h = fw_digest(FW_DIGEST_SEED, s, c->out);
    c->h = fw_fnv(c->h, &tick_h, sizeof tick_h);
    c->last_tick_hash = tick_h;
    const uint32_t *ref = c->st->tick_hash[c->mode];
    if (ref != NULL && c->res.first_mismatch < 0 && ref[k] != (uint32_t)tick_h) {
        c->res.first_mismatch = (int32_t)k;
    }
    ++c->res.ticks;
    c->k = k + 1u;
    return 1;
}

void fw_task(fw_ctx_t *c)
{
    fw_mark_task_begin();
    (void)vpms_epoch(c->sys);
    fw_mark_task_end();
}

void fw_finish(fw_ctx_t *c, fw_result_t *res)
{
    c->res.digest = c->h;
    c->res.sched = c->out->sched;
    *res = c->res;
}

vpms_status_t fw_run(const fw_stream_t *st, fw_mode_t mode, vpms_t *sys, vpms_output_t *out,
                     fw_result_t *res)
{
    static fw_ctx_t c;
    const vpms_status_t st0 = fw_start(&c, st, sys, out, mode);
    if (st0 == VPMS_OK) {
        while (fw_tick(&c)) {
            if (mode == FW_SPLIT) {
                fw_task(&c);
            }
        }
    }
    fw_finish(&c, res);
    return st0;
}
