/* HAL port over the simulated scenario: fixed-rate sensors, lazy sampling. */
#include "sim/sim_port.h"

#include <stddef.h>
#include <string.h>

enum { P_IMU1 = 0, P_IMU2 = 1, P_DS = 2, P_NS = 3 };

static int64_t now_cb(void *ctx)
{
    return ((const sim_port_t *)ctx)->now_us;
}

/* Time of the next sample of sensor k if it is due (<= up_to_us), else -1. */
static int64_t due(sim_port_t *p, int k, int64_t up_to_us)
{
    const int64_t t = p->next_k[k] * p->period_us[k];
    if (t + p->latency_us[k] > up_to_us || t > p->end_us || p->last_error != VPMS_OK) {
        return -1;
    }
    return t;
}

static vpms_status_t note(sim_port_t *p, int k, vpms_status_t st)
{
    if (st == VPMS_OK) {
        ++p->next_k[k];
        return VPMS_OK;
    }
    /* a scenario failure is a bug in the scenario; stop that stream */
    if (p->last_error == VPMS_OK) {
        p->last_error = st;
    }
    return VPMS_E_EMPTY;
}

static vpms_status_t read_imu_cb(void *ctx, int which, int64_t up_to_us, vpms_imu_sample_t *s)
{
    sim_port_t *p = ctx;
    if (which != VPMS_IMU1 && which != VPMS_IMU2) {
        return VPMS_E_EMPTY;
    }
    const int k = (which == VPMS_IMU1) ? P_IMU1 : P_IMU2;
    const int64_t t = due(p, k, up_to_us);
    if (t < 0) {
        return VPMS_E_EMPTY;
    }
    return note(p, k, sim_imu_sample(p->sc, which, t, s));
}

static vpms_status_t read_ds_cb(void *ctx, int64_t up_to_us, vpms_ds_sample_t *s)
{
    sim_port_t *p = ctx;
    const int64_t t = due(p, P_DS, up_to_us);
    if (t < 0) {
        return VPMS_E_EMPTY;
    }
    return note(p, P_DS, sim_ds_sample(p->sc, t, s));
}

static vpms_status_t read_ns_cb(void *ctx, int64_t up_to_us, vpms_ns_sample_t *s)
{
    sim_port_t *p = ctx;
    const int64_t t = due(p, P_NS, up_to_us);
    if (t < 0) {
        return VPMS_E_EMPTY;
    }
    return note(p, P_NS, sim_ns_sample(p->sc, t, s));
}

static void publish_cb(void *ctx, const vpms_output_t *out)
{
    sim_port_t *p = ctx;
    p->last_out = *out;
    ++p->n_published;
}

static int period_of(uint32_t rate_hz, int64_t *period)
{
    if (rate_hz == 0u || 1000000u % rate_hz != 0u) {
        return 0;
    }
    *period = (int64_t)(1000000u / rate_hz);
    return 1;
}

vpms_status_t sim_port_init(sim_port_t *port, sim_scenario_t *sc, int64_t end_us, vpms_hal_t *hal)
{
    if (port == NULL || sc == NULL || hal == NULL || sc->preset == NULL) {
        return VPMS_E_NULL;
    }
    const sim_preset_t *pr = sc->preset;
    int64_t per[4];
    if (!period_of(pr->imu_rate_hz, &per[P_IMU1]) || !period_of(pr->imu_rate_hz, &per[P_IMU2]) ||
        !period_of(pr->ds_rate_hz, &per[P_DS]) || !period_of(pr->ns_rate_hz, &per[P_NS])) {
        return VPMS_E_CONFIG;
    }
    memset(port, 0, sizeof *port);
    port->sc = sc;
    port->end_us = end_us;
    for (int k = 0; k < 4; ++k) {
        port->period_us[k] = per[k];
        port->next_k[k] = 0;
        port->latency_us[k] = 0;
    }
    port->latency_us[P_NS] = pr->ns_latency_us > 0 ? pr->ns_latency_us : 0;
    port->last_error = VPMS_OK;
    hal->ctx = port;
    hal->now_us = now_cb;
    hal->read_imu = read_imu_cb;
    hal->read_ds = read_ds_cb;
    hal->read_ns = read_ns_cb;
    hal->publish = publish_cb;
    return VPMS_OK;
}

void sim_port_set_time(sim_port_t *port, int64_t now_us)
{
    if (port != NULL) {
        port->now_us = now_us;
    }
}
