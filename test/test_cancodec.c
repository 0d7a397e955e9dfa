/*
 * CAN codec (issue 7): CRC check values, FD and classic round trips (bit-exact
 * doubles), classic reassembly under random interleavings of the sensors, every
 * E2E fault detected and counted, and the DBC file (port/socketcan/vpms.dbc,
 * parsed here with an independent small parser) decoding the codec's frames.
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

#include "rng.h"
#include "vpms/cancodec.h"

/* ---- helpers -------------------------------------------------------------- */

static double any_double(rng_t *r)
{
    /* mostly sensor-like values, sometimes awkward bit patterns */
    switch (rng_u64(r) % 6u) {
    case 0: return -0.0;
    case 1: return 4.9406564584124654e-324;   /* smallest subnormal */
    case 2: return -1.7976931348623157e308;
    default: return rng_normal(r) * pow(10.0, (double)(int)(rng_u64(r) % 13u) - 6.0);
    }
}

static void rand_imu(rng_t *r, int64_t t, vpms_imu_sample_t *s)
{
    s->t_us = t;
    for (int i = 0; i < 3; ++i) {
        s->w_body_rad_s[i] = any_double(r);
        s->f_body_mps2[i] = any_double(r);
    }
}

static void rand_ds(rng_t *r, int64_t t, vpms_ds_sample_t *s)
{
    s->t_us = t;
    for (int i = 0; i < 3; ++i) {
        s->r_k2_ns_m[i] = any_double(r);
    }
}

static void rand_ns(rng_t *r, int64_t t, vpms_ns_sample_t *s)
{
    s->t_us = t;
    for (int i = 0; i < 3; ++i) {
        s->r_ecef_m[i] = any_double(r);
        s->u_ecef_mps[i] = any_double(r);
        for (int j = 0; j < 3; ++j) {
            s->a_ns_to_ecef[i][j] = any_double(r);
        }
    }
}

static int same_bits(const void *a, const void *b, size_t n)
{
    return memcmp(a, b, n) == 0;
}

static uint32_t sum_e2e(const vpms_can_rx_t *rx, size_t field)
{
    uint32_t s = 0;
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        s += ((const uint32_t *)&rx->e2e[k])[field];
    }
    return s;
}
#define E2E(rx, f) sum_e2e((rx), offsetof(vpms_can_e2e_t, f) / sizeof(uint32_t))

/* ---- CRCs ----------------------------------------------------------------- */

static void test_crc_check_values(void **state)
{
    (void)state;
    const uint8_t msg[9] = { '1', '2', '3', '4', '5', '6', '7', '8', '9' };
    /* catalogue check values: CRC-16/CCITT-FALSE 0x29B1, CRC-8/SAE-J1850 0x4B */
    assert_int_equal(vpms_can_crc16(0xFFFFu, msg, 9), 0x29B1);
    assert_int_equal(vpms_can_crc8(0xFFu, msg, 9) ^ 0xFFu, 0x4B);
    /* AUTOSAR E2E library example: CRC8 SAE J1850 of 00 00 00 00 is 0x59 */
    const uint8_t z[4] = { 0, 0, 0, 0 };
    assert_int_equal(vpms_can_crc8(0xFFu, z, 4) ^ 0xFFu, 0x59);
    /* split computation continues the register */
    assert_int_equal(vpms_can_crc16(vpms_can_crc16(0xFFFFu, msg, 4), msg + 4, 5), 0x29B1);
}

/* ---- round trips ---------------------------------------------------------- */

static void roundtrip(int classic)
{
    rng_t r;
    rng_seed(&r, classic ? 72u : 71u);
    vpms_can_tx_t tx;
    vpms_can_rx_t rx;
    vpms_can_tx_init(&tx);
    vpms_can_rx_init(&rx);
    vpms_can_frame_t fr[40];
    size_t n;
    vpms_can_sample_t got;
    for (int rep = 0; rep < 300; ++rep) {          /* > 256: FD counters wrap */
        const int64_t t = (int64_t)rep * 1000 - 5000 + (rep == 7 ? INT64_MAX / 2 : 0);
        vpms_imu_sample_t imu;
        rand_imu(&r, t, &imu);
        const int which = rep % 2;
        assert_int_equal(vpms_can_encode_imu(&tx, which, &imu, (uint8_t)rep, classic, fr, 40, &n),
                         VPMS_OK);
        assert_int_equal(n, classic ? 10u : 1u);
        for (size_t i = 0; i + 1 < n; ++i) {
            assert_int_equal(vpms_can_rx_sample(&rx, &fr[i], &got, NULL, NULL), VPMS_E_EMPTY);
        }
        assert_int_equal(vpms_can_rx_sample(&rx, &fr[n - 1], &got, NULL, NULL), VPMS_OK);
        assert_int_equal(got.kind, VPMS_CAN_SAMPLE_IMU);
        assert_int_equal(got.which, which);
        assert_int_equal(got.status, (uint8_t)rep);
        assert_true(same_bits(&got.u.imu, &imu, sizeof imu));

        vpms_ds_sample_t ds;
        rand_ds(&r, t, &ds);
        assert_int_equal(vpms_can_encode_ds(&tx, &ds, 0u, classic, fr, 40, &n), VPMS_OK);
        assert_int_equal(n, classic ? 6u : 1u);
        for (size_t i = 0; i < n; ++i) {
            assert_int_equal(vpms_can_rx_sample(&rx, &fr[i], &got, NULL, NULL),
                             i + 1 < n ? VPMS_E_EMPTY : VPMS_OK);
        }
        assert_int_equal(got.kind, VPMS_CAN_SAMPLE_DS);
        assert_true(same_bits(&got.u.ds, &ds, sizeof ds));

        vpms_ns_sample_t ns;
        rand_ns(&r, t, &ns);
        assert_int_equal(vpms_can_encode_ns(&tx, &ns, 0u, classic, fr, 40, &n), VPMS_OK);
        assert_int_equal(n, classic ? 26u : 3u);
        for (size_t i = 0; i < n; ++i) {
            assert_int_equal(vpms_can_rx_sample(&rx, &fr[i], &got, NULL, NULL),
                             i + 1 < n ? VPMS_E_EMPTY : VPMS_OK);
        }
        assert_int_equal(got.kind, VPMS_CAN_SAMPLE_NS);
        assert_true(same_bits(&got.u.ns, &ns, sizeof ns));
    }
    uint32_t ph[VPMS_CAN_N_PH];
    vpms_can_rx_totals(&rx, ph);
    assert_int_equal(ph[VPMS_CAN_PH_FRAMES], classic ? 300u * (10 + 6 + 26) : 300u * 5);
    for (int i = VPMS_CAN_PH_CRC; i <= VPMS_CAN_PH_INCOMPLETE; ++i) {
        assert_int_equal(ph[i], 0u);
    }
    assert_int_equal(rx.unknown_id, 0u);
}

static void test_roundtrip_fd(void **state)
{
    (void)state;
    roundtrip(0);
}

static void test_roundtrip_classic(void **state)
{
    (void)state;
    roundtrip(1);
}

static void test_output_roundtrip(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 73u);
    vpms_output_t out;
    memset(&out, 0, sizeof out);
    out.t_us = 123456789;
    for (int i = 0; i < 3; ++i) {
        out.disp_body1_m[i] = any_double(&r);
        out.vel_body1_mps[i] = any_double(&r);
        out.acc_body1_mps2[i] = any_double(&r);
        out.dyn_disp_body1_m[i] = any_double(&r);
        out.disp_sigma_m[i] = any_double(&r);
        out.vel_sigma_mps[i] = any_double(&r);
        out.vel_rel_body1_mps[i] = any_double(&r);
        out.acc_rel_body1_mps2[i] = any_double(&r);
        out.vel_rel_sigma_mps[i] = any_double(&r);
        out.acc_rel_sigma_mps2[i] = any_double(&r);
    }
    for (int s = 0; s < VPMS_N_SENSORS; ++s) {
        out.health[s].accepted = (uint32_t)rng_u64(&r);
        out.health[s].missing = 0xFFFFFFFFu - (uint32_t)s;
        out.health[s].rejected_gate = (uint32_t)s + 1u;
        out.health[s].rejected_stuck = 7u * (uint32_t)s + 3u;
    }
    out.integrity = VPMS_INV_COAST_IMU2 | VPMS_INV_SETTLING;
    out.valid = 0;
    out.ds_age_s = 0.5;
    out.counters.resets[VPMS_IMU1] = 2u;
    out.counters.coasted_ticks[VPMS_IMU2] = 0xFFFFFFFFu;
    for (int classic = 0; classic <= 1; ++classic) {
        vpms_can_tx_t tx;
        vpms_can_rx_t rx;
        vpms_can_tx_init(&tx);
        vpms_can_rx_init(&rx);
        vpms_can_frame_t fr[96];
        size_t n;
        assert_int_equal(vpms_can_encode_output(&tx, &out, 1, classic, fr, 6, &n), VPMS_E_SIZE);
        assert_int_equal(tx.counter[VPMS_CAN_PDU_OUT_DV], 0u);   /* untouched */
        assert_int_equal(vpms_can_encode_output(&tx, &out, 1, classic, fr, classic ? 89u : 9u, &n),
                         VPMS_E_SIZE);   /* one frame short */
        assert_int_equal(vpms_can_encode_output(&tx, &out, 1, classic, fr, 96, &n), VPMS_OK);
        assert_int_equal(n, classic ? 5u * 10u + 8u + 4u * 8u : 10u);
        vpms_output_t dec;
        memset(&dec, 0, sizeof dec);
        unsigned seen = 0;
        for (size_t i = 0; i < n; ++i) {
            unsigned pdu;
            vpms_can_payload_t p;
            const vpms_status_t st = vpms_can_rx_frame(&rx, &fr[i], &pdu, &p);
            if (st == VPMS_E_EMPTY) {
                continue;
            }
            assert_int_equal(st, VPMS_OK);
            assert_int_equal(p.t_us, out.t_us);
            /* output frames flag themselves FAULT while the output is invalid */
            assert_int_equal(p.status, pdu <= VPMS_CAN_PDU_OUT_INTEG ? VPMS_CAN_STATUS_FAULT : 0u);
            assert_int_equal(vpms_can_decode_output(pdu, &p, &dec), VPMS_OK);
            ++seen;
            for (int a = 0; a < 3; ++a) {
                if (pdu == VPMS_CAN_PDU_OUT_DV) {
                    assert_true(same_bits(&p.f64[a], &out.disp_body1_m[a], 8));
                    assert_true(same_bits(&p.f64[3 + a], &out.vel_body1_mps[a], 8));
                } else if (pdu == VPMS_CAN_PDU_OUT_AD) {
                    assert_true(same_bits(&p.f64[a], &out.acc_body1_mps2[a], 8));
                    assert_true(same_bits(&p.f64[3 + a], &out.dyn_disp_body1_m[a], 8));
                } else if (pdu == VPMS_CAN_PDU_OUT_SIG) {
                    assert_true(same_bits(&p.f64[a], &out.disp_sigma_m[a], 8));
                    assert_true(same_bits(&p.f64[3 + a], &out.vel_sigma_mps[a], 8));
                } else if (pdu == VPMS_CAN_PDU_OUT_REL) {
                    assert_true(same_bits(&p.f64[a], &out.vel_rel_body1_mps[a], 8));
                    assert_true(same_bits(&p.f64[3 + a], &out.acc_rel_body1_mps2[a], 8));
                } else if (pdu == VPMS_CAN_PDU_OUT_RELSIG) {
                    assert_true(same_bits(&p.f64[a], &out.vel_rel_sigma_mps[a], 8));
                    assert_true(same_bits(&p.f64[3 + a], &out.acc_rel_sigma_mps2[a], 8));
                }
            }
            if (pdu == VPMS_CAN_PDU_OUT_INTEG) {
                assert_int_equal(p.u32[VPMS_CAN_IN_VALID], 0u);
                assert_int_equal(p.u32[VPMS_CAN_IN_INTEGRITY], 0x402u);   /* bits 1 and 10 */
                assert_int_equal(p.u32[VPMS_CAN_IN_DS_AGE], 500u);        /* ms */
                assert_int_equal(p.u32[VPMS_CAN_IN_RESETS1], 2u);
                assert_int_equal(p.u32[VPMS_CAN_IN_COASTED2], 0xFFFFFFFFu);
            }
            if (pdu >= VPMS_CAN_PDU_HEALTH_IMU1 && pdu <= VPMS_CAN_PDU_HEALTH_NS) {
                const vpms_sensor_health_t *h = &out.health[pdu - VPMS_CAN_PDU_HEALTH_IMU1];
                assert_int_equal(p.u32[0], h->accepted);
                assert_int_equal(p.u32[5], h->rejected_gate);
                assert_int_equal(p.u32[7], h->missing);
                assert_int_equal(p.u32[8], h->rejected_stuck);
            }
        }
        assert_int_equal(seen, 10u);
        /* the decoded output: every field the frames carry, bit for bit */
        assert_int_equal(dec.t_us, out.t_us);
        assert_true(same_bits(dec.disp_body1_m, out.disp_body1_m, sizeof out.disp_body1_m));
        assert_true(same_bits(dec.vel_body1_mps, out.vel_body1_mps, sizeof out.vel_body1_mps));
        assert_true(same_bits(dec.acc_body1_mps2, out.acc_body1_mps2, sizeof out.acc_body1_mps2));
        assert_true(same_bits(dec.dyn_disp_body1_m, out.dyn_disp_body1_m, sizeof out.dyn_disp_body1_m));
        assert_true(same_bits(dec.disp_sigma_m, out.disp_sigma_m, sizeof out.disp_sigma_m));
        assert_true(same_bits(dec.vel_sigma_mps, out.vel_sigma_mps, sizeof out.vel_sigma_mps));
        assert_true(same_bits(dec.vel_rel_body1_mps, out.vel_rel_body1_mps, sizeof out.vel_rel_body1_mps));
        assert_true(same_bits(dec.acc_rel_body1_mps2, out.acc_rel_body1_mps2,
                              sizeof out.acc_rel_body1_mps2));
        assert_true(same_bits(dec.vel_rel_sigma_mps, out.vel_rel_sigma_mps, sizeof out.vel_rel_sigma_mps));
        assert_true(same_bits(dec.acc_rel_sigma_mps2, out.acc_rel_sigma_mps2,
                              sizeof out.acc_rel_sigma_mps2));
        assert_memory_equal(dec.health, out.health, sizeof out.health);
        assert_memory_equal(&dec.counters, &out.counters, sizeof out.counters);
        assert_int_equal(dec.integrity, out.integrity);
        assert_int_equal(dec.valid, 0);
        assert_true(dec.ds_age_s == 0.5);
    }
}

/* Integrity on the bus with real numbers: ds_age's 1 ms resolution (rounding
 * bound reached, not exceeded), saturation, NaN / negative -> not available;
 * every VPMS_INV_* pattern and the valid flag; non-finite vibration values
 * (NaN payload, infinities) carried bit for bit. */
static void test_output_integrity(void **state)
{
    (void)state;
    /* fixed points: value -> raw -> value */
    static const struct { double age; uint32_t raw; double back; } k[] = {
        { 0.0, 0u, 0.0 },            { -0.0, 0u, 0.0 },
        { 0.00049, 0u, 0.0 },        { 0.00051, 1u, 0.001 },
        { 0.01, 10u, 0.01 },         { 0.0123456, 12u, 0.012 },
        { 1.9996, 2000u, 2.0 },      { 3600.0, 3600000u, 3600.0 },
        { 4294967.2934, 4294967293u, 4294967.293 },
        { 4294967.294, VPMS_CAN_AGE_MAX, 4294967.294 },      /* saturates: "at least" */
        { 1e9, VPMS_CAN_AGE_MAX, 4294967.294 },
        { INFINITY, VPMS_CAN_AGE_MAX, 4294967.294 },
    };
    for (size_t i = 0; i < sizeof k / sizeof k[0]; ++i) {
        assert_int_equal(vpms_can_age_to_raw(k[i].age), k[i].raw);
        assert_true(fabs(vpms_can_age_from_raw(k[i].raw) - k[i].back) <= 1e-6);
    }
    assert_int_equal(vpms_can_age_to_raw(NAN), VPMS_CAN_AGE_NA);
    assert_int_equal(vpms_can_age_to_raw(-1e-9), VPMS_CAN_AGE_NA);
    assert_int_equal(vpms_can_age_to_raw(-INFINITY), VPMS_CAN_AGE_NA);
    assert_true(isnan(vpms_can_age_from_raw(VPMS_CAN_AGE_NA)));
    /* random ages 0..1e6 s: error within half a step, and the bound is reached */
    rng_t r;
    rng_seed(&r, 79u);
    double worst = 0.0;
    for (int i = 0; i < 20000; ++i) {
        const double age = (double)(rng_u64(&r) >> 11) * 0x1p-53 * (i % 2 ? 1e6 : 10.0);
        const double e = fabs(vpms_can_age_from_raw(vpms_can_age_to_raw(age)) - age);
        assert_true(e <= 0.5 * VPMS_CAN_AGE_RES_S + 1e-9);
        worst = fmax(worst, e);
    }
    assert_true(worst > 0.49 * VPMS_CAN_AGE_RES_S);
    /* through frames: every integrity bit pattern, valid or not */
    vpms_can_tx_t tx;
    vpms_can_rx_t rx;
    vpms_can_tx_init(&tx);
    vpms_can_rx_init(&rx);
    vpms_output_t out;
    memset(&out, 0, sizeof out);
    uint64_t qnan_bits = 0x7FF8000000012345ull;
    double qnan;
    memcpy(&qnan, &qnan_bits, sizeof qnan);
    for (uint32_t bits = 0; bits < (1u << 12); bits += 7u) {
        for (int classic = 0; classic <= 1; ++classic) {
            out.t_us = (int64_t)bits * 10000;
            out.integrity = bits;
            out.valid = bits == 0u;
            out.ds_age_s = (double)bits * 0.0107;
            out.vel_rel_body1_mps[0] = qnan;
            out.vel_rel_body1_mps[1] = -INFINITY;
            out.vel_rel_body1_mps[2] = -0.0;
            out.acc_rel_body1_mps2[0] = 12.3456789;
            out.acc_rel_sigma_mps2[2] = NAN;
            vpms_can_frame_t fr[96];
            size_t n;
            assert_int_equal(vpms_can_encode_output(&tx, &out, 0, classic, fr, 96, &n), VPMS_OK);
            assert_int_equal(n, classic ? 58u : 6u);
            vpms_output_t dec;
            memset(&dec, 0xA5, sizeof dec);
            unsigned got = 0;
            for (size_t i = 0; i < n; ++i) {
                unsigned pdu;
                vpms_can_payload_t p;
                const vpms_status_t st = vpms_can_rx_frame(&rx, &fr[i], &pdu, &p);
                if (st == VPMS_E_EMPTY) {
                    continue;
                }
                assert_int_equal(st, VPMS_OK);
                assert_int_equal(p.status, out.valid ? 0u : VPMS_CAN_STATUS_FAULT);
                assert_int_equal(vpms_can_decode_output(pdu, &p, &dec), VPMS_OK);
                got |= 1u << (pdu - VPMS_CAN_PDU_OUT_DV);
            }
            assert_int_equal(got, 0x3Fu);   /* the six output PDUs */
            assert_int_equal(dec.integrity, bits);
            assert_int_equal(dec.valid, bits == 0u);
            assert_true(fabs(dec.ds_age_s - out.ds_age_s) <= 0.5e-3 + 1e-12);
            assert_true(same_bits(dec.vel_rel_body1_mps, out.vel_rel_body1_mps,
                                  sizeof out.vel_rel_body1_mps));
            assert_true(same_bits(dec.acc_rel_body1_mps2, out.acc_rel_body1_mps2,
                                  sizeof out.acc_rel_body1_mps2));
            assert_true(same_bits(dec.acc_rel_sigma_mps2, out.acc_rel_sigma_mps2,
                                  sizeof out.acc_rel_sigma_mps2));
        }
    }
    /* a non-output PDU: refused, out untouched */
    vpms_can_payload_t p;
    memset(&p, 0, sizeof p);
    vpms_output_t before = out;
    assert_int_equal(vpms_can_decode_output(VPMS_CAN_PDU_IMU1, &p, &out), VPMS_E_RANGE);
    assert_int_equal(vpms_can_decode_output(VPMS_CAN_PDU_PORT_HEALTH, &p, &out), VPMS_E_RANGE);
    assert_int_equal(vpms_can_decode_output(VPMS_CAN_N_PDU, &p, &out), VPMS_E_RANGE);
    assert_memory_equal(&before, &out, sizeof out);
    assert_int_equal(vpms_can_decode_output(VPMS_CAN_PDU_OUT_DV, NULL, &out), VPMS_E_NULL);
    assert_int_equal(vpms_can_decode_output(VPMS_CAN_PDU_OUT_DV, &p, NULL), VPMS_E_NULL);
}

/* Classic frames of all four sensors, merged in random interleavings that keep
 * each CAN id's own order (a bus never reorders one transmitter's frames). */
static void test_classic_interleaving(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 74u);
    enum { NS_ = 40 };
    static vpms_can_frame_t stream[4][NS_ * 26];
    static vpms_imu_sample_t imu[2][NS_];
    static vpms_ds_sample_t ds[NS_];
    static vpms_ns_sample_t ns[NS_];
    for (int trial = 0; trial < 25; ++trial) {
        vpms_can_tx_t tx;
        vpms_can_tx_init(&tx);
        size_t len[4] = { 0, 0, 0, 0 }, n;
        for (int k = 0; k < NS_; ++k) {
            const int64_t t = 1000 * k;
            for (int w = 0; w < 2; ++w) {
                rand_imu(&r, t, &imu[w][k]);
                assert_int_equal(vpms_can_encode_imu(&tx, w, &imu[w][k], 0u, 1, stream[w] + len[w],
                                                     26, &n), VPMS_OK);
                len[w] += n;
            }
            rand_ds(&r, t, &ds[k]);
            assert_int_equal(vpms_can_encode_ds(&tx, &ds[k], 0u, 1, stream[2] + len[2], 26, &n),
                             VPMS_OK);
            len[2] += n;
            rand_ns(&r, t, &ns[k]);
            assert_int_equal(vpms_can_encode_ns(&tx, &ns[k], 0u, 1, stream[3] + len[3], 26, &n),
                             VPMS_OK);
            len[3] += n;
        }
        vpms_can_rx_t rx;
        vpms_can_rx_init(&rx);
        size_t pos[4] = { 0, 0, 0, 0 };
        int got_n[4] = { 0, 0, 0, 0 };
        for (;;) {
            size_t left = 0;
            for (int s = 0; s < 4; ++s) {
                left += len[s] - pos[s];
            }
            if (left == 0) {
                break;
            }
            /* pick a stream with probability proportional to what it has left */
            size_t pick = (size_t)(rng_u64(&r) % left);
            int s = 0;
            while (pick >= len[s] - pos[s]) {
                pick -= len[s] - pos[s];
                ++s;
            }
            vpms_can_sample_t got;
            const vpms_status_t st = vpms_can_rx_sample(&rx, &stream[s][pos[s]++], &got, NULL, NULL);
            if (st == VPMS_E_EMPTY) {
                continue;
            }
            assert_int_equal(st, VPMS_OK);
            const int k = got_n[s]++;
            if (got.kind == VPMS_CAN_SAMPLE_IMU) {
                assert_int_equal(got.which, s);
                assert_true(same_bits(&got.u.imu, &imu[s][k], sizeof imu[s][k]));
            } else if (got.kind == VPMS_CAN_SAMPLE_DS) {
                assert_int_equal(s, 2);
                assert_true(same_bits(&got.u.ds, &ds[k], sizeof ds[k]));
            } else {
                assert_int_equal(s, 3);
                assert_true(same_bits(&got.u.ns, &ns[k], sizeof ns[k]));
            }
        }
        for (int s = 0; s < 4; ++s) {
            assert_int_equal(got_n[s], NS_);
        }
        assert_int_equal(E2E(&rx, reassembly) + E2E(&rx, lost) + E2E(&rx, crc), 0u);
    }
}

/* ---- E2E faults ----------------------------------------------------------- */

static void fd_imu_frames(vpms_can_tx_t *tx, int count, vpms_can_frame_t *fr, vpms_imu_sample_t *s)
{
    rng_t r;
    rng_seed(&r, 75u);
    for (int k = 0; k < count; ++k) {
        size_t n;
        rand_imu(&r, 1000 * k, &s[k]);
        assert_int_equal(vpms_can_encode_imu(tx, VPMS_IMU1, &s[k], 0u, 0, &fr[k], 1, &n), VPMS_OK);
    }
}

static void test_e2e_fd_faults(void **state)
{
    (void)state;
    vpms_can_tx_t tx;
    vpms_can_rx_t rx;
    vpms_can_frame_t fr[12];
    vpms_imu_sample_t s[12];
    vpms_can_sample_t got;
    vpms_can_tx_init(&tx);
    fd_imu_frames(&tx, 12, fr, s);
    vpms_can_rx_init(&rx);
    assert_int_equal(vpms_can_rx_sample(&rx, &fr[0], &got, NULL, NULL), VPMS_OK);
    /* repeated frame (same counter): stale, dropped */
    assert_int_equal(vpms_can_rx_sample(&rx, &fr[0], &got, NULL, NULL), VPMS_E_FORMAT);
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_IMU1].repeated, 1u);
    /* a bit flipped in a value: CRC fails, dropped; the next frame shows it lost */
    vpms_can_frame_t bad = fr[1];
    bad.data[30] ^= 0x10u;
    assert_int_equal(vpms_can_rx_sample(&rx, &bad, &got, NULL, NULL), VPMS_E_FORMAT);
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_IMU1].crc, 1u);
    assert_int_equal(vpms_can_rx_sample(&rx, &fr[2], &got, NULL, NULL), VPMS_OK);
    assert_true(same_bits(&got.u.imu, &s[2], sizeof s[2]));
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_IMU1].lost, 1u);
    /* a corrupted counter byte is a CRC failure too */
    bad = fr[3];
    bad.data[2] ^= 0x01u;
    assert_int_equal(vpms_can_rx_sample(&rx, &bad, &got, NULL, NULL), VPMS_E_FORMAT);
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_IMU1].crc, 2u);
    /* three frames lost on the bus: accepted, 3 + 1 (the corrupted one) counted lost */
    assert_int_equal(vpms_can_rx_sample(&rx, &fr[7], &got, NULL, NULL), VPMS_OK);
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_IMU1].lost, 1u + 4u);
    /* frame from another data id with our payload: CRC covers the id */
    bad = fr[8];
    bad.id = vpms_can_pdu_info(VPMS_CAN_PDU_IMU2)->id;
    assert_int_equal(vpms_can_rx_sample(&rx, &bad, &got, NULL, NULL), VPMS_E_FORMAT);
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_IMU2].crc, 1u);
    /* wrong length and a classic frame on the FD id */
    bad = fr[8];
    bad.len = 48;
    assert_int_equal(vpms_can_rx_sample(&rx, &bad, &got, NULL, NULL), VPMS_E_FORMAT);
    bad = fr[8];
    bad.fd = 0;
    assert_int_equal(vpms_can_rx_sample(&rx, &bad, &got, NULL, NULL), VPMS_E_FORMAT);
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_IMU1].length, 2u);
    /* not our id */
    bad = fr[8];
    bad.id = 0x7FFu;
    assert_int_equal(vpms_can_rx_sample(&rx, &bad, &got, NULL, NULL), VPMS_E_RANGE);
    assert_int_equal(rx.unknown_id, 1u);
    assert_int_equal(vpms_can_rx_sample(&rx, &fr[8], &got, NULL, NULL), VPMS_OK);
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_IMU1].ok, 4u);
    /* every single-bit error anywhere in the frame is caught (CRC-16, 64 bytes) */
    uint32_t crc0 = rx.e2e[VPMS_CAN_PDU_IMU1].crc;
    for (unsigned bit = 0; bit < 64u * 8u; ++bit) {
        bad = fr[9];
        bad.data[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        assert_int_equal(vpms_can_rx_sample(&rx, &bad, &got, NULL, NULL), VPMS_E_FORMAT);
    }
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_IMU1].crc - crc0, 512u);
    /* resync after a reconnect: a counter far ahead is taken without counting loss */
    const uint32_t lost0 = rx.e2e[VPMS_CAN_PDU_IMU1].lost;
    vpms_can_rx_resync(&rx);
    assert_int_equal(vpms_can_rx_sample(&rx, &fr[11], &got, NULL, NULL), VPMS_OK);
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_IMU1].lost, lost0);
}

static size_t classic_imu(vpms_can_tx_t *tx, rng_t *r, int64_t t, vpms_imu_sample_t *s,
                          vpms_can_frame_t *fr)
{
    size_t n;
    rand_imu(r, t, s);
    assert_int_equal(vpms_can_encode_imu(tx, VPMS_IMU2, s, 0u, 1, fr, 10, &n), VPMS_OK);
    return n;
}

static vpms_status_t feed(vpms_can_rx_t *rx, const vpms_can_frame_t *fr, size_t n, size_t skip,
                          vpms_can_sample_t *got)
{
    vpms_status_t last = VPMS_E_EMPTY;
    for (size_t i = 0; i < n; ++i) {
        if (i != skip) {
            last = vpms_can_rx_sample(rx, &fr[i], got, NULL, NULL);
        }
    }
    return last;
}

static void test_e2e_classic_faults(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 76u);
    vpms_can_tx_t tx;
    vpms_can_rx_t rx;
    vpms_can_frame_t fr[10];
    vpms_imu_sample_t s;
    vpms_can_sample_t got;
    vpms_can_tx_init(&tx);
    vpms_can_rx_init(&rx);
    const vpms_can_e2e_t *e = &rx.e2e[VPMS_CAN_PDU_IMU2];
    size_t n = classic_imu(&tx, &r, 0, &s, fr);
    assert_int_equal(feed(&rx, fr, n, 99, &got), VPMS_OK);
    /* every missing part rejects its sample (counted once) and the next sample is fine */
    for (size_t miss = 0; miss < n; ++miss) {
        n = classic_imu(&tx, &r, 1000 + (int64_t)miss, &s, fr);
        assert_int_not_equal(feed(&rx, fr, n, miss, &got), VPMS_OK);
        n = classic_imu(&tx, &r, 2000 + (int64_t)miss, &s, fr);
        assert_int_equal(feed(&rx, fr, n, 99, &got), VPMS_OK);
        /* (a missing last part is seen when the next part 0 arrives) */
        assert_int_equal(e->reassembly, miss + 1u);
        assert_int_equal(e->lost, miss + 1u);
        assert_true(same_bits(&got.u.imu, &s, sizeof s));
    }
    uint32_t reasm = e->reassembly;
    /* a corrupted part: its CRC-8 fails, the sample is rejected */
    n = classic_imu(&tx, &r, 5000, &s, fr);
    fr[4].data[5] ^= 0x80u;
    assert_int_not_equal(feed(&rx, fr, n, 99, &got), VPMS_OK);
    assert_int_equal(e->crc, 1u);
    assert_int_equal(e->reassembly, reasm + 1u);
    /* a part repeated: stale, dropped; the sample still completes exactly */
    n = classic_imu(&tx, &r, 6000, &s, fr);
    for (size_t i = 0; i < n; ++i) {
        vpms_status_t st = vpms_can_rx_sample(&rx, &fr[i], &got, NULL, NULL);
        if (i == 3) {
            assert_int_equal(vpms_can_rx_sample(&rx, &fr[i], &got, NULL, NULL), VPMS_E_FORMAT);
        }
        if (i + 1 == n) {
            assert_int_equal(st, VPMS_OK);
        }
    }
    assert_int_equal(e->repeated, 1u);
    assert_true(same_bits(&got.u.imu, &s, sizeof s));
    /* two parts swapped: out of order, rejected */
    reasm = e->reassembly;
    n = classic_imu(&tx, &r, 7000, &s, fr);
    vpms_can_frame_t tmp = fr[2];
    fr[2] = fr[3];
    fr[3] = tmp;
    assert_int_not_equal(feed(&rx, fr, n, 99, &got), VPMS_OK);
    assert_int_equal(e->reassembly, reasm + 1u);
    /* a forged part with a valid frame CRC-8 but a changed chunk: body CRC-16 rejects it */
    reasm = e->reassembly;
    n = classic_imu(&tx, &r, 8000, &s, fr);
    fr[6].data[3] ^= 0x04u;
    uint8_t c = vpms_can_crc8(0xFFu, fr[6].data + 1, 7);
    const uint8_t did[2] = { (uint8_t)fr[6].id, (uint8_t)(fr[6].id >> 8) };
    fr[6].data[0] = (uint8_t)(vpms_can_crc8(c, did, 2) ^ 0xFFu);
    assert_int_equal(feed(&rx, fr, n, 99, &got), VPMS_E_FORMAT);
    assert_int_equal(e->reassembly, reasm + 1u);
    assert_int_equal(e->crc, 1u);
    /* bad part index, wrong DLC */
    n = classic_imu(&tx, &r, 9000, &s, fr);
    vpms_can_frame_t bad = fr[0];
    bad.len = 7;
    assert_int_equal(vpms_can_rx_sample(&rx, &bad, &got, NULL, NULL), VPMS_E_FORMAT);
    assert_int_equal(e->length, 1u);
    assert_int_equal(feed(&rx, fr, n, 99, &got), VPMS_OK);
    assert_true(same_bits(&got.u.imu, &s, sizeof s));
}

static void test_ns_incomplete(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 77u);
    vpms_can_tx_t tx;
    vpms_can_rx_t rx;
    vpms_can_tx_init(&tx);
    vpms_can_rx_init(&rx);
    vpms_can_frame_t fr[3];
    vpms_ns_sample_t ns;
    vpms_can_sample_t got;
    size_t n;
    for (int k = 0; k < 3; ++k) {
        rand_ns(&r, 100000 * k, &ns);
        assert_int_equal(vpms_can_encode_ns(&tx, &ns, 0u, 0, fr, 3, &n), VPMS_OK);
        /* sample 1 loses its attitude row 2 (part 2) on the bus */
        vpms_status_t st = VPMS_E_EMPTY;
        for (size_t i = 0; i < n; ++i) {
            if (!(k == 1 && i == 2)) {
                st = vpms_can_rx_sample(&rx, &fr[i], &got, NULL, NULL);
            }
        }
        assert_int_equal(st, k == 1 ? VPMS_E_EMPTY : VPMS_OK);
        if (k != 1) {
            assert_true(same_bits(&got.u.ns, &ns, sizeof ns));
        }
    }
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_NS_PV].incomplete, 1u);
    assert_int_equal(rx.e2e[VPMS_CAN_PDU_NS_ATT2].lost, 1u);
}

static void test_arguments(void **state)
{
    (void)state;
    vpms_can_tx_t tx;
    vpms_can_rx_t rx;
    vpms_can_frame_t fr[10];
    vpms_imu_sample_t s;
    memset(&s, 0, sizeof s);
    size_t n;
    vpms_can_tx_init(&tx);
    vpms_can_rx_init(&rx);
    assert_int_equal(vpms_can_encode_imu(NULL, 0, &s, 0, 0, fr, 10, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_imu(&tx, 0, NULL, 0, 0, fr, 10, &n), VPMS_E_NULL);
    assert_int_equal(vpms_can_encode_imu(&tx, 2, &s, 0, 0, fr, 10, &n), VPMS_E_RANGE);
    assert_int_equal(vpms_can_encode_imu(&tx, 0, &s, 0, 1, fr, 9, &n), VPMS_E_SIZE);
    assert_int_equal(tx.counter[VPMS_CAN_PDU_IMU1], 0u);
    vpms_can_payload_t p;
    memset(&p, 0, sizeof p);
    assert_int_equal(vpms_can_encode(&tx, VPMS_CAN_N_PDU, &p, 0, fr, 10, &n), VPMS_E_RANGE);
    assert_null(vpms_can_pdu_info(VPMS_CAN_N_PDU));
    unsigned pdu;
    int classic;
    assert_int_equal(vpms_can_lookup(0x501u, &pdu, &classic), VPMS_OK);
    assert_int_equal(pdu, VPMS_CAN_PDU_IMU2);
    assert_int_equal(classic, 1);
    assert_int_equal(vpms_can_lookup(0x102u, &pdu, &classic), VPMS_E_RANGE);
    assert_int_equal(vpms_can_rx_frame(&rx, NULL, &pdu, &p), VPMS_E_NULL);
    /* every FD length is a valid CAN FD length and the payload fits */
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        const vpms_can_pdu_info_t *in = vpms_can_pdu_info(k);
        const unsigned need = 12u + 8u * in->n_f64 + 4u * in->n_u32;
        assert_true(in->fd_len >= need && in->fd_len <= 64u);
        assert_true(in->fd_len <= 8u || in->fd_len == 12u || in->fd_len == 16u ||
                    in->fd_len == 20u || in->fd_len == 24u || in->fd_len == 32u ||
                    in->fd_len == 48u || in->fd_len == 64u);
        assert_true(in->fd_len < need + 16u || in->fd_len == 64u);  /* smallest that fits */
        assert_true(6u * in->parts >= need - 3u + 2u);
        assert_true(6u * (in->parts - 1u) < need - 3u + 2u);
    }
}

/* ---- DBC: an independent parser and decoder -------------------------------- */

typedef struct {
    char name[40];
    int mux;              /* -1 plain, -2 multiplexor, >= 0 multiplexed value */
    unsigned start, len;
    int is_signed, is_double;
    double scale, offset;
    char unit[16];
} dbc_sig_t;

typedef struct {
    unsigned id, dlc;
    char name[40];
    unsigned n;
    dbc_sig_t sig[24];
} dbc_msg_t;

static dbc_msg_t dbc[2 * VPMS_CAN_N_PDU + 4];
static unsigned n_dbc;

static dbc_msg_t *dbc_find(unsigned id)
{
    for (unsigned i = 0; i < n_dbc; ++i) {
        if (dbc[i].id == id) {
            return &dbc[i];
        }
    }
    return NULL;
}

static const dbc_sig_t *dbc_sig(const dbc_msg_t *m, const char *name)
{
    for (unsigned i = 0; i < m->n; ++i) {
        if (strcmp(m->sig[i].name, name) == 0) {
            return &m->sig[i];
        }
    }
    return NULL;
}

static FILE *open_dbc(void)
{
    const char *env = getenv("VPMS_DBC");
    const char *cand[] = { env, "port/socketcan/vpms.dbc", "../port/socketcan/vpms.dbc",
                           "../../port/socketcan/vpms.dbc" };
    for (size_t i = 0; i < sizeof cand / sizeof cand[0]; ++i) {
        if (cand[i] != NULL) {
            FILE *f = fopen(cand[i], "r");
            if (f != NULL) {
                return f;
            }
        }
    }
    return NULL;
}

static int parse_dbc(void)
{
    FILE *f = open_dbc();
    if (f == NULL) {
        return 0;
    }
    char line[1024];
    dbc_msg_t *cur = NULL;
    n_dbc = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        unsigned id, dlc, a, b;
        char name[40], rest[40], sign, unit[16];
        double sc, off;
        if (sscanf(line, "BO_ %u %39[^:]: %u", &id, name, &dlc) == 3) {
            if (n_dbc >= sizeof dbc / sizeof dbc[0]) {
                fclose(f);
                return 0;
            }
            cur = &dbc[n_dbc++];
            memset(cur, 0, sizeof *cur);
            cur->id = id;
            cur->dlc = dlc;
            snprintf(cur->name, sizeof cur->name, "%s", name);
        } else if (strncmp(line, " SG_ ", 5) == 0 && cur != NULL) {
            dbc_sig_t *s = &cur->sig[cur->n];
            memset(s, 0, sizeof *s);
            char *colon = strchr(line, ':');
            if (colon == NULL || cur->n >= 24) {
                fclose(f);
                return 0;
            }
            *colon = '\0';
            int k = sscanf(line + 5, "%39s %39s", name, rest);
            snprintf(s->name, sizeof s->name, "%s", name);
            s->mux = -1;
            if (k == 2) {
                s->mux = (rest[0] == 'M') ? -2 : atoi(rest + 1);
            }
            unit[0] = '\0';
            if (sscanf(colon + 1, " %u|%u@1%c (%lf,%lf) [%*[^]]] \"%15[^\"]\"", &a, &b, &sign, &sc,
                       &off, unit) < 5) {
                fclose(f);
                return 0;
            }
            s->start = a;
            s->len = b;
            s->is_signed = (sign == '-');
            s->scale = sc;
            s->offset = off;
            snprintf(s->unit, sizeof s->unit, "%s", unit);
            ++cur->n;
        } else if (sscanf(line, "SIG_VALTYPE_ %u %39s : %u", &id, name, &a) == 3) {
            dbc_msg_t *m = dbc_find(id);
            if (m == NULL) {
                fclose(f);
                return 0;
            }
            for (unsigned i = 0; i < m->n; ++i) {
                if (strcmp(m->sig[i].name, name) == 0) {
                    m->sig[i].is_double = (a == 2u);
                }
            }
        }
    }
    fclose(f);
    return n_dbc > 0;
}

/* Intel (little-endian) extraction: bit `start` is the LSB. */
static uint64_t dbc_raw(const uint8_t *d, unsigned start, unsigned len)
{
    uint64_t v = 0;
    for (unsigned i = 0; i < len; ++i) {
        const unsigned bit = start + i;
        v |= (uint64_t)((d[bit / 8u] >> (bit % 8u)) & 1u) << i;
    }
    return v;
}

static double dbc_phys(const dbc_sig_t *s, const uint8_t *d)
{
    const uint64_t raw = dbc_raw(d, s->start, s->len);
    if (s->is_double) {
        double x;
        memcpy(&x, &raw, sizeof x);
        return x;
    }
    double v;
    if (s->is_signed) {
        const uint64_t m = (s->len < 64u) ? (1ull << (s->len - 1u)) : (1ull << 63);
        const int64_t sv = (int64_t)((raw ^ m) - m);
        v = (double)sv;
    } else {
        v = (double)raw;
    }
    return v * s->scale + s->offset;
}

static void test_dbc_agrees(void **state)
{
    (void)state;
    assert_true(parse_dbc());
    assert_int_equal(n_dbc, 2u * VPMS_CAN_N_PDU);
    rng_t r;
    rng_seed(&r, 78u);
    vpms_can_tx_t tx;
    vpms_can_tx_init(&tx);
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        const vpms_can_pdu_info_t *in = vpms_can_pdu_info(k);
        const dbc_msg_t *m = dbc_find(in->id);
        const dbc_msg_t *mc = dbc_find(in->id + VPMS_CAN_CLASSIC_ID_OFFSET);
        assert_non_null(m);
        assert_non_null(mc);
        assert_int_equal(m->dlc, in->fd_len);
        assert_int_equal(mc->dlc, 8u);
        assert_int_equal(m->n, 4u + in->n_f64 + in->n_u32);
        for (int rep = 0; rep < 20; ++rep) {
            vpms_can_payload_t p;
            memset(&p, 0, sizeof p);
            p.status = (uint8_t)rng_u64(&r);
            p.t_us = (int64_t)(rng_u64(&r) >> 12) - (int64_t)(1ull << 51);  /* exact in double */
            for (unsigned i = 0; i < in->n_f64; ++i) {
                p.f64[i] = any_double(&r);
            }
            for (unsigned i = 0; i < in->n_u32; ++i) {
                p.u32[i] = (uint32_t)rng_u64(&r);
            }
            vpms_can_frame_t fr[10];
            size_t n;
            assert_int_equal(vpms_can_encode(&tx, k, &p, 0, fr, 10, &n), VPMS_OK);
            const uint8_t *d = fr[0].data;
            assert_int_equal(fr[0].len, m->dlc);
            const dbc_sig_t *s;
            assert_non_null(s = dbc_sig(m, "status"));
            assert_true(dbc_phys(s, d) == (double)p.status);
            assert_non_null(s = dbc_sig(m, "counter"));
            assert_true(dbc_phys(s, d) == (double)(uint8_t)(tx.counter[k] - 1u));
            assert_non_null(s = dbc_sig(m, "crc16"));
            assert_true(dbc_phys(s, d) ==
                        (double)vpms_can_crc16(vpms_can_crc16(0xFFFFu, d + 2, fr[0].len - 2u),
                                               (const uint8_t[]){ (uint8_t)in->id,
                                                                  (uint8_t)(in->id >> 8) }, 2));
            assert_non_null(s = dbc_sig(m, "t"));
            assert_string_equal(s->unit, "s");
            /* DBC scale 1e-6 s per raw us */
            assert_true(fabs(dbc_phys(s, d) - (double)p.t_us * 1e-6) <=
                        1e-15 * fabs((double)p.t_us * 1e-6));
            assert_true((int64_t)llround((dbc_phys(s, d) - s->offset) / s->scale) == p.t_us);
            for (unsigned i = 0; i < in->n_f64; ++i) {
                assert_non_null(s = dbc_sig(m, in->sig[i]));
                assert_true(s->is_double);
                assert_string_equal(s->unit, in->unit[i]);
                const double v = dbc_phys(s, d);
                assert_true(same_bits(&v, &p.f64[i], 8));
            }
            for (unsigned i = 0; i < in->n_u32; ++i) {
                assert_non_null(s = dbc_sig(m, in->sig[in->n_f64 + i]));
                const double sc = in->scale != NULL ? in->scale[i] : 1.0;
                assert_true(s->scale == sc);
                assert_true(dbc_phys(s, d) == (double)p.u32[i] * sc);
            }
            if (k == VPMS_CAN_PDU_OUT_INTEG) {
                /* a tool reading ds_age with the DBC gets seconds to the codec's resolution */
                assert_non_null(s = dbc_sig(m, "ds_age"));
                assert_string_equal(s->unit, "s");
                assert_true(s->scale == 0.001);
                const double age = (double)(rng_u64(&r) % 100000000u) * 1.37e-5;
                vpms_output_t o;
                memset(&o, 0, sizeof o);
                o.ds_age_s = age;
                vpms_can_frame_t fo[10];
                size_t no;
                vpms_can_tx_t t2;
                vpms_can_tx_init(&t2);
                assert_int_equal(vpms_can_encode_output(&t2, &o, 0, 0, fo, 10, &no), VPMS_OK);
                assert_true(fabs(dbc_phys(s, fo[5].data) - age) <= 0.5e-3 + 1e-9);
            }
            /* classic: part/counter/crc8 by the DBC; the chunks concatenate to the body */
            assert_int_equal(vpms_can_encode(&tx, k, &p, 1, fr, 10, &n), VPMS_OK);
            assert_int_equal(n, in->parts);
            uint8_t body[VPMS_CAN_MAX_BODY];
            for (size_t j = 0; j < n; ++j) {
                const dbc_sig_t *mx = dbc_sig(mc, "part");
                assert_non_null(mx);
                assert_int_equal(mx->mux, -2);
                const unsigned part = (unsigned)dbc_phys(mx, fr[j].data);
                assert_int_equal(part, j);
                char cname[16];
                snprintf(cname, sizeof cname, "chunk%u", part);
                assert_non_null(s = dbc_sig(mc, cname));
                assert_int_equal(s->mux, (int)part);
                const uint64_t chunk = dbc_raw(fr[j].data, s->start, s->len);
                for (int b = 0; b < 6; ++b) {
                    body[6 * j + (size_t)b] = (uint8_t)(chunk >> (8 * b));
                }
                assert_non_null(s = dbc_sig(mc, "crc8"));
                uint8_t c8 = vpms_can_crc8(0xFFu, fr[j].data + 1, 7);
                c8 = (uint8_t)(vpms_can_crc8(c8, (const uint8_t[]){ (uint8_t)mc->id,
                                                                    (uint8_t)(mc->id >> 8) }, 2) ^
                               0xFFu);
                assert_true(dbc_phys(s, fr[j].data) == (double)c8);
            }
            assert_int_equal(body[0], p.status);
            int64_t t;
            uint64_t tu = 0;
            for (int b = 7; b >= 0; --b) {
                tu = (tu << 8) | body[1 + b];
            }
            t = (int64_t)tu;
            assert_true(t == p.t_us);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc_check_values),
        cmocka_unit_test(test_roundtrip_fd),
        cmocka_unit_test(test_roundtrip_classic),
        cmocka_unit_test(test_output_roundtrip),
        cmocka_unit_test(test_output_integrity),
        cmocka_unit_test(test_classic_interleaving),
        cmocka_unit_test(test_e2e_fd_faults),
        cmocka_unit_test(test_e2e_classic_faults),
        cmocka_unit_test(test_ns_incomplete),
        cmocka_unit_test(test_arguments),
        cmocka_unit_test(test_dbc_agrees),
    };
    return cmocka_run_group_tests_name("cancodec", tests, NULL, NULL);
}
