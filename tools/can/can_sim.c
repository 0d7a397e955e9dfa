/* Scenario frames on a CAN bus (can_sim.h). */
#define _DEFAULT_SOURCE 1
#include "can/can_sim.h"

#include <errno.h>
#include <math.h>
#include <string.h>
#include <time.h>

#include <linux/can/error.h>

#include "socketcan/can_socket.h"

void can_sim_opts_default(can_sim_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->preset = &sim_preset_paper;
    o->seed = 1u;
    o->duration_s = 20.0;
    o->window_ticks = 0;
}

vpms_status_t can_sim_init(can_sim_t *p, const can_sim_opts_t *o)
{
    if (p == NULL || o == NULL || o->preset == NULL) {
        return VPMS_E_NULL;
    }
    memset(p, 0, sizeof *p);
    p->o = *o;
    const sim_preset_t *pr = o->preset;
    if (pr->imu_rate_hz == 0u || 1000000u % pr->imu_rate_hz != 0u) {
        return VPMS_E_CONFIG;
    }
    vpms_config_t cfg;
    vpms_status_t st = sim_scenario_init(&p->sc, pr, o->seed, 0.1, (double)pr->imu_rate_hz);
    if (st != VPMS_OK) {
        return st;
    }
    sim_scenario_config(&p->sc, VPMS_CLOSED_LOOP, &cfg);
    p->period_us = (int64_t)(1000000u / pr->imu_rate_hz);
    p->n_ticks = (int64_t)llround(o->duration_s * (double)pr->imu_rate_hz);
    st = sim_port_init(&p->port, &p->sc, p->n_ticks * p->period_us, &p->hal);
    if (st == VPMS_OK && o->n_faults > 0u) {
        const vpms_hal_t port_hal = p->hal;
        st = sim_fault_hal_init(&p->fh, &port_hal, pr, o->faults, o->n_faults, o->seed, &p->hal);
    }
    vpms_can_tx_init(&p->tx);
    return st;
}

size_t can_sim_next(can_sim_t *p, vpms_can_frame_t *buf, size_t max, int64_t *t_us)
{
    if (p->k > p->n_ticks) {
        return 0;
    }
    const int64_t per = p->period_us, t_k = p->k * per;
    const int64_t due = t_k + (per - per / 2) - 1;   /* vpms_run_tick's window */
    const int classic = p->o.classic;
    size_t used = 0, n;
    *t_us = t_k;
    for (int w = 0; w < VPMS_N_IMU; ++w) {
        vpms_imu_sample_t s;
        for (int guard = 0; guard < VPMS_QUEUE_LEN && p->hal.read_imu(p->hal.ctx, w, due, &s) == VPMS_OK;
             ++guard) {
            if (vpms_can_encode_imu(&p->tx, w, &s, 0u, classic, buf + used, max - used, &n) !=
                VPMS_OK) {
                continue;
            }
            /* fault injection on a spread of ticks (exact counts for the test) */
            if (w == VPMS_IMU1 && p->crc_done < p->o.fault_crc && p->k % 97 == 50) {
                buf[used + n / 2].data[0] ^= 0x5Au;
                ++p->crc_done;
            }
            if (w == VPMS_IMU2 && p->repeat_done < p->o.fault_repeat && p->k % 89 == 40 &&
                used + n + 1 <= max) {
                buf[used + n] = buf[used + n - 1];   /* the last frame again: same counter */
                ++n;
                ++p->repeat_done;
            }
            used += n;
        }
    }
    vpms_ds_sample_t ds;
    for (int guard = 0; guard < VPMS_QUEUE_LEN && p->hal.read_ds(p->hal.ctx, due, &ds) == VPMS_OK;
         ++guard) {
        if (vpms_can_encode_ds(&p->tx, &ds, 0u, classic, buf + used, max - used, &n) == VPMS_OK) {
            used += n;
        }
    }
    vpms_ns_sample_t ns;
    for (int guard = 0; guard < VPMS_QUEUE_LEN && p->hal.read_ns(p->hal.ctx, due, &ns) == VPMS_OK;
         ++guard) {
        if (vpms_can_encode_ns(&p->tx, &ns, 0u, classic, buf + used, max - used, &n) == VPMS_OK) {
            used += n;
        }
    }
    ++p->k;
    p->frames += used;
    return used;
}

static int64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static can_sim_t g_prod;

int can_sim_stream(const char *iface, const can_sim_opts_t *o, FILE *log)
{
    static const unsigned flow_pdu[1] = { VPMS_CAN_PDU_FLOW };
    can_socket_t sock;
    can_bus_t bus;
    if (can_sim_init(&g_prod, o) != VPMS_OK) {
        fprintf(log, "vpms-can-sim: scenario setup failed\n");
        return 1;
    }
    if (can_socket_open(&sock, iface, flow_pdu, 1u, &bus) != 0) {
        fprintf(log, "vpms-can-sim: cannot open CAN FD socket on %s: %s\n", iface, strerror(errno));
        return 1;
    }
    vpms_can_rx_t rx;
    vpms_can_rx_init(&rx);
    int64_t ack_t = INT64_MIN;
    uint64_t stalls = 0, tx_fail = 0, err_frames = 0;
    const int64_t wall0 = mono_ns();
    const int64_t per = g_prod.period_us;
    static vpms_can_frame_t buf[256];
    for (;;) {
        const int64_t t_next = g_prod.k * per;
        if (g_prod.k > g_prod.n_ticks) {
            break;
        }
        /* flow control: never more than window ticks ahead of the consumer */
        for (int waited_ms = 0; o->window_ticks > 0 &&
                                (ack_t == INT64_MIN || t_next - ack_t > (int64_t)o->window_ticks * per);) {
            vpms_can_frame_t f;
            int64_t rx_ns;
            const int res = bus.recv(bus.ctx, &f, &rx_ns, 20);
            if (res == CAN_BUS_FRAME) {
                unsigned pdu;
                vpms_can_payload_t pl;
                if (vpms_can_rx_frame(&rx, &f, &pdu, &pl) == VPMS_OK && pdu == VPMS_CAN_PDU_FLOW &&
                    (ack_t == INT64_MIN || pl.t_us > ack_t)) {
                    ack_t = pl.t_us;
                    waited_ms = 0;
                }
            } else if (res == CAN_BUS_RESYNC) {
                vpms_can_rx_resync(&rx);
            } else {
                waited_ms += 20;
            }
            /* no consumer yet: wait up to 20 s; stalled consumer: 2 s, then go on */
            if (waited_ms >= (ack_t == INT64_MIN ? 20000 : 2000)) {
                ++stalls;
                if (ack_t == INT64_MIN) {
                    ack_t = t_next - per;
                } else {
                    ack_t += per;
                }
                waited_ms = 0;
            }
        }
        if (o->realtime) {
            const int64_t at = wall0 + t_next * 1000 * (o->slow > 1u ? (int64_t)o->slow : 1),
                          now = mono_ns();
            if (at > now) {
                struct timespec ts = { (time_t)((at - now) / 1000000000), (long)((at - now) % 1000000000) };
                nanosleep(&ts, NULL);
            }
        }
        int64_t t_k;
        const size_t n = can_sim_next(&g_prod, buf, sizeof buf / sizeof buf[0], &t_k);
        for (size_t i = 0; i < n; ++i) {
            if (can_socket_send(&sock, &buf[i]) != 0) {
                ++tx_fail;
            }
        }
        if (o->fault_errframes) {
            const int64_t nt = g_prod.n_ticks, k = g_prod.k - 1;
            uint8_t d[8] = { 0, 0, 0, 0, 0, 0, 0, 0 };
            /* early in the run, at 1/20, 2/20 and 3/20 (the QEMU test takes the link
             * down mid-run; an error frame sent then would be lost with the link) */
            if (k == nt / 20) {
                err_frames += can_socket_send_error(&sock, CAN_ERR_BUSOFF, d) == 0;
            } else if (k == (2 * nt) / 20) {
                d[1] = CAN_ERR_CRTL_RX_PASSIVE;
                err_frames += can_socket_send_error(&sock, CAN_ERR_CRTL, d) == 0;
            } else if (k == (3 * nt) / 20) {
                d[1] = CAN_ERR_CRTL_RX_OVERFLOW;
                err_frames += can_socket_send_error(&sock, CAN_ERR_CRTL, d) == 0;
            }
        }
    }
    fprintf(log,
            "vpms-can-sim: %lld ticks, %llu frames (%s), tx_failed=%llu stalls=%llu "
            "crc_faults=%u repeat_faults=%u error_frames=%llu send_retries=%u link_down=%u\n",
            (long long)g_prod.k, (unsigned long long)g_prod.frames, o->classic ? "classic" : "CAN FD",
            (unsigned long long)tx_fail, (unsigned long long)stalls, g_prod.crc_done,
            g_prod.repeat_done, (unsigned long long)err_frames, sock.send_retry, sock.link_down);
    can_socket_close(&sock);
    return 0;
}
