/* Consumer side of the CAN scenario (can_run.h). */
#include "can/can_run.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "sim/sim_port.h"
#include "socketcan/can_socket.h"

static sim_scenario_t g_sc;
static vpms_t g_sys;
static can_runner_t g_runner;
static sim_port_t g_sport;

void can_run_opts_default(can_run_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->preset = &sim_preset_paper;
    o->seed = 1u;
    o->duration_s = 20.0;
    o->stall_timeout_ms = 5000;
    o->publish_outputs = 1;
}

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; ++i) {
        h = (h ^ b[i]) * 1099511628211ull;
    }
    return h;
}

uint64_t can_run_digest(uint64_t h, const vpms_output_t *out)
{
    h = fnv(h, &out->t_us, sizeof out->t_us);
    h = fnv(h, &out->tick, sizeof out->tick);
    h = fnv(h, &out->filter_updated, sizeof out->filter_updated);
    const size_t from = offsetof(vpms_output_t, disp_body1_m);
    return fnv(h, (const unsigned char *)out + from, sizeof *out - from);
}

void can_judge_init(can_judge_t *j, const can_run_opts_t *o)
{
    memset(j, 0, sizeof *j);
    double from = o->judge_from_s, to = o->judge_to_s;
    if (from == 0.0 && to == 0.0) {
        from = o->duration_s - 2.0;
        to = o->duration_s;
    }
    j->from_us = llround(from * 1e6);
    j->to_us = llround(to * 1e6);
    j->back_us = INT64_MIN;
    j->recovered_us = INT64_MIN;
    j->win_rms_max = NAN;
}

void can_judge_back(can_judge_t *j)
{
    j->back_pending = 1;
    j->recovered_us = INT64_MIN;
}

void can_judge_add(can_judge_t *j, const vpms_output_t *out, const sim_truth_t *tr)
{
    double e[3], ratio = 0.0;
    for (int i = 0; i < 3; ++i) {
        e[i] = out->disp_body1_m[i] - tr->disp_body1_m[i];
        const double r = fabs(e[i]) / out->disp_sigma_m[i];
        if (!(r <= ratio)) {
            ratio = isnan(r) ? INFINITY : r;   /* a NaN error or sigma counts as beyond */
        }
    }
    ++j->judged;
    if (j->back_pending) {
        j->back_pending = 0;
        j->back_us = out->t_us;
    }
    if (out->valid) {
        ++j->valid;
        j->valid_beyond += ratio > 5.0;
        j->worst_ratio = fmax(j->worst_ratio, ratio);
        if (j->back_us != INT64_MIN && j->recovered_us == INT64_MIN) {
            j->recovered_us = out->t_us;
        }
    }
    if (out->t_us >= j->from_us && out->t_us <= j->to_us) {
        ++j->win_n;
        if (out->valid) {
            ++j->win_valid;
            for (int i = 0; i < 3; ++i) {
                j->win_err2[i] += e[i] * e[i];
            }
        }
    }
}

void can_judge_finish(can_judge_t *j)
{
    j->win_rms_max = NAN;
    if (j->win_valid > 0u) {
        j->win_rms_max = 0.0;
        for (int i = 0; i < 3; ++i) {
            j->win_rms_max = fmax(j->win_rms_max, sqrt(j->win_err2[i] / (double)j->win_valid));
        }
    }
}

/* Judge the output of a filter update (the consumer's own outputs). */
static void judge_tick(can_judge_t *j, const vpms_output_t *out)
{
    sim_truth_t tr;
    if (out->filter_updated && sim_truth_eval(&g_sc, out->t_us, &tr) == VPMS_OK) {
        can_judge_add(j, out, &tr);
    }
}

static vpms_status_t setup(const can_run_opts_t *o, vpms_config_t *cfg, int64_t *n_ticks)
{
    if (o == NULL || o->preset == NULL) {
        return VPMS_E_NULL;
    }
    const sim_preset_t *p = o->preset;
    if (p->imu_rate_hz == 0u || 1000000u % p->imu_rate_hz != 0u) {
        return VPMS_E_CONFIG;
    }
    *n_ticks = (int64_t)llround(o->duration_s * (double)p->imu_rate_hz);
    return sim_scenario_setup(&g_sc, p, o->seed, 0.1, VPMS_CLOSED_LOOP, cfg, &g_sys);
}

/* Error of tick k's output against the truth (called once per tick, in order),
 * accumulated over the last second of the run. */
static double g_err2[3];
static long g_err_n;

static void track_truth(const vpms_output_t *out, int64_t k, int64_t n_ticks, int64_t per)
{
    sim_truth_t tr;
    if (k == 0) {
        g_err2[0] = g_err2[1] = g_err2[2] = 0.0;
        g_err_n = 0;
    }
    /* only the last second: the real-time consumer pays nothing before it (the
     * truth's displacement is closed form; its high-pass, unused here, then
     * starts late) */
    if ((n_ticks - k) * per >= 1000000 || sim_truth_tick(&g_sc, k * per, &tr) != VPMS_OK) {
        return;
    }
    {
        for (int i = 0; i < 3; ++i) {
            const double e = out->disp_body1_m[i] - tr.disp_body1_m[i];
            g_err2[i] += e * e;
        }
        ++g_err_n;
    }
}

static void finish(can_run_result_t *res, const vpms_output_t *out)
{
    can_judge_finish(&res->judge);
    res->last = *out;
    memcpy(res->health, out->health, sizeof res->health);
    res->disp_err_max_m = 0.0;
    for (int i = 0; i < 3; ++i) {
        res->disp_err_rms_last1s_m[i] = g_err_n > 0 ? sqrt(g_err2[i] / (double)g_err_n) : NAN;
        res->disp_err_max_m = fmax(res->disp_err_max_m, res->disp_err_rms_last1s_m[i]);
        if (!isfinite(res->disp_err_rms_last1s_m[i])) {
            res->disp_err_max_m = INFINITY;
        }
    }
}

vpms_status_t can_run_offline(const can_run_opts_t *o, can_run_result_t *res)
{
    if (res == NULL) {
        return VPMS_E_NULL;
    }
    memset(res, 0, sizeof *res);
    vpms_config_t cfg;
    int64_t n_ticks = 0;
    vpms_status_t st = setup(o, &cfg, &n_ticks);
    if (st != VPMS_OK) {
        return st;
    }
    const int64_t per = 1000000 / (int64_t)cfg.imu_rate_hz;
    vpms_hal_t hal;
    st = sim_port_init(&g_sport, &g_sc, n_ticks * per, &hal);
    if (st != VPMS_OK) {
        return st;
    }
    vpms_output_t out;
    memset(&out, 0, sizeof out);
    can_judge_init(&res->judge, o);
    res->digest = 1469598103934665603ull;
    for (int64_t k = 0; k <= n_ticks; ++k) {
        sim_port_set_time(&g_sport, k * per);
        if (vpms_run_tick(&g_sys, &hal, &out) != VPMS_OK) {
            ++res->step_errors;
        }
        judge_tick(&res->judge, &out);
        track_truth(&out, k, n_ticks, per);
        res->digest = can_run_digest(res->digest, &out);
        ++res->ticks;
    }
    finish(res, &out);
    return VPMS_OK;
}

vpms_status_t can_run_bus(const can_run_opts_t *o, const can_bus_t *bus,
                          void (*chain)(void *ctx, const vpms_output_t *out), void *chain_ctx,
                          can_run_result_t *res)
{
    if (res == NULL || bus == NULL) {
        return VPMS_E_NULL;
    }
    memset(res, 0, sizeof *res);
    vpms_config_t cfg;
    int64_t n_ticks = 0;
    vpms_status_t st = setup(o, &cfg, &n_ticks);
    if (st != VPMS_OK) {
        return st;
    }
    can_runner_config_t rc;
    can_runner_config_default(&rc, &cfg);
    rc.stall_timeout_ms = o->stall_timeout_ms;
    rc.rt_budget_us = o->rt_budget_us;
    rc.rt_slow = o->rt_slow;
    rc.publish_outputs = o->publish_outputs;
    vpms_hal_t hal;
    st = can_runner_init(&g_runner, &rc, bus, &hal);
    if (st != VPMS_OK) {
        return st;
    }
    can_runner_chain(&g_runner, chain, chain_ctx);
    /* tell the producer we are here (flow control starts from "nothing processed") */
    can_runner_send_flow(&g_runner, -(int64_t)(1000000 / (int64_t)cfg.imu_rate_hz));
    vpms_output_t out;
    memset(&out, 0, sizeof out);
    can_judge_init(&res->judge, o);
    uint32_t reconnects = 0;
    res->digest = 1469598103934665603ull;
    for (int64_t k = 0; k <= n_ticks; ++k) {
        if (can_runner_tick(&g_runner, &g_sys, &hal, &out) != VPMS_OK) {
            ++res->step_errors;
        }
        if (out.filter_updated && bus->counters != NULL) {
            uint32_t ph[VPMS_CAN_N_PH];
            memset(ph, 0, sizeof ph);
            bus->counters(bus->ctx, ph);
            if (ph[VPMS_CAN_PH_RECONNECT] != reconnects) {
                reconnects = ph[VPMS_CAN_PH_RECONNECT];
                can_judge_back(&res->judge);
            }
        }
        judge_tick(&res->judge, &out);
        track_truth(&out, k, n_ticks, 1000000 / (int64_t)cfg.imu_rate_hz);
        res->digest = can_run_digest(res->digest, &out);
        ++res->ticks;
    }
    can_runner_send_flow(&g_runner, INT64_MAX / 2);   /* release a waiting producer */
    can_runner_poll(&g_runner);                       /* count what is still in flight */
    can_runner_health(&g_runner, res->ph);
    res->sensor_fault = g_runner.sensor_fault;
    res->tx_failed = g_runner.tx_failed;
    res->queue_full = g_runner.queue_full;
    res->samples = g_runner.samples_in;
    for (int s = 0; s < CAN_N_S; ++s) {
        res->gap_max_us[s] = g_runner.gap_max_ns[s] / 1000;
    }
    finish(res, &out);
    return VPMS_OK;
}

int can_run_socket(const char *iface, const can_run_opts_t *o, can_run_result_t *res, FILE *log)
{
    static const unsigned pdus[6] = { VPMS_CAN_PDU_IMU1, VPMS_CAN_PDU_IMU2, VPMS_CAN_PDU_DS,
                                      VPMS_CAN_PDU_NS_PV, VPMS_CAN_PDU_NS_ATT01,
                                      VPMS_CAN_PDU_NS_ATT2 };
    static can_socket_t sock;
    can_bus_t bus;
    if (can_socket_open(&sock, iface, pdus, 6u, &bus) != 0) {
        fprintf(log, "vpms-can-run: cannot open CAN FD socket on %s: %s\n", iface, strerror(errno));
        return 1;
    }
    const vpms_status_t st = can_run_bus(o, &bus, NULL, NULL, res);
    can_socket_close(&sock);
    if (st != VPMS_OK) {
        fprintf(log, "vpms-can-run: setup failed: %s\n", vpms_status_str(st));
        return 1;
    }
    return 0;
}

int can_run_monitor(const char *iface, const can_run_opts_t *o, can_run_result_t *res, FILE *log)
{
    static const unsigned pdus[6] = { VPMS_CAN_PDU_OUT_DV, VPMS_CAN_PDU_OUT_AD,
                                      VPMS_CAN_PDU_OUT_SIG, VPMS_CAN_PDU_OUT_REL,
                                      VPMS_CAN_PDU_OUT_RELSIG, VPMS_CAN_PDU_OUT_INTEG };
    static can_socket_t sock;
    static vpms_can_rx_t rx;
    memset(res, 0, sizeof *res);
    vpms_config_t cfg;
    int64_t n_ticks = 0;
    const vpms_status_t st = setup(o, &cfg, &n_ticks);
    if (st != VPMS_OK) {
        fprintf(log, "vpms-can-run: setup failed: %s\n", vpms_status_str(st));
        return 1;
    }
    can_bus_t bus;
    if (can_socket_open(&sock, iface, pdus, 6u, &bus) != 0) {
        fprintf(log, "vpms-can-run: cannot open CAN FD socket on %s: %s\n", iface, strerror(errno));
        return 1;
    }
    const int64_t per = 1000000 / (int64_t)cfg.imu_rate_hz;
    const int64_t last_us = (n_ticks - n_ticks % (int64_t)cfg.filter_divisor) * per;
    vpms_can_rx_init(&rx);
    can_judge_init(&res->judge, o);
    if (o->csv != NULL) {
        can_run_csv_header(o->csv);
    }
    vpms_output_t cur;
    memset(&cur, 0, sizeof cur);
    unsigned mask = 0u, faults = 0u;   /* PDUs of cur seen; of them flagged FAULT */
    int idle_ms = 0;
    while (idle_ms < (res->monitor_sets > 0u ? 3000 : 60000)) {
        vpms_can_frame_t f;
        int64_t rx_ns;
        const int r = bus.recv(bus.ctx, &f, &rx_ns, 100);
        if (r == CAN_BUS_RESYNC) {
            vpms_can_rx_resync(&rx);
            can_judge_back(&res->judge);
            mask = 0u;
            continue;
        }
        if (r != CAN_BUS_FRAME) {
            idle_ms += 100;
            continue;
        }
        unsigned pdu;
        vpms_can_payload_t p;
        if (vpms_can_rx_frame(&rx, &f, &pdu, &p) != VPMS_OK) {
            continue;
        }
        if (mask != 0u && p.t_us != cur.t_us) {
            mask = 0u;   /* the previous set lost a PDU */
        }
        if (mask == 0u) {
            faults = 0u;
        }
        if (vpms_can_decode_output(pdu, &p, &cur) != VPMS_OK) {
            continue;
        }
        mask |= 1u << (pdu - (unsigned)VPMS_CAN_PDU_OUT_DV);
        faults += (p.status & VPMS_CAN_STATUS_FAULT) != 0u;
        if (mask != 0x3Fu) {
            continue;
        }
        mask = 0u;
        idle_ms = 0;
        ++res->monitor_sets;
        res->monitor_status_mismatch += cur.valid ? faults : 6u - faults;
        sim_truth_t tr;
        if (sim_truth_eval(&g_sc, cur.t_us, &tr) == VPMS_OK) {
            can_judge_add(&res->judge, &cur, &tr);
        }
        cur.tick = (uint64_t)(cur.t_us / per);   /* the bus has no tick: t on the IMU grid */
        cur.filter_updated = 1;
        res->last = cur;
        if (o->csv != NULL) {
            can_run_csv_row(o->csv, &cur);
        }
        if (cur.t_us >= last_us) {
            break;
        }
    }
    for (unsigned k = 0; k < 6u; ++k) {
        res->monitor_lost += rx.e2e[pdus[k]].lost;
    }
    if (bus.counters != NULL) {
        bus.counters(bus.ctx, res->ph);
    }
    can_socket_close(&sock);
    can_judge_finish(&res->judge);
    return 0;
}

static void csv3(FILE *f, const char *name, const char *unit)
{
    fprintf(f, ",%s_x_%s,%s_y_%s,%s_z_%s", name, unit, name, unit, name, unit);
}

void can_run_csv_header(FILE *f)
{
    fprintf(f, "t_s,tick,filter_updated");
    csv3(f, "disp", "m");
    csv3(f, "vel", "mps");
    csv3(f, "acc", "mps2");
    csv3(f, "dyn_disp", "m");
    csv3(f, "disp_sigma", "m");
    csv3(f, "vel_sigma", "mps");
    csv3(f, "vel_rel", "mps");
    csv3(f, "acc_rel", "mps2");
    csv3(f, "vel_rel_sigma", "mps");
    csv3(f, "acc_rel_sigma", "mps2");
    fprintf(f, ",valid,integrity,ds_age_s\n");
}

static void csv_v3(FILE *f, const double v[3])
{
    fprintf(f, ",%.9g,%.9g,%.9g", v[0], v[1], v[2]);
}

void can_run_csv_row(FILE *f, const vpms_output_t *o)
{
    fprintf(f, "%.9g,%llu,%d", (double)o->t_us * 1e-6, (unsigned long long)o->tick,
            o->filter_updated ? 1 : 0);
    csv_v3(f, o->disp_body1_m);
    csv_v3(f, o->vel_body1_mps);
    csv_v3(f, o->acc_body1_mps2);
    csv_v3(f, o->dyn_disp_body1_m);
    csv_v3(f, o->disp_sigma_m);
    csv_v3(f, o->vel_sigma_mps);
    csv_v3(f, o->vel_rel_body1_mps);
    csv_v3(f, o->acc_rel_body1_mps2);
    csv_v3(f, o->vel_rel_sigma_mps);
    csv_v3(f, o->acc_rel_sigma_mps2);
    fprintf(f, ",%d,0x%x,%.9g\n", o->valid ? 1 : 0, (unsigned)o->integrity, o->ds_age_s);
}

/* The judgement's fields of a RESULT line. */
static void print_judge(FILE *f, const can_judge_t *j)
{
    fprintf(f, " judged=%llu valid=%llu valid_beyond_5sigma=%llu worst_valid_ratio=%.3g",
            (unsigned long long)j->judged, (unsigned long long)j->valid,
            (unsigned long long)j->valid_beyond, j->worst_ratio);
    if (j->back_us != INT64_MIN) {
        fprintf(f, " back_s=%.3f recover_s=%.3f", (double)j->back_us * 1e-6,
                j->recovered_us != INT64_MIN ? (double)(j->recovered_us - j->back_us) * 1e-6 : -1.0);
    }
    fprintf(f, " win_from_s=%.3f win_to_s=%.3f win_n=%llu win_valid=%llu win_rms_max=%.6g",
            (double)j->from_us * 1e-6, (double)j->to_us * 1e-6, (unsigned long long)j->win_n,
            (unsigned long long)j->win_valid, j->win_rms_max);
}

void can_run_print_monitor(FILE *f, const can_run_result_t *r)
{
    fprintf(f, "RESULT monitor sets=%llu status_mismatch=%llu lost=%llu reconnect=%u",
            (unsigned long long)r->monitor_sets, (unsigned long long)r->monitor_status_mismatch,
            (unsigned long long)r->monitor_lost, r->ph[VPMS_CAN_PH_RECONNECT]);
    print_judge(f, &r->judge);
    fprintf(f, " last_t_s=%.3f last_valid=%d last_integrity=0x%x last_ds_age_s=%.3f\n",
            (double)r->last.t_us * 1e-6, r->last.valid, (unsigned)r->last.integrity,
            r->last.ds_age_s);
}

void can_run_print(FILE *f, const char *tag, const can_run_result_t *r)
{
    static const char *const ph_name[VPMS_CAN_N_PH] = {
        "frames", "crc", "repeated", "lost", "length", "reassembly", "incomplete",
        "timeout", "bus_off", "err_passive", "overflow", "reconnect"
    };
    fprintf(f, "RESULT %s ticks=%llu digest=%016llx step_errors=%u samples=%llu", tag,
            (unsigned long long)r->ticks, (unsigned long long)r->digest, r->step_errors,
            (unsigned long long)r->samples);
    for (int i = 0; i < VPMS_CAN_N_PH; ++i) {
        fprintf(f, " %s=%u", ph_name[i], r->ph[i]);
    }
    static const char *const sn[VPMS_N_SENSORS] = { "imu1", "imu2", "ds", "ns" };
    for (int s = 0; s < VPMS_N_SENSORS; ++s) {
        fprintf(f, " %s_accepted=%u %s_missing=%u %s_rejected=%u", sn[s], r->health[s].accepted,
                sn[s], r->health[s].missing, sn[s],
                r->health[s].rejected_time + r->health[s].rejected_late +
                    r->health[s].rejected_full + r->health[s].rejected_range +
                    r->health[s].rejected_nonfinite);
    }
    fprintf(f, " queue_full=%u tx_failed=%u gap_max_us_imu1=%lld disp_x=%.17g", r->queue_full,
            r->tx_failed, (long long)r->gap_max_us[CAN_S_IMU1], r->last.disp_body1_m[0]);
    fprintf(f, " disp_err_x=%.6g disp_err_y=%.6g disp_err_z=%.6g disp_err_max=%.6g",
            r->disp_err_rms_last1s_m[0], r->disp_err_rms_last1s_m[1], r->disp_err_rms_last1s_m[2],
            r->disp_err_max_m);
    print_judge(f, &r->judge);
    fprintf(f, "\n");
}
