/* libFuzzer target: the LCM decoders (lcm-gen C of the port/lcm/types files) and the
 * conversions of port/lcm/lcm_msgs.c. Input: [type, flags, bytes...]; flags bit 0
 * puts the type's fingerprint in front of the bytes (so the fuzzer gets past it).
 * Oracle: a decode that succeeds consumes encoded_size bytes, and re-encoding the
 * message gives exactly the bytes it was decoded from (the format is canonical);
 * the conversions to the library's structs copy the values bit for bit. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lcm/lcm_msgs.h"
#include "vpms_filter_health_msg_t.h"
#include "vpms_sensor_health_msg_t.h"

#define REQUIRE(c) do { if (!(c)) { abort(); } } while (0)

static uint8_t g_buf[8192];
static uint8_t g_re[8192];

#define TRY(T, ...)                                                                         \
    do {                                                                                    \
        T m, z;                                                                             \
        memset(&z, 0, sizeof z);                                                            \
        size_t n = 0;                                                                       \
        if (flags & 1u) {                                                                   \
            REQUIRE(T##_encode(g_re, 0, (int)sizeof g_re, &z) >= 8);                        \
            memcpy(g_buf, g_re, 8);                                                         \
            n = 8;                                                                          \
        }                                                                                   \
        const size_t take = size < sizeof g_buf - n ? size : sizeof g_buf - n;              \
        memcpy(g_buf + n, data, take);                                                      \
        n += take;                                                                          \
        const int used = T##_decode(g_buf, 0, (int)n, &m);                                  \
        if (used >= 0) {                                                                    \
            REQUIRE(used == T##_encoded_size(&m) && (size_t)used <= n);                     \
            REQUIRE(T##_encode(g_re, 0, (int)sizeof g_re, &m) == used);                     \
            REQUIRE(memcmp(g_re, g_buf, (size_t)used) == 0);                                \
            __VA_ARGS__;                                                                    \
            T##_decode_cleanup(&m);                                                         \
        }                                                                                   \
    } while (0)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 2) {
        return 0;
    }
    const unsigned type = data[0] % 8u, flags = data[1];
    data += 2;
    size -= 2;
    switch (type) {
    case 0:
        TRY(vpms_imu_msg_t, {
            vpms_imu_sample_t s;
            vlcm_imu_from_msg(&m, &s);
            REQUIRE(s.t_us == m.t_us && memcmp(s.w_body_rad_s, m.w_body_rad_s, 24) == 0 &&
                    memcmp(s.f_body_mps2, m.f_body_mps2, 24) == 0);
            (void)vlcm_imu_msg_finite(&m);
        });
        break;
    case 1:
        TRY(vpms_ds_msg_t, {
            vpms_ds_sample_t s;
            vlcm_ds_from_msg(&m, &s);
            REQUIRE(s.t_us == m.t_us && memcmp(s.r_k2_ns_m, m.r_k2_ns_m, 24) == 0);
            (void)vlcm_ds_msg_finite(&m);
        });
        break;
    case 2:
        TRY(vpms_ns_msg_t, {
            vpms_ns_sample_t s;
            vlcm_ns_from_msg(&m, &s);
            REQUIRE(s.t_us == m.t_us && memcmp(s.r_ecef_m, m.r_ecef_m, 24) == 0);
            (void)vlcm_ns_msg_finite(&m);
        });
        break;
    case 3:
        TRY(vpms_output_msg_t, {
            vpms_output_t o, o2;
            memset(&o, 0, sizeof o);
            vlcm_output_from_msg(&m, &o);
            vpms_output_msg_t m2;
            vlcm_output_to_msg(&o, m.seq, &m2);
            memset(&o2, 0, sizeof o2);
            vlcm_output_from_msg(&m2, &o2);
            REQUIRE(vlcm_output_diff(&o, &o2) == NULL);
        });
        break;
    case 4:
        TRY(vpms_health_msg_t, {
            vpms_output_t o;
            memset(&o, 0, sizeof o);
            vlcm_health_into_output(&m, &o);
        });
        break;
    case 5:
        TRY(vpms_truth_msg_t, {});
        break;
    case 6:
        TRY(vpms_filter_health_msg_t, {});
        break;
    default:
        TRY(vpms_sensor_health_msg_t, {});
        break;
    }
    return 0;
}
