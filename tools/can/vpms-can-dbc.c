/*
 * vpms-can-dbc: print the DBC description of the vpms CAN protocol from the
 * codec's own table (src/cancodec.c). port/socketcan/vpms.dbc is its output;
 * test/test_cancodec.c parses that file independently and decodes frames with it.
 *
 *   vpms-can-dbc > port/socketcan/vpms.dbc
 */
#include <stdio.h>

#include "sim/cli.h"
#include "vpms/cancodec.h"
#include "vpms/vpms.h"

static const char *const PROG = "vpms-can-dbc";
static const char *const SYN = "> vpms.dbc";
static const char *const PURPOSE =
    "Print the DBC description of the vpms CAN protocol, generated from the codec's table\n"
    "(port/socketcan/vpms.dbc is this output; make can-dbc-check compares them).";
static const cli_opt_t OPTS[] = {{NULL, NULL, NULL, NULL}};

/* Nodes: the four sensors, the vpms computer (FCU) and a monitor (recorder,
 * ground station) that reads the outputs. */
static const char *const NODES = "VPMS_IMU1 VPMS_IMU2 VPMS_DS VPMS_NS VPMS_FCU VPMS_MONITOR";
static const char *g_rx = "VPMS_FCU"; /* receivers of the message being printed */

/* Sender of a PDU's frames. */
static const char *sender(unsigned k)
{
    switch (k) {
    case VPMS_CAN_PDU_IMU1: return "VPMS_IMU1";
    case VPMS_CAN_PDU_IMU2: return "VPMS_IMU2";
    case VPMS_CAN_PDU_DS: return "VPMS_DS";
    case VPMS_CAN_PDU_NS_PV:
    case VPMS_CAN_PDU_NS_ATT01:
    case VPMS_CAN_PDU_NS_ATT2: return "VPMS_NS";
    default: return "VPMS_FCU";
    }
}

static int is_sensor(unsigned k)
{
    return k <= (unsigned)VPMS_CAN_PDU_NS_ATT2;
}

/* The vibration output PDUs: their status byte is FAULT while the output is not valid. */
static int is_output(unsigned k)
{
    return k >= (unsigned)VPMS_CAN_PDU_OUT_DV && k <= (unsigned)VPMS_CAN_PDU_OUT_INTEG;
}

/* Receivers: the FCU takes the sensors; the monitor the outputs and health;
 * the sensors (their producer) the FLOW frames. */
static const char *receivers(unsigned k)
{
    if (is_sensor(k)) {
        return "VPMS_FCU";
    }
    return k == (unsigned)VPMS_CAN_PDU_FLOW ? "VPMS_IMU1,VPMS_IMU2,VPMS_DS,VPMS_NS" : "VPMS_MONITOR";
}

/* Nominal period in ms at the default configuration (vpms_config_default):
 * sensors at their rates, outputs at each filter update, health every 10th
 * update (port/socketcan/PROTOCOL.md); 0 for the event-driven FLOW frames. */
static unsigned cycle_ms(unsigned k)
{
    vpms_config_t c;
    vpms_config_default(&c);
    const unsigned out_ms = 1000u * c.filter_divisor / c.imu_rate_hz;
    switch (k) {
    case VPMS_CAN_PDU_IMU1:
    case VPMS_CAN_PDU_IMU2: return 1000u / c.imu_rate_hz;
    case VPMS_CAN_PDU_DS: return 1000u / c.ds_rate_hz;
    case VPMS_CAN_PDU_NS_PV:
    case VPMS_CAN_PDU_NS_ATT01:
    case VPMS_CAN_PDU_NS_ATT2: return 1000u / c.ns_rate_hz;
    case VPMS_CAN_PDU_OUT_DV:
    case VPMS_CAN_PDU_OUT_AD:
    case VPMS_CAN_PDU_OUT_SIG:
    case VPMS_CAN_PDU_OUT_REL:
    case VPMS_CAN_PDU_OUT_RELSIG:
    case VPMS_CAN_PDU_OUT_INTEG: return out_ms;
    case VPMS_CAN_PDU_FLOW: return 0u;
    default: return 10u * out_ms;
    }
}

static const char *const STATUS_VALUES = "3 \"FAULT_SATURATED\" 2 \"SATURATED\" 1 \"FAULT\" 0 \"OK\"";

static void sig_scaled(const char *name, const char *mux, unsigned start, unsigned len,
                       int is_signed, const char *scale, const char *unit)
{
    printf(" SG_ %s%s%s : %u|%u@1%c (%s,0) [0|0] \"%s\" %s\n", name, mux[0] ? " " : "",
           mux, start, len, is_signed ? '-' : '+', scale, unit, g_rx);
}

static void sig(const char *name, const char *mux, unsigned start, unsigned len, int is_signed,
                const char *unit)
{
    sig_scaled(name, mux, start, len, is_signed, "1", unit);
}

int main(int argc, char **argv)
{
    const int pre = cli_prescan(argc, argv, PROG, SYN, PURPOSE, OPTS, 0);
    if (pre >= 0) {
        return pre;
    }
    printf("VERSION \"vpms 1\"\n\n\nNS_ :\n\tCM_\n\tBA_DEF_\n\tBA_\n\tVAL_\n\tBA_DEF_DEF_\n"
           "\tVAL_TABLE_\n\tSIG_VALTYPE_\n\nBS_:\n\nBU_: %s\n\n", NODES);
    printf("VAL_TABLE_ VpmsSensorStatus %s ;\n\n", STATUS_VALUES);
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        const vpms_can_pdu_info_t *in = vpms_can_pdu_info(k);
        /* CAN FD: one frame per PDU */
        g_rx = receivers(k);
        printf("BO_ %u %s: %u %s\n", (unsigned)in->id, in->name, (unsigned)in->fd_len, sender(k));
        sig("crc16", "", 0, 16, 0, "");
        sig("counter", "", 16, 8, 0, "");
        sig("status", "", 24, 8, 0, "");
        sig_scaled("t", "", 32, 64, 1, "1E-006", "s"); /* raw: integer us */
        unsigned bit = 96;
        for (unsigned i = 0; i < in->n_f64; ++i, bit += 64) {
            sig(in->sig[i], "", bit, 64, 1, in->unit[i]);
        }
        for (unsigned i = 0; i < in->n_u32; ++i, bit += 32) {
            char scale[32];
            snprintf(scale, sizeof scale, "%.17g", in->scale != NULL ? in->scale[i] : 1.0);
            sig_scaled(in->sig[in->n_f64 + i], "", bit, 32, 0, scale, in->unit[in->n_f64 + i]);
        }
        printf("\n");
        /* classic CAN: the body in 6-byte chunks, multiplexed by the part index */
        printf("BO_ %u %s_C: 8 %s\n", (unsigned)(in->id + VPMS_CAN_CLASSIC_ID_OFFSET), in->name,
               sender(k));
        sig("crc8", "", 0, 8, 0, "");
        sig("part", "M", 8, 4, 0, "");
        sig("counter", "", 12, 4, 0, "");
        for (unsigned p = 0; p < in->parts; ++p) {
            char name[16], mux[8];
            snprintf(name, sizeof name, "chunk%u", p);
            snprintf(mux, sizeof mux, "m%u", p);
            sig(name, mux, 16, 48, 0, "");
        }
        printf("\n");
    }
    printf("\nCM_ \"vpms vibration measurement: sensor samples (IMU, DS, NS) and outputs. "
           "All fields little-endian. CAN FD frames: crc16 = CRC-16/CCITT-FALSE over bytes "
           "2..len-1 then the data id (= CAN id, low byte first); counter +1 per frame. Classic "
           "frames (id + 0x400): crc8 = CRC-8/SAE-J1850 over bytes 1..7 then the frame id; the "
           "body (status, t_us, values, CRC-16) is split in 6-byte chunks by part. "
           "See port/socketcan/PROTOCOL.md.\";\n");
    printf("CM_ BU_ VPMS_IMU1 \"IMU1, wing root (fuselage), 1 kHz\";\n"
           "CM_ BU_ VPMS_IMU2 \"IMU2, wing tip, 1 kHz\";\n"
           "CM_ BU_ VPMS_DS \"displacement sensor (O1->O2 in NS axes), 100 Hz\";\n"
           "CM_ BU_ VPMS_NS \"aircraft navigation system (position, velocity, attitude), 10 Hz\";\n"
           "CM_ BU_ VPMS_FCU \"the vpms computer: consumes the sensors, sends outputs, health, FLOW\";\n"
           "CM_ BU_ VPMS_MONITOR \"reader of the outputs (recorder, ground station)\";\n");
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        const vpms_can_pdu_info_t *in = vpms_can_pdu_info(k);
        if (is_sensor(k)) {
            printf("CM_ SG_ %u status \"sensor status bits: bit0 FAULT (sample invalid, not used), bit1 "
                   "SATURATED (informative)\";\n",
                   (unsigned)in->id);
        } else if (is_output(k)) {
            printf("CM_ SG_ %u status \"bit0 FAULT: the output is not valid (vpms_output_t.valid "
                   "0, reasons in VPMS_OUT_INTEG integrity), do not use its values\";\n",
                   (unsigned)in->id);
        }
        printf("CM_ BO_ %u \"%s, CAN FD, %u bytes, %u doubles, %u uint32\";\n", (unsigned)in->id,
               in->name, (unsigned)in->fd_len, (unsigned)in->n_f64, (unsigned)in->n_u32);
        printf("CM_ BO_ %u \"%s, classic CAN variant, %u parts\";\n",
               (unsigned)(in->id + VPMS_CAN_CLASSIC_ID_OFFSET), in->name, (unsigned)in->parts);
    }
    {
        const unsigned id = (unsigned)vpms_can_pdu_info(VPMS_CAN_PDU_OUT_INTEG)->id;
        printf("CM_ SG_ %u integrity \"0 = valid, else the VPMS_INV_* bits of include/vpms/vpms.h: "
               "bit0 COAST_IMU1, 1 COAST_IMU2, 2 STUCK, 3 STOPPED, 4 RESET, 5 NO_BASE, 6 CLOCK_STEP, "
               "7 DS_STALE, 8 GATED, 9 NS_STALE, 10 SETTLING, 11 SUSPECT\";\n", id);
        printf("CM_ SG_ %u ds_age \"time since the last accepted DS update, 1 ms steps rounded; "
               "4294967.294 s or more saturates there; raw 0xFFFFFFFF = not available\";\n", id);
    }
    printf("BA_DEF_ BO_ \"VFrameFormat\" ENUM \"StandardCAN\",\"ExtendedCAN\",\"reserved\","
           "\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\","
           "\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\","
           "\"StandardCAN_FD\",\"ExtendedCAN_FD\";\n");
    printf("BA_DEF_ \"BusType\" STRING ;\n");
    printf("BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\n");
    printf("BA_DEF_ BO_ \"GenMsgSendType\" ENUM \"Cyclic\",\"Event\";\n");
    printf("BA_DEF_DEF_ \"VFrameFormat\" \"StandardCAN\";\n");
    printf("BA_DEF_DEF_ \"BusType\" \"CAN FD\";\n");
    printf("BA_DEF_DEF_ \"GenMsgCycleTime\" 0;\n");
    printf("BA_DEF_DEF_ \"GenMsgSendType\" \"Cyclic\";\n");
    printf("BA_ \"BusType\" \"CAN FD\";\n");
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        printf("BA_ \"VFrameFormat\" BO_ %u 14;\n", (unsigned)vpms_can_pdu_info(k)->id);
    }
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        const unsigned id = (unsigned)vpms_can_pdu_info(k)->id;
        const unsigned ms = cycle_ms(k);
        for (int classic = 0; classic < 2; ++classic) {
            const unsigned cid = id + (classic ? (unsigned)VPMS_CAN_CLASSIC_ID_OFFSET : 0u);
            if (ms > 0u) {
                printf("BA_ \"GenMsgCycleTime\" BO_ %u %u;\n", cid, ms);
            } else {
                printf("BA_ \"GenMsgSendType\" BO_ %u 1;\n", cid);
            }
        }
    }
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        if (is_sensor(k)) {
            printf("VAL_ %u status %s ;\n", (unsigned)vpms_can_pdu_info(k)->id, STATUS_VALUES);
        } else if (is_output(k)) {
            printf("VAL_ %u status 1 \"FAULT\" 0 \"OK\" ;\n", (unsigned)vpms_can_pdu_info(k)->id);
        }
    }
    {
        const unsigned id = (unsigned)vpms_can_pdu_info(VPMS_CAN_PDU_OUT_INTEG)->id;
        printf("VAL_ %u valid 1 \"VALID\" 0 \"INVALID\" ;\n", id);
        printf("VAL_ %u ds_age 4294967295 \"NOT_AVAILABLE\" ;\n", id);
    }
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        const vpms_can_pdu_info_t *in = vpms_can_pdu_info(k);
        for (unsigned i = 0; i < in->n_f64; ++i) {
            printf("SIG_VALTYPE_ %u %s : 2;\n", (unsigned)in->id, in->sig[i]);
        }
    }
    return 0;
}
