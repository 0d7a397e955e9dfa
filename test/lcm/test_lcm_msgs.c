/*
 * LCM message types: encode/decode round trips, bit-exact, through memq://,
 * for every type; malformed buffers rejected; the library <-> message
 * conversions of port/lcm/lcm_msgs.h lossless.
 *
 * Values: each message is built by decoding a buffer of seeded random bytes
 * (behind the type's fingerprint), so every field, including NaN payloads,
 * signed zeros and subnormals, takes arbitrary bit patterns; padding stays 0
 * because the struct is zeroed first, so whole structs can be memcmp'd.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>

#include "lcm/lcm_msgs.h"
#include "sim/rng.h"

#define MAXBUF 8192

typedef struct {
    int n;
    uint8_t data[MAXBUF];
    uint32_t size;
} rx_t;

static void on_raw(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    rx_t *rx = user;
    ++rx->n;
    rx->size = rbuf->data_size;
    if (rbuf->data_size <= MAXBUF) {
        memcpy(rx->data, rbuf->data, rbuf->data_size);
    }
}

/* Random buffer of the type's encoded size with its fingerprint in front. */
static int random_encoding(rng_t *r, const uint8_t *hash8, int size, uint8_t *buf)
{
    for (int i = 0; i < size; ++i) {
        buf[i] = (uint8_t)(rng_u64(r) >> 56);
    }
    memcpy(buf, hash8, 8);
    return size;
}

/*
 * For type T: 50 random messages; decode(random) -> A; encode(A) == random
 * bytes; publish A over memq, receive raw, decode into zeroed B; A == B.
 * Every shorter length and a flipped fingerprint must fail to decode.
 */
#define ROUND_TRIP(T)                                                                    \
    static void test_round_trip_##T(void **state)                                        \
    {                                                                                    \
        (void)state;                                                                     \
        lcm_t *lcm = lcm_create("memq://");                                              \
        assert_non_null(lcm);                                                            \
        rx_t *rx = calloc(1, sizeof *rx);                                                \
        lcm_subscription_t *sub = lcm_subscribe(lcm, "RT", on_raw, rx);                  \
        assert_non_null(sub);                                                            \
        rng_t r;                                                                         \
        rng_seed(&r, 0x51c0ffeeULL + sizeof(T));                                         \
        T zero, a, b;                                                                    \
        memset(&zero, 0, sizeof zero);                                                   \
        const int size = T##_encoded_size(&zero);                                        \
        assert_true(size > 8 && size <= MAXBUF);                                         \
        uint8_t hash8[8], src[MAXBUF], enc[MAXBUF];                                      \
        assert_int_equal(T##_encode(enc, 0, MAXBUF, &zero), size);                       \
        memcpy(hash8, enc, 8);                                                           \
        for (int it = 0; it < 50; ++it) {                                                \
            random_encoding(&r, hash8, size, src);                                       \
            memset(&a, 0, sizeof a);                                                     \
            assert_int_equal(T##_decode(src, 0, size, &a), size);                        \
            assert_int_equal(T##_encode(enc, 0, MAXBUF, &a), size);                      \
            assert_memory_equal(enc, src, (size_t)size);                                 \
            rx->n = 0;                                                                   \
            assert_int_equal(T##_publish(lcm, "RT", &a), 0);                             \
            assert_true(lcm_handle_timeout(lcm, 1000) > 0);                              \
            assert_int_equal(rx->n, 1);                                                  \
            assert_int_equal(rx->size, (uint32_t)size);                                  \
            memset(&b, 0, sizeof b);                                                     \
            assert_int_equal(T##_decode(rx->data, 0, (int)rx->size, &b), size);          \
            assert_memory_equal(&a, &b, sizeof a);                                       \
        }                                                                                \
        for (int len = 0; len < size; ++len) {                                           \
            memset(&b, 0, sizeof b);                                                     \
            assert_true(T##_decode(src, 0, len, &b) < 0);                                \
        }                                                                                \
        src[3] ^= 0x10u;                                                                 \
        assert_true(T##_decode(src, 0, size, &b) < 0);                                   \
        lcm_unsubscribe(lcm, sub);                                                       \
        lcm_destroy(lcm);                                                                \
        free(rx);                                                                        \
    }

ROUND_TRIP(vpms_imu_msg_t)
ROUND_TRIP(vpms_ds_msg_t)
ROUND_TRIP(vpms_ns_msg_t)
ROUND_TRIP(vpms_output_msg_t)
ROUND_TRIP(vpms_filter_health_msg_t)
ROUND_TRIP(vpms_sensor_health_msg_t)
ROUND_TRIP(vpms_health_msg_t)
ROUND_TRIP(vpms_truth_msg_t)
ROUND_TRIP(vpms_modes_msg_t)

static double rnd_double(rng_t *r);

/* The output's modal block -> modes message -> encode/decode -> back: bit
 * for bit (NaN slots included); a message for another VPMS_MODES is refused. */
static void test_modes_lossless(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 1414u);
    static vpms_output_t o, back;
    memset(&o, 0, sizeof o);
    o.t_us = 123456789;
    o.tick = 123456u;
    o.modal.attached = 1u;
    o.modal.fresh = 1u;
    o.modal.n_valid = VPMS_MODES - 1u;
    o.modal.warn = VPMS_MODAL_F_WARN_LOW;
    o.modal.n_solves = 77u;
    o.modal.n_skipped = 5u;
    o.modal.time_s = rnd_double(&r);
    for (int i = 0; i < VPMS_MODES; ++i) {
        vpms_modal_brief_t *b = &o.modal.mode[i];
        const int valid = i + 1 < VPMS_MODES;
        b->flags = valid ? VPMS_MODAL_F_VALID | (uint32_t)i : 0u;
        b->freq_hz = valid ? rnd_double(&r) : NAN;
        b->freq_sigma_hz = valid ? rnd_double(&r) : NAN;
        b->damping = valid ? rnd_double(&r) : NAN;
        b->damping_sigma = valid ? rnd_double(&r) : NAN;
        b->trend_per_s = valid ? rnd_double(&r) : NAN;
        b->projected_damping = valid ? rnd_double(&r) : NAN;
    }
    vpms_modes_msg_t m, m2;
    vlcm_modes_to_msg(&o, 4, &m);
    assert_int_equal(m.seq, 4);
    assert_int_equal(m.n_modes, VPMS_MODES);
    uint8_t buf[2048];
    const int n = vpms_modes_msg_t_encode(buf, 0, (int)sizeof buf, &m);
    assert_true(n > 0);
    assert_int_equal(vpms_modes_msg_t_decode(buf, 0, n, &m2), n);
    memset(&back, 0, sizeof back);
    assert_int_equal(vlcm_modes_from_msg(&m2, &back), 1);
    assert_memory_equal(&o.modal, &back.modal, sizeof o.modal);
    m2.n_modes = VPMS_MODES + 1;
    assert_int_equal(vlcm_modes_from_msg(&m2, &back), 0);
}

/* Fingerprints differ between types: a message of one type on another's
 * channel is rejected, never misread. */
static void test_fingerprints_distinct(void **state)
{
    (void)state;
    const int64_t h[9] = {
        __vpms_imu_msg_t_get_hash(),    __vpms_ds_msg_t_get_hash(),
        __vpms_ns_msg_t_get_hash(),     __vpms_output_msg_t_get_hash(),
        __vpms_filter_health_msg_t_get_hash(), __vpms_sensor_health_msg_t_get_hash(),
        __vpms_health_msg_t_get_hash(), __vpms_truth_msg_t_get_hash(),
        __vpms_modes_msg_t_get_hash()};
    for (int i = 0; i < 9; ++i) {
        for (int j = i + 1; j < 9; ++j) {
            assert_true(h[i] != h[j]);
        }
    }
    vpms_ds_msg_t ds;
    memset(&ds, 0, sizeof ds);
    uint8_t buf[512];
    const int n = vpms_ds_msg_t_encode(buf, 0, (int)sizeof buf, &ds);
    vpms_ns_msg_t ns;
    assert_true(vpms_ns_msg_t_decode(buf, 0, n, &ns) < 0);
    vpms_imu_msg_t imu;
    assert_true(vpms_imu_msg_t_decode(buf, 0, n, &imu) < 0);
}

static double rnd_double(rng_t *r)
{
    return rng_range(r, -1e3, 1e3);
}

/* Library structs -> messages -> encode/decode -> library structs: equal. */
static void test_conversions_lossless(void **state)
{
    (void)state;
    rng_t r;
    rng_seed(&r, 77u);
    vpms_imu_sample_t imu, imu2;
    imu.t_us = 123456789;
    for (int i = 0; i < 3; ++i) {
        imu.w_body_rad_s[i] = rnd_double(&r);
        imu.f_body_mps2[i] = rnd_double(&r);
    }
    vpms_imu_msg_t im;
    vlcm_imu_to_msg(&imu, VPMS_IMU2, 42, &im);
    assert_int_equal(im.seq, 42);
    assert_int_equal(im.sensor_id, 1);
    assert_int_equal(im.status, 0);
    assert_true(vlcm_imu_msg_finite(&im));
    memset(&imu2, 0, sizeof imu2);
    vlcm_imu_from_msg(&im, &imu2);
    assert_memory_equal(&imu, &imu2, sizeof imu);
    im.f_body_mps2[2] = NAN;
    assert_false(vlcm_imu_msg_finite(&im));

    vpms_ns_sample_t ns, ns2;
    memset(&ns, 0, sizeof ns);
    ns.t_us = -5;
    for (int i = 0; i < 3; ++i) {
        ns.r_ecef_m[i] = rnd_double(&r) * 1e4;
        ns.u_ecef_mps[i] = rnd_double(&r);
        for (int j = 0; j < 3; ++j) {
            ns.a_ns_to_ecef[i][j] = rnd_double(&r);
        }
    }
    vpms_ns_msg_t nm;
    vlcm_ns_to_msg(&ns, 7, &nm);
    memset(&ns2, 0, sizeof ns2);
    vlcm_ns_from_msg(&nm, &ns2);
    assert_memory_equal(&ns, &ns2, sizeof ns);
    nm.a_ns_to_ecef[2][2] = INFINITY;
    assert_false(vlcm_ns_msg_finite(&nm));

    vpms_ds_sample_t ds, ds2;
    ds.t_us = 10000;
    ds.r_k2_ns_m[0] = 0.1;
    ds.r_k2_ns_m[1] = -0.0;
    ds.r_k2_ns_m[2] = 8.5;
    vpms_ds_msg_t dm;
    vlcm_ds_to_msg(&ds, 1, &dm);
    vlcm_ds_from_msg(&dm, &ds2);
    assert_memory_equal(&ds, &ds2, sizeof ds);

    /* the output: every double random, health counters random */
    static vpms_output_t o, back;
    memset(&o, 0, sizeof o);
    o.t_us = 987654;
    o.tick = 4321;
    o.filter_updated = 1;
    double *d = &o.disp_body1_m[0];
    const double *d_end = &o.dispvel_cov[5][5];
    for (; d <= d_end; ++d) {
        *d = rnd_double(&r);
    }
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        d = &o.filter[i].gyro_sys_rad_s[0];
        const double *e = &o.filter[i].theta_sigma_rad[2];
        for (; d <= e; ++d) {
            *d = rnd_double(&r);
        }
    }
    for (int k = 0; k < VPMS_N_SENSORS; ++k) {
        uint32_t *c = &o.health[k].accepted;
        for (int j = 0; j < 9; ++j) { /* accepted .. rejected_stuck */
            c[j] = (uint32_t)(rng_u64(&r) >> 33);
        }
    }
    o.integrity = VPMS_INV_COAST_IMU2 | VPMS_INV_SETTLING;
    o.valid = 0;
    o.ds_age_s = rnd_double(&r);
    vpms_output_msg_t om, om2;
    static vpms_health_msg_t hm, hm2;
    vlcm_output_to_msg(&o, 9, &om);
    vlcm_health_to_msg(&o, NULL, 0, 9, &hm);
    assert_int_equal(hm.sensor[3].port_seq_gaps, -1); /* not known without a port */
    uint8_t buf[8192];
    int n = vpms_output_msg_t_encode(buf, 0, (int)sizeof buf, &om);
    assert_true(n > 0);
    assert_int_equal(vpms_output_msg_t_decode(buf, 0, n, &om2), n);
    n = vpms_health_msg_t_encode(buf, 0, (int)sizeof buf, &hm);
    assert_true(n > 0);
    assert_int_equal(vpms_health_msg_t_decode(buf, 0, n, &hm2), n);
    memset(&back, 0, sizeof back);
    vlcm_output_from_msg(&om2, &back);
    vlcm_health_into_output(&hm2, &back);
    assert_null(vlcm_output_diff(&o, &back));
    /* and the comparison really compares: one bit of one double */
    uint64_t bits;
    memcpy(&bits, &back.filter[1].nis[2], 8);
    bits ^= 1u;
    memcpy(&back.filter[1].nis[2], &bits, 8);
    assert_string_equal(vlcm_output_diff(&o, &back), "filter[i].nis");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip_vpms_imu_msg_t),
        cmocka_unit_test(test_round_trip_vpms_ds_msg_t),
        cmocka_unit_test(test_round_trip_vpms_ns_msg_t),
        cmocka_unit_test(test_round_trip_vpms_output_msg_t),
        cmocka_unit_test(test_round_trip_vpms_filter_health_msg_t),
        cmocka_unit_test(test_round_trip_vpms_sensor_health_msg_t),
        cmocka_unit_test(test_round_trip_vpms_health_msg_t),
        cmocka_unit_test(test_round_trip_vpms_truth_msg_t),
        cmocka_unit_test(test_round_trip_vpms_modes_msg_t),
        cmocka_unit_test(test_modes_lossless),
        cmocka_unit_test(test_fingerprints_distinct),
        cmocka_unit_test(test_conversions_lossless),
    };
    return cmocka_run_group_tests_name("lcm_msgs", tests, NULL, NULL);
}
