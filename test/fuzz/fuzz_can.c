/* libFuzzer target: CAN / CAN FD receiver and classic reassembly (src/cancodec.c).
 * Input: a byte stream cut into frames [sel, len, flags, data...]; sel picks one
 * of the protocol's ids (FD or classic) or a raw 11-bit id. Oracle: return codes
 * in the documented set, complete samples well formed, E2E counters add up,
 * and an encode -> decode round trip of a payload taken from the input is
 * bit-exact (FD and classic). ASan + UBSan report the rest. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "vpms/cancodec.h"

#define REQUIRE(c) do { if (!(c)) { abort(); } } while (0)

static uint32_t pick_id(uint8_t sel, uint8_t extra)
{
    const unsigned n = VPMS_CAN_N_PDU;
    if (sel < 2u * n) {
        const vpms_can_pdu_info_t *in = vpms_can_pdu_info(sel % n);
        return in->id + (sel >= n ? VPMS_CAN_CLASSIC_ID_OFFSET : 0u);
    }
    return ((uint32_t)sel << 3 | extra) & 0x7FFu;
}

static void round_trip(const uint8_t *d, size_t n)
{
    if (n < 2u + sizeof(vpms_can_payload_t)) {
        return;
    }
    const unsigned pdu = d[0] % VPMS_CAN_N_PDU;
    const int classic = d[1] & 1;
    vpms_can_payload_t p;
    memcpy(&p, d + 2, sizeof p);
    vpms_can_tx_t tx;
    vpms_can_tx_init(&tx);
    vpms_can_frame_t fr[VPMS_CAN_MAX_PARTS];
    size_t nf = 0;
    REQUIRE(vpms_can_encode(&tx, pdu, &p, classic, fr, VPMS_CAN_MAX_PARTS, &nf) == VPMS_OK);
    const vpms_can_pdu_info_t *in = vpms_can_pdu_info(pdu);
    REQUIRE(nf == (classic ? in->parts : 1u));
    vpms_can_rx_t *rx = malloc(sizeof *rx);
    REQUIRE(rx != NULL);
    vpms_can_rx_init(rx);
    unsigned got = 99;
    vpms_can_payload_t q;
    memset(&q, 0, sizeof q);
    for (size_t i = 0; i < nf; ++i) {
        const vpms_status_t st = vpms_can_rx_frame(rx, &fr[i], &got, &q);
        REQUIRE(st == (i + 1 == nf ? VPMS_OK : VPMS_E_EMPTY));
    }
    REQUIRE(got == pdu);
    REQUIRE(q.t_us == p.t_us);
    REQUIRE(memcmp(q.f64, p.f64, in->n_f64 * sizeof(double)) == 0);
    REQUIRE(memcmp(q.u32, p.u32, in->n_u32 * sizeof(uint32_t)) == 0);
    free(rx);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static vpms_can_rx_t rx;
    vpms_can_rx_init(&rx);
    if (size > 0 && data[0] == 0xA5u) {
        round_trip(data + 1, size - 1);
        return 0;
    }
    size_t i = 0;
    uint32_t n_ok = 0, n_bad = 0, n_frames = 0;
    while (i + 3 <= size) {
        vpms_can_frame_t f;
        memset(&f, 0, sizeof f);
        const uint8_t sel = data[i], len = data[i + 1], flags = data[i + 2];
        i += 3;
        f.id = pick_id(sel, flags >> 5);
        f.fd = flags & 1u;
        f.len = (uint8_t)(len % (VPMS_CAN_FD_MAX_LEN + 1u));
        const size_t take = (size - i < f.len) ? size - i : f.len;
        memcpy(f.data, data + i, take);
        i += take;
        if (flags & 2u) {
            /* valid CRC for whatever came: gets past the E2E check */
            if (f.fd && f.len >= 2) {
                uint16_t c = vpms_can_crc16(0xFFFFu, f.data + 2, f.len - 2u);
                const uint8_t idb[2] = { (uint8_t)(f.id & 0xFFu), (uint8_t)(f.id >> 8) };
                c = vpms_can_crc16(c, idb, 2);
                f.data[0] = (uint8_t)(c & 0xFFu);
                f.data[1] = (uint8_t)(c >> 8);
            } else if (!f.fd && f.len >= 1) {
                uint8_t c = vpms_can_crc8(0xFFu, f.data + 1, f.len - 1u);
                const uint8_t idb[2] = { (uint8_t)(f.id & 0xFFu), (uint8_t)(f.id >> 8) };
                c = (uint8_t)(vpms_can_crc8(c, idb, 2) ^ 0xFFu);
                f.data[0] = c;
            }
        }
        if (flags & 4u) {
            vpms_can_rx_resync(&rx);
        }
        vpms_can_sample_t s;
        unsigned pdu = 0xFFFFu;
        vpms_can_payload_t p;
        const vpms_status_t st = vpms_can_rx_sample(&rx, &f, &s, &pdu, &p);
        ++n_frames;
        REQUIRE(st == VPMS_OK || st == VPMS_E_EMPTY || st == VPMS_E_FORMAT || st == VPMS_E_RANGE);
        if (st == VPMS_OK) {
            REQUIRE(s.kind == VPMS_CAN_SAMPLE_IMU || s.kind == VPMS_CAN_SAMPLE_DS ||
                    s.kind == VPMS_CAN_SAMPLE_NS);
            REQUIRE(s.kind != VPMS_CAN_SAMPLE_IMU || s.which == VPMS_IMU1 || s.which == VPMS_IMU2);
            ++n_ok;
        } else if (st == VPMS_E_FORMAT) {
            ++n_bad;
        } else if (st == VPMS_E_EMPTY && pdu != 0xFFFFu) {
            /* a complete non-sensor PDU: outputs and core health decode, the rest refuse */
            static vpms_output_t o;
            const vpms_status_t sd = vpms_can_decode_output(pdu, &p, &o);
            const int is_out = pdu >= VPMS_CAN_PDU_OUT_DV && pdu <= VPMS_CAN_PDU_HEALTH_NS;
            REQUIRE(sd == (is_out ? VPMS_OK : VPMS_E_RANGE));
            if (pdu == VPMS_CAN_PDU_OUT_INTEG) {
                REQUIRE(o.valid == 0 || o.valid == 1);
                REQUIRE(isnan(o.ds_age_s) ||
                        (o.ds_age_s >= 0.0 && o.ds_age_s <= (double)VPMS_CAN_AGE_MAX * VPMS_CAN_AGE_RES_S));
            }
        }
    }
    uint32_t ph[VPMS_CAN_N_PH];
    memset(ph, 0, sizeof ph);
    vpms_can_rx_totals(&rx, ph);
    /* every frame is accepted, dropped (and counted) or not ours */
    REQUIRE(ph[VPMS_CAN_PH_FRAMES] + ph[VPMS_CAN_PH_CRC] + ph[VPMS_CAN_PH_REPEATED] +
                ph[VPMS_CAN_PH_LENGTH] + ph[VPMS_CAN_PH_REASSEMBLY] + rx.unknown_id >= n_frames);
    (void)n_ok;
    (void)n_bad;
    return 0;
}
