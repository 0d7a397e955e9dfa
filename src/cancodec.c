/* CAN / CAN FD codec of the vpms protocol with E2E protection (cancodec.h). */
#include "vpms/cancodec.h"

#include <math.h>
#include <string.h>

/* ---- PDU table (the DBC file is generated from it: tools/can/vpms-can-dbc.c) */

static const char *const sig_imu[] = { "w_body_x", "w_body_y", "w_body_z",
                                       "f_body_x", "f_body_y", "f_body_z" };
static const char *const unit_imu[] = { "rad/s", "rad/s", "rad/s", "m/s^2", "m/s^2", "m/s^2" };
static const char *const sig_ds[] = { "r_k2_ns_x", "r_k2_ns_y", "r_k2_ns_z" };
static const char *const unit_m[] = { "m", "m", "m", "m", "m", "m" };
static const char *const sig_ns_pv[] = { "r_ecef_x", "r_ecef_y", "r_ecef_z",
                                         "u_ecef_x", "u_ecef_y", "u_ecef_z" };
static const char *const unit_pv[] = { "m", "m", "m", "m/s", "m/s", "m/s" };
static const char *const sig_att01[] = { "a00", "a01", "a02", "a10", "a11", "a12" };
static const char *const sig_att2[] = { "a20", "a21", "a22" };
static const char *const unit_1[] = { "", "", "", "", "", "" };
static const char *const sig_dv[] = { "disp_x", "disp_y", "disp_z", "vel_x", "vel_y", "vel_z" };
static const char *const sig_ad[] = { "acc_x", "acc_y", "acc_z",
                                      "dyn_disp_x", "dyn_disp_y", "dyn_disp_z" };
static const char *const unit_ad[] = { "m/s^2", "m/s^2", "m/s^2", "m", "m", "m" };
static const char *const sig_sig[] = { "disp_sigma_x", "disp_sigma_y", "disp_sigma_z",
                                       "vel_sigma_x", "vel_sigma_y", "vel_sigma_z" };
static const char *const sig_rel[] = { "vel_rel_x", "vel_rel_y", "vel_rel_z",
                                       "acc_rel_x", "acc_rel_y", "acc_rel_z" };
static const char *const unit_va[] = { "m/s", "m/s", "m/s", "m/s^2", "m/s^2", "m/s^2" };
static const char *const sig_relsig[] = { "vel_rel_sigma_x", "vel_rel_sigma_y", "vel_rel_sigma_z",
                                          "acc_rel_sigma_x", "acc_rel_sigma_y", "acc_rel_sigma_z" };
static const char *const sig_integ[] = { "valid", "integrity", "ds_age", "resets_imu1",
                                         "resets_imu2", "ns_steps", "clock_steps",
                                         "coasted_imu1", "coasted_imu2" };
static const char *const unit_integ[] = { "", "", "s", "", "", "", "", "", "" };
static const double scale_integ[] = { 1.0, 1.0, VPMS_CAN_AGE_RES_S, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0 };
static const char *const sig_health[] = { "accepted", "rejected_nonfinite", "rejected_range",
                                          "rejected_time", "rejected_late", "rejected_gate",
                                          "rejected_full", "missing", "rejected_stuck" };
static const char *const sig_port[] = { "frames", "crc", "repeated", "lost",
                                        "length", "reassembly", "incomplete", "timeout",
                                        "bus_off", "err_passive", "overflow", "reconnect" };
static const char *const unit_cnt[] = { "", "", "", "", "", "", "", "", "", "", "", "" };

#define FD_HDR 4u
#define PDU_S(id, name, nf, nu, len, sig, unit, scale) \
    { id, name, nf, nu, len, (uint8_t)((1u + 8u + 8u * (nf) + 4u * (nu) + 2u + 5u) / 6u), sig, unit, \
      scale }
#define PDU(id, name, nf, nu, len, sig, unit) PDU_S(id, name, nf, nu, len, sig, unit, NULL)

static const vpms_can_pdu_info_t pdu_table[VPMS_CAN_N_PDU] = {
    PDU(0x100u, "VPMS_IMU1", 6u, 0u, 64u, sig_imu, unit_imu),
    PDU(0x101u, "VPMS_IMU2", 6u, 0u, 64u, sig_imu, unit_imu),
    PDU(0x110u, "VPMS_DS", 3u, 0u, 48u, sig_ds, unit_m),
    PDU(0x120u, "VPMS_NS_PV", 6u, 0u, 64u, sig_ns_pv, unit_pv),
    PDU(0x121u, "VPMS_NS_ATT01", 6u, 0u, 64u, sig_att01, unit_1),
    PDU(0x122u, "VPMS_NS_ATT2", 3u, 0u, 48u, sig_att2, unit_1),
    PDU(0x180u, "VPMS_OUT_DV", 6u, 0u, 64u, sig_dv, unit_pv),
    PDU(0x181u, "VPMS_OUT_AD", 6u, 0u, 64u, sig_ad, unit_ad),
    PDU(0x182u, "VPMS_OUT_SIG", 6u, 0u, 64u, sig_sig, unit_pv),
    PDU(0x183u, "VPMS_OUT_REL", 6u, 0u, 64u, sig_rel, unit_va),
    PDU(0x184u, "VPMS_OUT_RELSIG", 6u, 0u, 64u, sig_relsig, unit_va),
    PDU_S(0x185u, "VPMS_OUT_INTEG", 0u, (unsigned)VPMS_CAN_N_IN, 48u, sig_integ, unit_integ,
          scale_integ),
    PDU(0x190u, "VPMS_HEALTH_IMU1", 0u, 9u, 48u, sig_health, unit_cnt),
    PDU(0x191u, "VPMS_HEALTH_IMU2", 0u, 9u, 48u, sig_health, unit_cnt),
    PDU(0x192u, "VPMS_HEALTH_DS", 0u, 9u, 48u, sig_health, unit_cnt),
    PDU(0x193u, "VPMS_HEALTH_NS", 0u, 9u, 48u, sig_health, unit_cnt),
    PDU(0x194u, "VPMS_PORT_HEALTH", 0u, 12u, 64u, sig_port, unit_cnt),
    PDU(0x1F0u, "VPMS_FLOW", 0u, 0u, 12u, sig_port, unit_cnt),
};

/* The table must fit the fixed buffers: checked at compile time. */
typedef char cancodec_body_fits[(1u + 8u + 8u * 6u + 2u + 5u) / 6u <= VPMS_CAN_MAX_PARTS &&
                                (1u + 8u + 4u * 12u + 2u + 5u) / 6u <= VPMS_CAN_MAX_PARTS
                                ? 1 : -1];
typedef char cancodec_fd_fits[FD_HDR + 8u + 8u * 6u <= VPMS_CAN_FD_MAX_LEN &&
                              FD_HDR + 8u + 4u * 12u <= VPMS_CAN_FD_MAX_LEN ? 1 : -1];

const vpms_can_pdu_info_t *vpms_can_pdu_info(unsigned pdu)
{
    return pdu < (unsigned)VPMS_CAN_N_PDU ? &pdu_table[pdu] : NULL;
}

vpms_status_t vpms_can_lookup(uint32_t id, unsigned *pdu, int *classic)
{
    if (pdu == NULL || classic == NULL) {
        return VPMS_E_NULL;
    }
    for (unsigned i = 0; i < (unsigned)VPMS_CAN_N_PDU; ++i) {
        if (id == pdu_table[i].id || id == pdu_table[i].id + VPMS_CAN_CLASSIC_ID_OFFSET) {
            *pdu = i;
            *classic = (id != pdu_table[i].id);
            return VPMS_OK;
        }
    }
    return VPMS_E_RANGE;
}

/* ---- CRCs ------------------------------------------------------------------ */

/* Nibble table of CRC-16/CCITT-FALSE: 32 bytes of flash, 2 lookups per byte. */
static const uint16_t crc16_nib[16] = {
    0x0000u, 0x1021u, 0x2042u, 0x3063u, 0x4084u, 0x50A5u, 0x60C6u, 0x70E7u,
    0x8108u, 0x9129u, 0xA14Au, 0xB16Bu, 0xC18Cu, 0xD1ADu, 0xE1CEu, 0xF1EFu,
};

uint16_t vpms_can_crc16(uint16_t crc, const uint8_t *data, size_t n)
{
    if (data == NULL) {
        return crc;
    }
    for (size_t i = 0; i < n; ++i) {
        crc = (uint16_t)((crc << 4) ^ crc16_nib[((crc >> 12) ^ (data[i] >> 4)) & 0x0Fu]);
        crc = (uint16_t)((crc << 4) ^ crc16_nib[((crc >> 12) ^ (data[i] & 0x0Fu)) & 0x0Fu]);
    }
    return crc;
}

uint8_t vpms_can_crc8(uint8_t crc, const uint8_t *data, size_t n)
{
    if (data == NULL) {
        return crc;
    }
    for (size_t i = 0; i < n; ++i) {
        crc = (uint8_t)(crc ^ data[i]);
        for (int b = 0; b < 8; ++b) {
            crc = (uint8_t)((crc & 0x80u) ? (((unsigned)crc << 1) ^ 0x1Du) : ((unsigned)crc << 1));
        }
    }
    return crc;
}

static uint16_t fd_crc(const uint8_t *d, size_t len, uint32_t id)
{
    const uint8_t did[2] = { (uint8_t)(id & 0xFFu), (uint8_t)((id >> 8) & 0xFFu) };
    return vpms_can_crc16(vpms_can_crc16(0xFFFFu, d + 2, len - 2u), did, 2u);
}

static uint8_t classic_crc(const uint8_t *d, uint32_t id)
{
    const uint8_t did[2] = { (uint8_t)(id & 0xFFu), (uint8_t)((id >> 8) & 0xFFu) };
    return (uint8_t)(vpms_can_crc8(vpms_can_crc8(0xFFu, d + 1, 7u), did, 2u) ^ 0xFFu);
}

/* ---- little-endian fields ------------------------------------------------- */

static void put_u64(uint8_t *b, uint64_t v)
{
    for (int i = 0; i < 8; ++i) {
        b[i] = (uint8_t)(v >> (8 * i));
    }
}

static uint64_t get_u64(const uint8_t *b)
{
    uint64_t v = 0;
    for (int i = 7; i >= 0; --i) {
        v = (v << 8) | b[i];
    }
    return v;
}

static void put_u32(uint8_t *b, uint32_t v)
{
    for (int i = 0; i < 4; ++i) {
        b[i] = (uint8_t)(v >> (8 * i));
    }
}

static uint32_t get_u32(const uint8_t *b)
{
    return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
}

static uint64_t f64_bits(double x)
{
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

static double bits_f64(uint64_t u)
{
    double x;
    memcpy(&x, &u, sizeof x);
    return x;
}

/* status, t_us, values at b; returns bytes written. */
static size_t put_body(uint8_t *b, const vpms_can_pdu_info_t *in, const vpms_can_payload_t *p)
{
    size_t o = 0;
    b[o++] = p->status;
    put_u64(b + o, (uint64_t)p->t_us);
    o += 8u;
    for (unsigned i = 0; i < in->n_f64; ++i, o += 8u) {
        put_u64(b + o, f64_bits(p->f64[i]));
    }
    for (unsigned i = 0; i < in->n_u32; ++i, o += 4u) {
        put_u32(b + o, p->u32[i]);
    }
    return o;
}

static void get_body(const uint8_t *b, const vpms_can_pdu_info_t *in, vpms_can_payload_t *p)
{
    memset(p, 0, sizeof *p);
    size_t o = 0;
    p->status = b[o++];
    p->t_us = (int64_t)get_u64(b + o);
    o += 8u;
    for (unsigned i = 0; i < in->n_f64; ++i, o += 8u) {
        p->f64[i] = bits_f64(get_u64(b + o));
    }
    for (unsigned i = 0; i < in->n_u32; ++i, o += 4u) {
        p->u32[i] = get_u32(b + o);
    }
}

static size_t body_len(const vpms_can_pdu_info_t *in)
{
    return 1u + 8u + 8u * (size_t)in->n_f64 + 4u * (size_t)in->n_u32;
}

/* ---- transmitter ---------------------------------------------------------- */

void vpms_can_tx_init(vpms_can_tx_t *tx)
{
    if (tx != NULL) {
        memset(tx, 0, sizeof *tx);
    }
}

vpms_status_t vpms_can_encode(vpms_can_tx_t *tx, unsigned pdu, const vpms_can_payload_t *p,
                              int classic, vpms_can_frame_t *frames, size_t max_frames,
                              size_t *n_frames)
{
    if (tx == NULL || p == NULL || frames == NULL || n_frames == NULL) {
        return VPMS_E_NULL;
    }
    const vpms_can_pdu_info_t *in = vpms_can_pdu_info(pdu);
    if (in == NULL) {
        return VPMS_E_RANGE;
    }
    const size_t need = classic ? in->parts : 1u;
    if (max_frames < need) {
        return VPMS_E_SIZE;
    }
    if (!classic) {
        vpms_can_frame_t *f = &frames[0];
        memset(f, 0, sizeof *f);
        f->id = in->id;
        f->fd = 1u;
        f->len = in->fd_len;
        f->data[2] = tx->counter[pdu];
        (void)put_body(f->data + 3, in, p);
        const uint16_t crc = fd_crc(f->data, f->len, in->id);
        f->data[0] = (uint8_t)(crc & 0xFFu);
        f->data[1] = (uint8_t)(crc >> 8);
        tx->counter[pdu] = (uint8_t)(tx->counter[pdu] + 1u);
        *n_frames = 1u;
        return VPMS_OK;
    }
    uint8_t body[VPMS_CAN_MAX_BODY];
    memset(body, 0, sizeof body);
    const size_t n = put_body(body, in, p);
    const uint8_t did[2] = { (uint8_t)(in->id & 0xFFu), (uint8_t)((in->id >> 8) & 0xFFu) };
    const uint16_t crc = vpms_can_crc16(vpms_can_crc16(0xFFFFu, body, n), did, 2u);
    body[n] = (uint8_t)(crc & 0xFFu);
    body[n + 1u] = (uint8_t)(crc >> 8);
    for (unsigned k = 0; k < in->parts; ++k) {
        vpms_can_frame_t *f = &frames[k];
        memset(f, 0, sizeof *f);
        f->id = in->id + VPMS_CAN_CLASSIC_ID_OFFSET;
        f->fd = 0u;
        f->len = (uint8_t)VPMS_CAN_CLASSIC_LEN;
        f->data[1] = (uint8_t)(((tx->counter[pdu] & 0x0Fu) << 4) | k);
        memcpy(f->data + 2, body + VPMS_CAN_CLASSIC_CHUNK * k, VPMS_CAN_CLASSIC_CHUNK);
        f->data[0] = classic_crc(f->data, f->id);
        tx->counter[pdu] = (uint8_t)((tx->counter[pdu] + 1u) & 0x0Fu);
    }
    *n_frames = in->parts;
    return VPMS_OK;
}

static vpms_status_t encode_many(vpms_can_tx_t *tx, const unsigned *pdus,
                                 const vpms_can_payload_t *pl, size_t n_pdu, int classic,
                                 vpms_can_frame_t *frames, size_t max_frames, size_t *n_frames)
{
    size_t need = 0;
    for (size_t i = 0; i < n_pdu; ++i) {
        need += classic ? pdu_table[pdus[i]].parts : 1u;
    }
    if (max_frames < need) {
        return VPMS_E_SIZE;
    }
    size_t used = 0;
    for (size_t i = 0; i < n_pdu; ++i) {
        size_t k = 0;
        (void)vpms_can_encode(tx, pdus[i], &pl[i], classic, frames + used, max_frames - used, &k);
        used += k;
    }
    *n_frames = used;
    return VPMS_OK;
}

vpms_status_t vpms_can_encode_imu(vpms_can_tx_t *tx, int which, const vpms_imu_sample_t *s,
                                  uint8_t status, int classic, vpms_can_frame_t *frames,
                                  size_t max_frames, size_t *n_frames)
{
    if (tx == NULL || s == NULL || frames == NULL || n_frames == NULL) {
        return VPMS_E_NULL;
    }
    if (which != VPMS_IMU1 && which != VPMS_IMU2) {
        return VPMS_E_RANGE;
    }
    vpms_can_payload_t p;
    memset(&p, 0, sizeof p);
    p.status = status;
    p.t_us = s->t_us;
    for (int i = 0; i < 3; ++i) {
        p.f64[i] = s->w_body_rad_s[i];
        p.f64[3 + i] = s->f_body_mps2[i];
    }
    return vpms_can_encode(tx, which == VPMS_IMU1 ? VPMS_CAN_PDU_IMU1 : VPMS_CAN_PDU_IMU2, &p,
                           classic, frames, max_frames, n_frames);
}

vpms_status_t vpms_can_encode_ds(vpms_can_tx_t *tx, const vpms_ds_sample_t *s, uint8_t status,
                                 int classic, vpms_can_frame_t *frames, size_t max_frames,
                                 size_t *n_frames)
{
    if (tx == NULL || s == NULL || frames == NULL || n_frames == NULL) {
        return VPMS_E_NULL;
    }
    vpms_can_payload_t p;
    memset(&p, 0, sizeof p);
    p.status = status;
    p.t_us = s->t_us;
    for (int i = 0; i < 3; ++i) {
        p.f64[i] = s->r_k2_ns_m[i];
    }
    return vpms_can_encode(tx, VPMS_CAN_PDU_DS, &p, classic, frames, max_frames, n_frames);
}

vpms_status_t vpms_can_encode_ns(vpms_can_tx_t *tx, const vpms_ns_sample_t *s, uint8_t status,
                                 int classic, vpms_can_frame_t *frames, size_t max_frames,
                                 size_t *n_frames)
{
    if (tx == NULL || s == NULL || frames == NULL || n_frames == NULL) {
        return VPMS_E_NULL;
    }
    static const unsigned pdus[3] = { VPMS_CAN_PDU_NS_PV, VPMS_CAN_PDU_NS_ATT01,
                                      VPMS_CAN_PDU_NS_ATT2 };
    vpms_can_payload_t p[3];
    memset(p, 0, sizeof p);
    for (int k = 0; k < 3; ++k) {
        p[k].status = status;
        p[k].t_us = s->t_us;
    }
    for (int i = 0; i < 3; ++i) {
        p[0].f64[i] = s->r_ecef_m[i];
        p[0].f64[3 + i] = s->u_ecef_mps[i];
        p[1].f64[i] = s->a_ns_to_ecef[0][i];
        p[1].f64[3 + i] = s->a_ns_to_ecef[1][i];
        p[2].f64[i] = s->a_ns_to_ecef[2][i];
    }
    return encode_many(tx, pdus, p, 3u, classic, frames, max_frames, n_frames);
}

static void health_u32(const vpms_sensor_health_t *h, uint32_t *u)
{
    u[0] = h->accepted;
    u[1] = h->rejected_nonfinite;
    u[2] = h->rejected_range;
    u[3] = h->rejected_time;
    u[4] = h->rejected_late;
    u[5] = h->rejected_gate;
    u[6] = h->rejected_full;
    u[7] = h->missing;
    u[8] = h->rejected_stuck;
}

uint32_t vpms_can_age_to_raw(double age_s)
{
    if (!(age_s >= 0.0)) {          /* NaN or negative: no meaningful age */
        return VPMS_CAN_AGE_NA;
    }
    const double steps = age_s / VPMS_CAN_AGE_RES_S;
    if (steps >= (double)VPMS_CAN_AGE_MAX - 0.5) {
        return VPMS_CAN_AGE_MAX;    /* "at least": also +Inf */
    }
    return (uint32_t)(steps + 0.5);
}

double vpms_can_age_from_raw(uint32_t raw)
{
    return raw == VPMS_CAN_AGE_NA ? (double)NAN : (double)raw * VPMS_CAN_AGE_RES_S;
}

vpms_status_t vpms_can_encode_output(vpms_can_tx_t *tx, const vpms_output_t *out, int with_health,
                                     int classic, vpms_can_frame_t *frames, size_t max_frames,
                                     size_t *n_frames)
{
    if (tx == NULL || out == NULL || frames == NULL || n_frames == NULL) {
        return VPMS_E_NULL;
    }
    enum { N_OUT = 6, N_ALL = N_OUT + VPMS_N_SENSORS };
    static const unsigned pdus[N_ALL] = { VPMS_CAN_PDU_OUT_DV, VPMS_CAN_PDU_OUT_AD,
                                          VPMS_CAN_PDU_OUT_SIG, VPMS_CAN_PDU_OUT_REL,
                                          VPMS_CAN_PDU_OUT_RELSIG, VPMS_CAN_PDU_OUT_INTEG,
                                          VPMS_CAN_PDU_HEALTH_IMU1, VPMS_CAN_PDU_HEALTH_IMU2,
                                          VPMS_CAN_PDU_HEALTH_DS, VPMS_CAN_PDU_HEALTH_NS };
    vpms_can_payload_t p[N_ALL];
    memset(p, 0, sizeof p);
    for (int k = 0; k < N_ALL; ++k) {
        p[k].t_us = out->t_us;
        /* every output frame says on its own whether its values may be used */
        p[k].status = (k < N_OUT && !out->valid) ? (uint8_t)VPMS_CAN_STATUS_FAULT : 0u;
    }
    for (int i = 0; i < 3; ++i) {
        p[0].f64[i] = out->disp_body1_m[i];
        p[0].f64[3 + i] = out->vel_body1_mps[i];
        p[1].f64[i] = out->acc_body1_mps2[i];
        p[1].f64[3 + i] = out->dyn_disp_body1_m[i];
        p[2].f64[i] = out->disp_sigma_m[i];
        p[2].f64[3 + i] = out->vel_sigma_mps[i];
        p[3].f64[i] = out->vel_rel_body1_mps[i];
        p[3].f64[3 + i] = out->acc_rel_body1_mps2[i];
        p[4].f64[i] = out->vel_rel_sigma_mps[i];
        p[4].f64[3 + i] = out->acc_rel_sigma_mps2[i];
    }
    uint32_t *in = p[5].u32;
    in[VPMS_CAN_IN_VALID] = out->valid ? 1u : 0u;
    in[VPMS_CAN_IN_INTEGRITY] = out->integrity;
    in[VPMS_CAN_IN_DS_AGE] = vpms_can_age_to_raw(out->ds_age_s);
    in[VPMS_CAN_IN_RESETS1] = out->counters.resets[VPMS_IMU1];
    in[VPMS_CAN_IN_RESETS2] = out->counters.resets[VPMS_IMU2];
    in[VPMS_CAN_IN_NS_STEPS] = out->counters.ns_steps;
    in[VPMS_CAN_IN_CLOCK_STEPS] = out->counters.clock_steps;
    in[VPMS_CAN_IN_COASTED1] = out->counters.coasted_ticks[VPMS_IMU1];
    in[VPMS_CAN_IN_COASTED2] = out->counters.coasted_ticks[VPMS_IMU2];
    for (int s = 0; s < VPMS_N_SENSORS; ++s) {
        health_u32(&out->health[s], p[N_OUT + s].u32);
    }
    return encode_many(tx, pdus, p, with_health ? (size_t)N_ALL : (size_t)N_OUT, classic, frames,
                       max_frames, n_frames);
}

vpms_status_t vpms_can_decode_output(unsigned pdu, const vpms_can_payload_t *p,
                                     vpms_output_t *out)
{
    if (p == NULL || out == NULL) {
        return VPMS_E_NULL;
    }
    double *a = NULL, *b = NULL;   /* the two 3-vectors of a 6-double output PDU */
    switch (pdu) {
    case VPMS_CAN_PDU_OUT_DV: a = out->disp_body1_m; b = out->vel_body1_mps; break;
    case VPMS_CAN_PDU_OUT_AD: a = out->acc_body1_mps2; b = out->dyn_disp_body1_m; break;
    case VPMS_CAN_PDU_OUT_SIG: a = out->disp_sigma_m; b = out->vel_sigma_mps; break;
    case VPMS_CAN_PDU_OUT_REL: a = out->vel_rel_body1_mps; b = out->acc_rel_body1_mps2; break;
    case VPMS_CAN_PDU_OUT_RELSIG: a = out->vel_rel_sigma_mps; b = out->acc_rel_sigma_mps2; break;
    case VPMS_CAN_PDU_OUT_INTEG:
    case VPMS_CAN_PDU_HEALTH_IMU1:
    case VPMS_CAN_PDU_HEALTH_IMU2:
    case VPMS_CAN_PDU_HEALTH_DS:
    case VPMS_CAN_PDU_HEALTH_NS: break;
    default: return VPMS_E_RANGE;
    }
    out->t_us = p->t_us;
    if (a != NULL) {
        for (int i = 0; i < 3; ++i) {
            a[i] = p->f64[i];
            b[i] = p->f64[3 + i];
        }
    } else if (pdu == VPMS_CAN_PDU_OUT_INTEG) {
        const uint32_t *in = p->u32;
        out->valid = in[VPMS_CAN_IN_VALID] != 0u;
        out->integrity = in[VPMS_CAN_IN_INTEGRITY];
        out->ds_age_s = vpms_can_age_from_raw(in[VPMS_CAN_IN_DS_AGE]);
        out->counters.resets[VPMS_IMU1] = in[VPMS_CAN_IN_RESETS1];
        out->counters.resets[VPMS_IMU2] = in[VPMS_CAN_IN_RESETS2];
        out->counters.ns_steps = in[VPMS_CAN_IN_NS_STEPS];
        out->counters.clock_steps = in[VPMS_CAN_IN_CLOCK_STEPS];
        out->counters.coasted_ticks[VPMS_IMU1] = in[VPMS_CAN_IN_COASTED1];
        out->counters.coasted_ticks[VPMS_IMU2] = in[VPMS_CAN_IN_COASTED2];
    } else {
        vpms_sensor_health_t *h = &out->health[pdu - (unsigned)VPMS_CAN_PDU_HEALTH_IMU1];
        const uint32_t *u = p->u32;
        h->accepted = u[0];
        h->rejected_nonfinite = u[1];
        h->rejected_range = u[2];
        h->rejected_time = u[3];
        h->rejected_late = u[4];
        h->rejected_gate = u[5];
        h->rejected_full = u[6];
        h->missing = u[7];
        h->rejected_stuck = u[8];
    }
    return VPMS_OK;
}

/* ---- receiver ------------------------------------------------------------- */

enum { ASM_IDLE = 0, ASM_ACTIVE = 1, ASM_SKIP = 2 };

void vpms_can_rx_init(vpms_can_rx_t *rx)
{
    if (rx != NULL) {
        memset(rx, 0, sizeof *rx);
    }
}

void vpms_can_rx_resync(vpms_can_rx_t *rx)
{
    if (rx == NULL) {
        return;
    }
    memset(rx->have_ctr, 0, sizeof rx->have_ctr);
    memset(rx->active, 0, sizeof rx->active);
    memset(rx->next_part, 0, sizeof rx->next_part);
    rx->ns_mask = 0u;
}

/* Counter check; returns the delta (1 = in sequence, 0 = repeated), updates state
 * unless repeated. modulo is 256 (FD) or 16 (classic). */
static unsigned check_counter(vpms_can_rx_t *rx, unsigned pdu, int classic, unsigned ctr,
                              unsigned modulo)
{
    const int c = classic ? 1 : 0;
    unsigned delta = 1u;
    if (rx->have_ctr[pdu][c]) {
        delta = (ctr + modulo - rx->last_ctr[pdu][c]) % modulo;
        if (delta == 0u) {
            ++rx->e2e[pdu].repeated;
            return 0u;
        }
        rx->e2e[pdu].lost += delta - 1u;
    }
    rx->have_ctr[pdu][c] = 1u;
    rx->last_ctr[pdu][c] = (uint8_t)ctr;
    return delta;
}

static void reject_assembly(vpms_can_rx_t *rx, unsigned pdu)
{
    if (rx->active[pdu] != ASM_SKIP) {
        ++rx->e2e[pdu].reassembly;
    }
    rx->active[pdu] = ASM_SKIP;
}

vpms_status_t vpms_can_rx_frame(vpms_can_rx_t *rx, const vpms_can_frame_t *f, unsigned *pdu,
                                vpms_can_payload_t *p)
{
    if (rx == NULL || f == NULL || pdu == NULL || p == NULL) {
        return VPMS_E_NULL;
    }
    unsigned k;
    int classic;
    if (vpms_can_lookup(f->id, &k, &classic) != VPMS_OK) {
        ++rx->unknown_id;
        return VPMS_E_RANGE;
    }
    const vpms_can_pdu_info_t *in = &pdu_table[k];
    vpms_can_e2e_t *e = &rx->e2e[k];
    if (!classic) {
        if (!f->fd || f->len != in->fd_len) {
            ++e->length;
            return VPMS_E_FORMAT;
        }
        const uint16_t crc = (uint16_t)(f->data[0] | (f->data[1] << 8));
        if (crc != fd_crc(f->data, f->len, in->id)) {
            ++e->crc;
            return VPMS_E_FORMAT;
        }
        if (check_counter(rx, k, 0, f->data[2], 256u) == 0u) {
            return VPMS_E_FORMAT;
        }
        ++e->ok;
        get_body(f->data + 3, in, p);
        *pdu = k;
        return VPMS_OK;
    }
    if (f->fd || f->len != VPMS_CAN_CLASSIC_LEN) {
        ++e->length;
        return VPMS_E_FORMAT;
    }
    if (f->data[0] != classic_crc(f->data, f->id)) {
        ++e->crc;
        return VPMS_E_FORMAT;
    }
    const unsigned part = f->data[1] & 0x0Fu;
    if (part >= in->parts) {
        ++e->length;
        return VPMS_E_FORMAT;
    }
    const unsigned delta = check_counter(rx, k, 1, (unsigned)(f->data[1] >> 4), 16u);
    if (delta == 0u) {
        return VPMS_E_FORMAT;
    }
    ++e->ok;
    if (part == 0u) {
        if (rx->active[k] == ASM_ACTIVE) {
            ++e->reassembly;     /* the previous PDU never completed */
        }
        rx->active[k] = ASM_ACTIVE;
        rx->next_part[k] = 0u;
    } else if (rx->active[k] != ASM_ACTIVE || part != rx->next_part[k] || delta != 1u) {
        reject_assembly(rx, k);
        return VPMS_E_FORMAT;
    }
    memcpy(rx->body[k] + VPMS_CAN_CLASSIC_CHUNK * part, f->data + 2, VPMS_CAN_CLASSIC_CHUNK);
    rx->next_part[k] = (uint8_t)(part + 1u);
    if (part + 1u < in->parts) {
        return VPMS_E_EMPTY;
    }
    rx->active[k] = ASM_IDLE;
    const size_t n = body_len(in);
    const uint8_t did[2] = { (uint8_t)(in->id & 0xFFu), (uint8_t)((in->id >> 8) & 0xFFu) };
    const uint16_t crc = vpms_can_crc16(vpms_can_crc16(0xFFFFu, rx->body[k], n), did, 2u);
    if (crc != (uint16_t)(rx->body[k][n] | (rx->body[k][n + 1u] << 8))) {
        ++e->reassembly;
        return VPMS_E_FORMAT;
    }
    get_body(rx->body[k], in, p);
    *pdu = k;
    return VPMS_OK;
}

/* NS PDU k (0, 1, 2) with payload p into the pending NS sample. */
static int ns_add(vpms_can_rx_t *rx, unsigned k, const vpms_can_payload_t *p)
{
    if (rx->ns_mask != 0u && rx->ns.t_us != p->t_us) {
        ++rx->e2e[VPMS_CAN_PDU_NS_PV].incomplete;
        rx->ns_mask = 0u;
    }
    if (rx->ns_mask == 0u) {
        rx->ns.t_us = p->t_us;
        rx->ns_status = 0u;
    }
    if (rx->ns_mask & (1u << k)) {   /* the same part twice (cannot pass E2E, kept safe) */
        ++rx->e2e[VPMS_CAN_PDU_NS_PV].incomplete;
    }
    rx->ns_mask = (uint8_t)(rx->ns_mask | (1u << k));
    rx->ns_status = (uint8_t)(rx->ns_status | p->status);
    for (int i = 0; i < 3; ++i) {
        if (k == 0u) {
            rx->ns.r_ecef_m[i] = p->f64[i];
            rx->ns.u_ecef_mps[i] = p->f64[3 + i];
        } else if (k == 1u) {
            rx->ns.a_ns_to_ecef[0][i] = p->f64[i];
            rx->ns.a_ns_to_ecef[1][i] = p->f64[3 + i];
        } else {
            rx->ns.a_ns_to_ecef[2][i] = p->f64[i];
        }
    }
    if (rx->ns_mask == 7u) {
        rx->ns_mask = 0u;
        return 1;
    }
    return 0;
}

vpms_status_t vpms_can_rx_sample(vpms_can_rx_t *rx, const vpms_can_frame_t *f,
                                 vpms_can_sample_t *s, unsigned *pdu, vpms_can_payload_t *p)
{
    if (rx == NULL || f == NULL || s == NULL) {
        return VPMS_E_NULL;
    }
    unsigned k = 0;
    vpms_can_payload_t pl;
    const vpms_status_t st = vpms_can_rx_frame(rx, f, &k, &pl);
    if (st != VPMS_OK) {
        return st;
    }
    if (pdu != NULL) {
        *pdu = k;
    }
    if (p != NULL) {
        *p = pl;
    }
    switch (k) {
    case VPMS_CAN_PDU_IMU1:
    case VPMS_CAN_PDU_IMU2:
        s->kind = VPMS_CAN_SAMPLE_IMU;
        s->which = (k == VPMS_CAN_PDU_IMU1) ? VPMS_IMU1 : VPMS_IMU2;
        s->status = pl.status;
        s->u.imu.t_us = pl.t_us;
        for (int i = 0; i < 3; ++i) {
            s->u.imu.w_body_rad_s[i] = pl.f64[i];
            s->u.imu.f_body_mps2[i] = pl.f64[3 + i];
        }
        return VPMS_OK;
    case VPMS_CAN_PDU_DS:
        s->kind = VPMS_CAN_SAMPLE_DS;
        s->which = 0;
        s->status = pl.status;
        s->u.ds.t_us = pl.t_us;
        for (int i = 0; i < 3; ++i) {
            s->u.ds.r_k2_ns_m[i] = pl.f64[i];
        }
        return VPMS_OK;
    case VPMS_CAN_PDU_NS_PV:
    case VPMS_CAN_PDU_NS_ATT01:
    case VPMS_CAN_PDU_NS_ATT2:
        if (ns_add(rx, k - (unsigned)VPMS_CAN_PDU_NS_PV, &pl)) {
            s->kind = VPMS_CAN_SAMPLE_NS;
            s->which = 0;
            s->status = rx->ns_status;
            s->u.ns = rx->ns;
            return VPMS_OK;
        }
        return VPMS_E_EMPTY;
    default:
        return VPMS_E_EMPTY;
    }
}

void vpms_can_rx_totals(const vpms_can_rx_t *rx, uint32_t ph[VPMS_CAN_N_PH])
{
    if (rx == NULL || ph == NULL) {
        return;
    }
    for (int i = VPMS_CAN_PH_FRAMES; i <= VPMS_CAN_PH_INCOMPLETE; ++i) {
        ph[i] = 0u;
    }
    for (unsigned k = 0; k < (unsigned)VPMS_CAN_N_PDU; ++k) {
        const vpms_can_e2e_t *e = &rx->e2e[k];
        ph[VPMS_CAN_PH_FRAMES] += e->ok;
        ph[VPMS_CAN_PH_CRC] += e->crc;
        ph[VPMS_CAN_PH_REPEATED] += e->repeated;
        ph[VPMS_CAN_PH_LOST] += e->lost;
        ph[VPMS_CAN_PH_LENGTH] += e->length;
        ph[VPMS_CAN_PH_REASSEMBLY] += e->reassembly;
        ph[VPMS_CAN_PH_INCOMPLETE] += e->incomplete;
    }
}
