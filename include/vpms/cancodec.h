/**
 * @file cancodec.h
 * @brief CAN / CAN FD frame codec of the vpms sensor and output protocol
 *        (issue 7), with AUTOSAR-E2E-style protection. Pure C, no I/O, no heap:
 *        the Linux SocketCAN port and firmware driving a CAN controller share it.
 *
 * Protocol (full text: port/socketcan/PROTOCOL.md; machine-readable:
 * port/socketcan/vpms.dbc, generated from the table in src/cancodec.c).
 *
 * A PDU is one self-contained record: status byte, a time stamp t_us (int64,
 * the sensor's own microsecond clock, vpms.h) and up to 6 IEEE-754 binary64
 * values or up to 12 uint32 counters. Doubles are sent bit-exact ("full
 * precision"): the receiver hands the core exactly the values the sensor
 * produced, so a replay over CAN gives the offline run bit for bit.
 * All multi-byte fields are little-endian (DBC "@1", Intel).
 *
 * CAN FD (preferred, one frame per PDU, 11-bit id = the PDU's id):
 *   byte 0-1  CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) over bytes 2..len-1
 *             then the data id (= the 11-bit CAN id, low byte, high byte): E2E P5 style
 *   byte 2    rolling counter 0..255, +1 per frame of this id
 *   byte 3    status (VPMS_CAN_STATUS_*)
 *   byte 4-11 t_us, int64
 *   byte 12-  n_f64 doubles, then n_u32 uint32; zero padding up to the FD length
 *
 * Classic CAN (8 bytes, id = PDU id + VPMS_CAN_CLASSIC_ID_OFFSET): the body
 * [status, t_us, values..., CRC-16 of the body then the PDU's FD id] is cut into
 * 6-byte chunks, one per frame:
 *   byte 0    CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xorout 0xFF) over bytes
 *             1..7 then the data id = this frame's CAN id (low, high): E2E P1/P2 style
 *   byte 1    counter (high nibble, 0..15, +1 per frame of this id) | part (low nibble)
 *   byte 2-7  chunk `part` of the body (the last chunk zero padded)
 * A receiver accepts a PDU only when parts 0..n-1 arrived with consecutive
 * counters and the body CRC matches; anything else rejects the whole PDU.
 *
 * E2E checks at the receiver, per id: bad CRC -> dropped (crc); counter equal
 * to the previous one -> stale repetition, dropped (repeated); counter jump of
 * d > 1 -> accepted, d - 1 frames counted lost; wrong length or FD flag ->
 * dropped (length); the first frame after init/resync sets the counter.
 */
#ifndef VPMS_CANCODEC_H
#define VPMS_CANCODEC_H

#include <stddef.h>
#include <stdint.h>

#include "vpms/status.h"
#include "vpms/vpms.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VPMS_CAN_FD_MAX_LEN 64u
#define VPMS_CAN_CLASSIC_LEN 8u
#define VPMS_CAN_CLASSIC_ID_OFFSET 0x400u   /**< classic id = FD id + this */
#define VPMS_CAN_CLASSIC_CHUNK 6u           /**< body bytes per classic frame */
#define VPMS_CAN_MAX_F64 6u
#define VPMS_CAN_MAX_U32 12u
#define VPMS_CAN_MAX_PARTS 10u              /**< classic frames of the largest PDU */
/** Largest classic body: status + t_us + 6 doubles + CRC-16, padded to chunks. */
#define VPMS_CAN_MAX_BODY (VPMS_CAN_MAX_PARTS * VPMS_CAN_CLASSIC_CHUNK)

/** Status bits of a sensor PDU (byte 3 / body byte 0). */
#define VPMS_CAN_STATUS_FAULT 0x01u      /**< sensor reports the sample invalid: not used */
#define VPMS_CAN_STATUS_SATURATED 0x02u  /**< a channel clipped (informative) */

/** The PDUs of the protocol, in table order (= DBC order). */
typedef enum {
    VPMS_CAN_PDU_IMU1 = 0,   /**< 0x100 IMU1 sample: w_body[3] rad/s, f_body[3] m/s^2 */
    VPMS_CAN_PDU_IMU2,       /**< 0x101 IMU2 sample */
    VPMS_CAN_PDU_DS,         /**< 0x110 DS sample: r_k2_ns[3] m */
    VPMS_CAN_PDU_NS_PV,      /**< 0x120 NS position r_ecef[3] m, velocity u_ecef[3] m/s */
    VPMS_CAN_PDU_NS_ATT01,   /**< 0x121 NS attitude a_ns_to_ecef rows 0 and 1 */
    VPMS_CAN_PDU_NS_ATT2,    /**< 0x122 NS attitude row 2 */
    VPMS_CAN_PDU_OUT_DV,     /**< 0x180 output disp_body1[3] m, vel_body1[3] m/s */
    VPMS_CAN_PDU_OUT_AD,     /**< 0x181 output acc_body1[3] m/s^2, dyn_disp_body1[3] m */
    VPMS_CAN_PDU_OUT_SIG,    /**< 0x182 output disp_sigma[3] m, vel_sigma[3] m/s */
    VPMS_CAN_PDU_OUT_REL,    /**< 0x183 airframe-relative vel_rel_body1[3] m/s, acc_rel_body1[3] m/s^2 */
    VPMS_CAN_PDU_OUT_RELSIG, /**< 0x184 vel_rel_sigma[3] m/s, acc_rel_sigma[3] m/s^2 */
    VPMS_CAN_PDU_OUT_INTEG,  /**< 0x185 integrity: valid, VPMS_INV_* bits, ds_age, counters (9 uint32, VPMS_CAN_IN_*) */
    VPMS_CAN_PDU_HEALTH_IMU1,/**< 0x190 core health of IMU1: the 9 vpms_sensor_health_t counters */
    VPMS_CAN_PDU_HEALTH_IMU2,/**< 0x191 */
    VPMS_CAN_PDU_HEALTH_DS,  /**< 0x192 */
    VPMS_CAN_PDU_HEALTH_NS,  /**< 0x193 */
    VPMS_CAN_PDU_PORT_HEALTH,/**< 0x194 receiving port's health: 12 counters (VPMS_CAN_PH_*) */
    VPMS_CAN_PDU_FLOW,       /**< 0x1F0 receiver's progress: t_us of the tick processed */
    VPMS_CAN_N_PDU
} vpms_can_pdu_t;

/** Index of each uint32 in the OUT_INTEG PDU (u32[]). */
enum {
    VPMS_CAN_IN_VALID = 0,    /**< vpms_output_t.valid: 1 valid, 0 not */
    VPMS_CAN_IN_INTEGRITY,    /**< vpms_output_t.integrity: the VPMS_INV_* bits (0 = valid) */
    VPMS_CAN_IN_DS_AGE,       /**< ds_age_s in VPMS_CAN_AGE_RES_S steps (see below) */
    VPMS_CAN_IN_RESETS1,      /**< counters.resets[VPMS_IMU1] */
    VPMS_CAN_IN_RESETS2,      /**< counters.resets[VPMS_IMU2] */
    VPMS_CAN_IN_NS_STEPS,     /**< counters.ns_steps */
    VPMS_CAN_IN_CLOCK_STEPS,  /**< counters.clock_steps */
    VPMS_CAN_IN_COASTED1,     /**< counters.coasted_ticks[VPMS_IMU1] */
    VPMS_CAN_IN_COASTED2,     /**< counters.coasted_ticks[VPMS_IMU2] */
    VPMS_CAN_N_IN
};

/** ds_age_s on the bus (OUT_INTEG): unsigned, 1 ms per step, rounded to the
 *  nearest step (error <= 0.5 ms; the DS period is 10 ms); ages from
 *  VPMS_CAN_AGE_MAX steps (4 294 967.294 s, 49.7 days) on are sent as
 *  VPMS_CAN_AGE_MAX ("at least"); NaN or a negative age as VPMS_CAN_AGE_NA
 *  (decoded to NaN). The only fixed-point value of the protocol: the
 *  vibration values stay binary64, bit-exact. */
#define VPMS_CAN_AGE_RES_S 0.001
#define VPMS_CAN_AGE_MAX 0xFFFFFFFEu
#define VPMS_CAN_AGE_NA 0xFFFFFFFFu

/** Index of each counter in the PORT_HEALTH PDU (u32[]). */
enum {
    VPMS_CAN_PH_FRAMES = 0,   /**< frames accepted */
    VPMS_CAN_PH_CRC,          /**< bad CRC (frame dropped) */
    VPMS_CAN_PH_REPEATED,     /**< repeated counter (stale, dropped) */
    VPMS_CAN_PH_LOST,         /**< frames lost (counter jumps) */
    VPMS_CAN_PH_LENGTH,       /**< wrong length / FD flag / unknown part */
    VPMS_CAN_PH_REASSEMBLY,   /**< classic PDU rejected (missing part, order, body CRC) */
    VPMS_CAN_PH_INCOMPLETE,   /**< NS sample with a missing PDU */
    VPMS_CAN_PH_TIMEOUT,      /**< sensor sample declared missing after the wait timeout */
    VPMS_CAN_PH_BUS_OFF,      /**< bus-off: error frame or interface down */
    VPMS_CAN_PH_ERR_PASSIVE,  /**< controller error-passive (error frame) */
    VPMS_CAN_PH_OVERFLOW,     /**< controller/socket receive overflow (frames dropped) */
    VPMS_CAN_PH_RECONNECT,    /**< socket reopened after the interface came back */
    VPMS_CAN_N_PH
};

/** One CAN frame as the codec sees it (SocketCAN's canfd_frame without flags). */
typedef struct {
    uint32_t id;                       /**< 11-bit identifier */
    uint8_t len;                       /**< payload bytes */
    uint8_t fd;                        /**< 1: CAN FD frame, 0: classic */
    uint8_t data[VPMS_CAN_FD_MAX_LEN];
} vpms_can_frame_t;

/** The decoded content of one PDU. */
typedef struct {
    uint8_t status;
    int64_t t_us;
    double f64[VPMS_CAN_MAX_F64];
    uint32_t u32[VPMS_CAN_MAX_U32];
} vpms_can_payload_t;

/** Static description of a PDU. */
typedef struct {
    uint32_t id;          /**< 11-bit CAN FD id; classic = id + VPMS_CAN_CLASSIC_ID_OFFSET */
    const char *name;     /**< DBC message name (FD) */
    uint8_t n_f64;        /**< doubles after t_us */
    uint8_t n_u32;        /**< uint32 after the doubles */
    uint8_t fd_len;       /**< CAN FD payload length (a valid FD length) */
    uint8_t parts;        /**< classic frames per PDU */
    const char *const *sig;   /**< value names (n_f64 + n_u32), DBC signal names */
    const char *const *unit;  /**< their units */
    const double *scale;      /**< DBC scale of each uint32 (n_u32 entries; NULL: all 1) */
} vpms_can_pdu_info_t;

/** @return the description of pdu, or NULL when pdu >= VPMS_CAN_N_PDU. */
const vpms_can_pdu_info_t *vpms_can_pdu_info(unsigned pdu);

/**
 * Map a CAN id to a PDU.
 * @return VPMS_OK (*pdu set, *classic = 1 for a classic-variant id), VPMS_E_NULL,
 *         VPMS_E_RANGE (not one of ours).
 */
vpms_status_t vpms_can_lookup(uint32_t id, unsigned *pdu, int *classic);

/** CRC-16/CCITT-FALSE of n bytes, continuing from crc (start with 0xFFFF). */
uint16_t vpms_can_crc16(uint16_t crc, const uint8_t *data, size_t n);
/** CRC-8/SAE-J1850 register update of n bytes from crc (start 0xFF; final xor 0xFF by caller). */
uint8_t vpms_can_crc8(uint8_t crc, const uint8_t *data, size_t n);

/* ---- transmitter ---------------------------------------------------------- */

typedef struct {
    uint8_t counter[VPMS_CAN_N_PDU];   /**< next counter per PDU (FD: 8 bit, classic: 4 bit) */
} vpms_can_tx_t;

/** Reset all counters to 0. Does nothing for NULL. */
void vpms_can_tx_init(vpms_can_tx_t *tx);

/**
 * Encode one PDU: 1 frame in CAN FD, vpms_can_pdu_info(pdu)->parts frames in classic.
 * Values beyond the PDU's n_f64 / n_u32 are ignored. Advances the PDU's counter.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_RANGE (pdu unknown);
 *         VPMS_E_SIZE (max_frames too small; nothing written, counter kept).
 */
vpms_status_t vpms_can_encode(vpms_can_tx_t *tx, unsigned pdu, const vpms_can_payload_t *p,
                              int classic, vpms_can_frame_t *frames, size_t max_frames,
                              size_t *n_frames);

/** IMU sample `which` (VPMS_IMU1/2) -> its PDU. Returns as vpms_can_encode,
 *  VPMS_E_RANGE for a bad which. */
vpms_status_t vpms_can_encode_imu(vpms_can_tx_t *tx, int which, const vpms_imu_sample_t *s,
                                  uint8_t status, int classic, vpms_can_frame_t *frames,
                                  size_t max_frames, size_t *n_frames);
vpms_status_t vpms_can_encode_ds(vpms_can_tx_t *tx, const vpms_ds_sample_t *s, uint8_t status,
                                 int classic, vpms_can_frame_t *frames, size_t max_frames,
                                 size_t *n_frames);
/** NS sample -> NS_PV, NS_ATT01, NS_ATT2 (3 FD frames). */
vpms_status_t vpms_can_encode_ns(vpms_can_tx_t *tx, const vpms_ns_sample_t *s, uint8_t status,
                                 int classic, vpms_can_frame_t *frames, size_t max_frames,
                                 size_t *n_frames);
/** Output -> OUT_DV, OUT_AD, OUT_SIG, OUT_REL, OUT_RELSIG, OUT_INTEG (6 FD frames)
 *  and, when with_health, the 4 HEALTH PDUs. t_us of every PDU is out->t_us; the
 *  status byte of every one is VPMS_CAN_STATUS_FAULT while !out->valid (so each
 *  frame says on its own whether its values may be used), else 0. */
vpms_status_t vpms_can_encode_output(vpms_can_tx_t *tx, const vpms_output_t *out, int with_health,
                                     int classic, vpms_can_frame_t *frames, size_t max_frames,
                                     size_t *n_frames);

/** ds_age_s -> its OUT_INTEG raw value (VPMS_CAN_AGE_RES_S steps, saturating;
 *  VPMS_CAN_AGE_NA for NaN or a negative age). */
uint32_t vpms_can_age_to_raw(double age_s);
/** OUT_INTEG raw age -> s (NaN for VPMS_CAN_AGE_NA). */
double vpms_can_age_from_raw(uint32_t raw);

/* ---- receiver ------------------------------------------------------------- */

/** E2E counters of one PDU at the receiver. */
typedef struct {
    uint32_t ok;          /**< frames accepted */
    uint32_t crc;         /**< bad CRC: dropped */
    uint32_t repeated;    /**< counter repeated: stale, dropped */
    uint32_t lost;        /**< frames missing (counter jumps) */
    uint32_t length;      /**< wrong length, FD flag or part index: dropped */
    uint32_t reassembly;  /**< classic PDU rejected */
    uint32_t incomplete;  /**< NS sample dropped for a missing/mismatched PDU */
} vpms_can_e2e_t;

typedef struct {
    uint8_t have_ctr[VPMS_CAN_N_PDU][2];   /**< [pdu][classic] counter known */
    uint8_t last_ctr[VPMS_CAN_N_PDU][2];
    uint8_t active[VPMS_CAN_N_PDU];        /**< classic reassembly in progress */
    uint8_t next_part[VPMS_CAN_N_PDU];
    uint8_t body[VPMS_CAN_N_PDU][VPMS_CAN_MAX_BODY];
    /* NS assembly of the three NS PDUs */
    uint8_t ns_mask;
    uint8_t ns_status;
    vpms_ns_sample_t ns;
    vpms_can_e2e_t e2e[VPMS_CAN_N_PDU];
    uint32_t unknown_id;                   /**< frames with an id not ours */
} vpms_can_rx_t;

/** Clear all state and counters. Does nothing for NULL. */
void vpms_can_rx_init(vpms_can_rx_t *rx);

/** Forget counters and partial PDUs (keep the statistics): after a reconnect,
 *  so the first frame re-synchronises instead of counting a huge loss. */
void vpms_can_rx_resync(vpms_can_rx_t *rx);

/**
 * Feed one received frame.
 * @return VPMS_OK (a complete PDU: *pdu and *p set); VPMS_E_EMPTY (a classic
 *         part consumed, PDU not complete yet); VPMS_E_FORMAT (dropped and
 *         counted: CRC, repeated counter, length, reassembly); VPMS_E_RANGE
 *         (id not ours, counted in unknown_id); VPMS_E_NULL.
 */
vpms_status_t vpms_can_rx_frame(vpms_can_rx_t *rx, const vpms_can_frame_t *f, unsigned *pdu,
                                vpms_can_payload_t *p);

typedef enum {
    VPMS_CAN_SAMPLE_NONE = 0,
    VPMS_CAN_SAMPLE_IMU,
    VPMS_CAN_SAMPLE_DS,
    VPMS_CAN_SAMPLE_NS
} vpms_can_sample_kind_t;

/** A complete sensor sample decoded from the bus. */
typedef struct {
    vpms_can_sample_kind_t kind;
    int which;            /**< IMU: VPMS_IMU1 / VPMS_IMU2 */
    uint8_t status;
    union {
        vpms_imu_sample_t imu;
        vpms_ds_sample_t ds;
        vpms_ns_sample_t ns;
    } u;
} vpms_can_sample_t;

/**
 * Feed one frame and assemble sensor samples (NS from its three PDUs with the
 * same t_us; a new t_us before all three arrived counts `incomplete` on NS_PV
 * and starts over).
 * @return VPMS_OK (*s holds a complete sample); VPMS_E_EMPTY (frame consumed,
 *         no sample completed: a classic part, an NS part, or a non-sensor PDU,
 *         whose payload is then in *pdu / *p if those are not NULL);
 *         VPMS_E_FORMAT, VPMS_E_RANGE, VPMS_E_NULL as vpms_can_rx_frame.
 */
vpms_status_t vpms_can_rx_sample(vpms_can_rx_t *rx, const vpms_can_frame_t *f,
                                 vpms_can_sample_t *s, unsigned *pdu, vpms_can_payload_t *p);

/**
 * Put a decoded output or core-health PDU (pdu, p as vpms_can_rx_frame gives
 * them) into out: out->t_us and the fields that PDU carries (OUT_INTEG: valid,
 * integrity, ds_age_s, counters; HEALTH_*: health[sensor]); the other fields
 * are left as they are, so the PDUs of one tick fill one vpms_output_t.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_RANGE (not an output or HEALTH_* PDU;
 *         out untouched).
 */
vpms_status_t vpms_can_decode_output(unsigned pdu, const vpms_can_payload_t *p,
                                     vpms_output_t *out);

/** Sum of the E2E counters over all PDUs (fills VPMS_CAN_PH_FRAMES..INCOMPLETE
 *  of ph[VPMS_CAN_N_PH]; leaves the others). Does nothing for NULL. */
void vpms_can_rx_totals(const vpms_can_rx_t *rx, uint32_t ph[VPMS_CAN_N_PH]);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_CANCODEC_H */
