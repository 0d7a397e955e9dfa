/*
 * CAN runner (issue 7) on an in-memory bus: the scenario's frames (tools/can/
 * can_sim) fed to the lockstep runner give the offline run's outputs bit for bit
 * (CAN FD and classic, frames of different sensors interleaved at random), and
 * injected faults (corrupted CRC, repeated frames, lost DS frames) are counted
 * exactly. The real-kernel version of this test is test/can/qemu-test.sh.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can/can_run.h"
#include "can/can_sim.h"
#include "rng.h"

typedef struct {
    can_sim_t *prod;
    vpms_can_frame_t buf[600];
    size_t n, pos;
    int64_t now_ns;
    int shuffle;
    rng_t rng;
    int64_t drop_ds_from_us, drop_ds_to_us;   /* DS frames of samples in [from, to) lost */
    unsigned dropped;
    uint64_t flows;
    /* a monitor decoding the runner's output frames (what a recorder on the bus sees) */
    vpms_can_rx_t mon;
    vpms_output_t seen;       /* the last output, assembled from its PDUs */
    uint64_t out_sets;        /* OUT_INTEG PDUs decoded */
    uint64_t fault_frames;    /* output frames flagged FAULT */
} loop_t;

static can_sim_t g_prod;
static loop_t g_loop;

/* Merge the batch at random, keeping each CAN id's own order. */
static void shuffle_batch(loop_t *L)
{
    vpms_can_frame_t out[600];
    size_t next[600];
    uint32_t ids[64];
    size_t nid = 0;
    for (size_t i = 0; i < L->n; ++i) {
        size_t j = 0;
        while (j < nid && ids[j] != L->buf[i].id) {
            ++j;
        }
        if (j == nid) {
            ids[nid++] = L->buf[i].id;
        }
    }
    for (size_t j = 0; j < nid; ++j) {
        next[j] = 0;
    }
    for (size_t k = 0; k < L->n; ++k) {
        for (;;) {
            const size_t j = (size_t)(rng_u64(&L->rng) % nid);
            /* the next frame of id j at or after next[j] */
            size_t i = next[j];
            while (i < L->n && L->buf[i].id != ids[j]) {
                ++i;
            }
            if (i < L->n) {
                out[k] = L->buf[i];
                next[j] = i + 1;
                break;
            }
        }
    }
    memcpy(L->buf, out, sizeof out[0] * L->n);
}

static int loop_recv(void *ctx, vpms_can_frame_t *f, int64_t *rx_ns, int timeout_ms)
{
    loop_t *L = ctx;
    while (L->pos >= L->n && L->prod->k <= L->prod->n_ticks) {
        int64_t t;
        L->n = can_sim_next(L->prod, L->buf, 600, &t);
        L->pos = 0;
        size_t w = 0;
        for (size_t i = 0; i < L->n; ++i) {
            unsigned pdu;
            int classic;
            if (vpms_can_lookup(L->buf[i].id, &pdu, &classic) == VPMS_OK &&
                pdu == VPMS_CAN_PDU_DS && t >= L->drop_ds_from_us && t < L->drop_ds_to_us) {
                ++L->dropped;
                continue;
            }
            L->buf[w++] = L->buf[i];
        }
        L->n = w;
        if (L->shuffle && L->n > 1) {
            shuffle_batch(L);
        }
    }
    if (L->pos >= L->n) {
        L->now_ns += (int64_t)timeout_ms * 1000000;
        return CAN_BUS_TIMEOUT;
    }
    *f = L->buf[L->pos++];
    L->now_ns += 1000;
    *rx_ns = L->now_ns;
    return CAN_BUS_FRAME;
}

static int loop_send(void *ctx, const vpms_can_frame_t *f)
{
    loop_t *L = ctx;
    if (f->id == vpms_can_pdu_info(VPMS_CAN_PDU_FLOW)->id) {
        ++L->flows;
    }
    unsigned pdu;
    vpms_can_payload_t p;
    if (vpms_can_rx_frame(&L->mon, f, &pdu, &p) == VPMS_OK &&
        vpms_can_decode_output(pdu, &p, &L->seen) == VPMS_OK) {
        L->out_sets += pdu == VPMS_CAN_PDU_OUT_INTEG;
        L->fault_frames += (p.status & VPMS_CAN_STATUS_FAULT) != 0u;
    }
    return 0;
}

static int64_t loop_wall(void *ctx)
{
    return ((loop_t *)ctx)->now_ns;
}

static void run_case(double duration, int classic, int shuffle, unsigned crc, unsigned rep,
                     int64_t drop_from, int64_t drop_to, can_run_result_t *off,
                     can_run_result_t *bus_res)
{
    can_sim_opts_t so;
    can_sim_opts_default(&so);
    so.seed = 5u;
    so.duration_s = duration;
    so.classic = classic;
    so.fault_crc = crc;
    so.fault_repeat = rep;
    assert_int_equal(can_sim_init(&g_prod, &so), VPMS_OK);
    memset(&g_loop, 0, sizeof g_loop);
    g_loop.prod = &g_prod;
    g_loop.shuffle = shuffle;
    rng_seed(&g_loop.rng, 99u);
    vpms_can_rx_init(&g_loop.mon);
    g_loop.drop_ds_from_us = drop_from;
    g_loop.drop_ds_to_us = drop_to;
    can_bus_t bus = { &g_loop, loop_recv, loop_send, NULL, loop_wall };
    can_run_opts_t ro;
    can_run_opts_default(&ro);
    ro.seed = 5u;
    ro.duration_s = duration;
    assert_int_equal(can_run_offline(&ro, off), VPMS_OK);
    assert_int_equal(can_run_bus(&ro, &bus, NULL, NULL, bus_res), VPMS_OK);
    assert_int_equal(bus_res->ticks, off->ticks);
    assert_int_equal(g_prod.crc_done, crc);
    assert_int_equal(g_prod.repeat_done, rep);
}

static void assert_clean(const can_run_result_t *off, const can_run_result_t *r)
{
    assert_int_equal(r->digest, off->digest);
    assert_memory_equal(r->health, off->health, sizeof r->health);
    for (int i = VPMS_CAN_PH_CRC; i < VPMS_CAN_N_PH; ++i) {
        assert_int_equal(r->ph[i], 0u);
    }
    assert_int_equal(r->step_errors, off->step_errors);
}

/* The last output as the monitor decoded it from the bus equals the runner's:
 * values bit for bit, integrity and counters exactly, ds_age to its 1 ms step. */
static void assert_monitor_saw(const can_run_result_t *r)
{
    const vpms_output_t *a = &g_loop.seen, *b = &r->last;
    assert_int_equal(g_loop.mon.e2e[VPMS_CAN_PDU_OUT_INTEG].lost, 0u);
    assert_int_equal(a->t_us, b->t_us);
    assert_memory_equal(a->disp_body1_m, b->disp_body1_m, sizeof b->disp_body1_m);
    assert_memory_equal(a->dyn_disp_body1_m, b->dyn_disp_body1_m, sizeof b->dyn_disp_body1_m);
    assert_memory_equal(a->vel_sigma_mps, b->vel_sigma_mps, sizeof b->vel_sigma_mps);
    assert_memory_equal(a->vel_rel_body1_mps, b->vel_rel_body1_mps, sizeof b->vel_rel_body1_mps);
    assert_memory_equal(a->acc_rel_body1_mps2, b->acc_rel_body1_mps2, sizeof b->acc_rel_body1_mps2);
    assert_memory_equal(a->vel_rel_sigma_mps, b->vel_rel_sigma_mps, sizeof b->vel_rel_sigma_mps);
    assert_memory_equal(a->acc_rel_sigma_mps2, b->acc_rel_sigma_mps2, sizeof b->acc_rel_sigma_mps2);
    assert_memory_equal(&a->counters, &b->counters, sizeof b->counters);
    assert_int_equal(a->integrity, b->integrity);
    assert_int_equal(a->valid, b->valid);
    assert_true(fabs(a->ds_age_s - b->ds_age_s) <= 0.5e-3 + 1e-12);
    /* health goes out every 10th update: the last one sent, not necessarily the last tick */
}

static void test_fd_lockstep_equals_offline(void **state)
{
    (void)state;
    can_run_result_t off, r;
    run_case(3.0, 0, 0, 0, 0, -1, -1, &off, &r);
    assert_clean(&off, &r);
    /* 3001 ticks: 2 x 3001 IMU + 301 DS + 31 x 3 NS frames */
    assert_int_equal(r.ph[VPMS_CAN_PH_FRAMES], 2u * 3001u + 301u + 3u * 31u);
    assert_int_equal(r.samples, 2u * 3001u + 301u + 31u);
    assert_int_equal(r.health[VPMS_SENSOR_IMU1].accepted, 3001u);
    assert_int_equal(r.health[VPMS_SENSOR_IMU1].missing, 0u);
    assert_true(g_loop.flows >= 300u);
    assert_int_equal(g_loop.out_sets, 301u);   /* one output set per filter update */
    assert_monitor_saw(&r);
    assert_true(r.last.valid);
    assert_true(g_loop.seen.ds_age_s <= 0.011);
    assert_true(g_loop.fault_frames % 6u == 0u);
    /* the monitor's CSV: vpms-log2csv's column names where they exist, the values back */
    FILE *f = tmpfile();
    assert_non_null(f);
    g_loop.seen.tick = 3000u;          /* what the monitor sets: t / IMU period */
    g_loop.seen.filter_updated = 1;
    can_run_csv_header(f);
    can_run_csv_row(f, &g_loop.seen);
    rewind(f);
    char head[1024], row[1024];
    assert_non_null(fgets(head, sizeof head, f));
    assert_non_null(fgets(row, sizeof row, f));
    fclose(f);
    static const char lcm_cols[] =
        "t_s,tick,filter_updated,disp_x_m,disp_y_m,disp_z_m,vel_x_mps,vel_y_mps,vel_z_mps,"
        "acc_x_mps2,acc_y_mps2,acc_z_mps2,dyn_disp_x_m,dyn_disp_y_m,dyn_disp_z_m,"
        "disp_sigma_x_m,disp_sigma_y_m,disp_sigma_z_m,vel_sigma_x_mps,vel_sigma_y_mps,"
        "vel_sigma_z_mps,";   /* vpms-log2csv's outputs.csv up to acc_sigma (not on the bus) */
    assert_true(strncmp(head, lcm_cols, sizeof lcm_cols - 1u) == 0);
    assert_non_null(strstr(head, ",vel_rel_x_mps,"));
    assert_non_null(strstr(head, ",acc_rel_sigma_z_mps2,valid,integrity,ds_age_s\n"));
    double t_s, dx;
    long long tick;
    int upd;
    assert_int_equal(sscanf(row, "%lf,%lld,%d,%lf", &t_s, &tick, &upd, &dx), 4);
    assert_true(fabs(t_s - 3.0) < 1e-12);
    assert_int_equal(tick, 3000);
    assert_int_equal(upd, 1);
    assert_true(fabs(dx - g_loop.seen.disp_body1_m[0]) <= 1e-8 * fabs(dx));
    const char *tail = strrchr(row, ',');
    assert_non_null(tail);
    assert_true(fabs(atof(tail + 1) - g_loop.seen.ds_age_s) < 1e-9);
    assert_non_null(strstr(row, ",1,0x0,"));   /* valid, no reasons */
}

static void test_classic_shuffled_equals_offline(void **state)
{
    (void)state;
    can_run_result_t off, r;
    run_case(2.0, 1, 1, 0, 0, -1, -1, &off, &r);
    assert_clean(&off, &r);
    assert_int_equal(r.samples, 2u * 2001u + 201u + 21u);
    assert_int_equal(r.ph[VPMS_CAN_PH_FRAMES], 10u * 2u * 2001u + 6u * 201u + 26u * 21u);
}

static void test_faults_counted(void **state)
{
    (void)state;
    can_run_result_t off, r;
    run_case(3.0, 0, 1, 5, 4, 1000000, 1200000, &off, &r);
    assert_int_not_equal(r.digest, off.digest);
    assert_int_equal(r.ph[VPMS_CAN_PH_CRC], 5u);
    assert_int_equal(r.ph[VPMS_CAN_PH_REPEATED], 4u);
    assert_int_equal(g_loop.dropped, 20u);
    /* lost: the 5 corrupted IMU1 frames and the 20 DS frames that never came */
    assert_int_equal(r.ph[VPMS_CAN_PH_LOST], 5u + 20u);
    assert_int_equal(r.health[VPMS_SENSOR_IMU1].accepted, 3001u - 5u);
    assert_int_equal(r.health[VPMS_SENSOR_IMU1].missing, 5u);
    assert_int_equal(r.health[VPMS_SENSOR_IMU2].accepted, 3001u);  /* repeats dropped */
    assert_int_equal(r.health[VPMS_SENSOR_IMU2].missing, 0u);
    assert_int_equal(r.health[VPMS_SENSOR_DS].accepted, off.health[VPMS_SENSOR_DS].accepted - 20u);
    assert_int_equal(r.ph[VPMS_CAN_PH_TIMEOUT], 0u);   /* later data showed them lost */
    /* judged on every filter update: never valid beyond 5 sigma, the same as offline */
    assert_int_equal(r.judge.judged, 301u);
    assert_int_equal(r.judge.valid_beyond, 0u);
    assert_true(r.judge.worst_ratio > 0.0 && r.judge.worst_ratio <= 5.0);
    assert_int_equal(off.judge.judged, 301u);
    assert_int_equal(off.judge.valid_beyond, 0u);
    assert_int_equal(r.judge.win_n, 201u);   /* default window: the last 2 s */
    assert_true(r.judge.win_valid > 0u && r.judge.win_rms_max < 0.1);
}

static void test_stall_timeout(void **state)
{
    (void)state;
    /* DS gone after 1.5 s: later samples never show the loss, the deadline does */
    can_run_result_t off, r;
    run_case(2.0, 0, 0, 0, 0, 1500000, 99000000, &off, &r);
    assert_int_equal(g_loop.dropped, 51u);
    assert_int_equal(r.ph[VPMS_CAN_PH_TIMEOUT], 51u);
    assert_int_equal(r.health[VPMS_SENSOR_IMU1].accepted, 2001u);
    assert_int_equal(r.health[VPMS_SENSOR_DS].accepted, off.health[VPMS_SENSOR_DS].accepted - 51u);
    /* on the bus: the output flagged DS-stale, with the DS age of the outage */
    assert_monitor_saw(&r);
    assert_false(g_loop.seen.valid);
    assert_true(g_loop.seen.integrity & VPMS_INV_DS_STALE);
    assert_true(g_loop.seen.ds_age_s > 0.49 && g_loop.seen.ds_age_s < 0.52);
    /* the six frames of an invalid output are all flagged, the last one among them */
    assert_true(g_loop.fault_frames >= 6u && g_loop.fault_frames % 6u == 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fd_lockstep_equals_offline),
        cmocka_unit_test(test_classic_shuffled_equals_offline),
        cmocka_unit_test(test_faults_counted),
        cmocka_unit_test(test_stall_timeout),
    };
    return cmocka_run_group_tests_name("can_runner", tests, NULL, NULL);
}
