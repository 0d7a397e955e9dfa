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

static const char *const PROG = "vpms-can-dbc";
static const char *const SYN = "> vpms.dbc";
static const char *const PURPOSE =
    "Print the DBC description of the vpms CAN protocol, generated from the codec's table\n"
    "(port/socketcan/vpms.dbc is this output; make can-dbc-check compares them).";
static const cli_opt_t OPTS[] = {{NULL, NULL, NULL, NULL}};

static void sig_scaled(const char *name, const char *mux, unsigned start, unsigned len,
                       int is_signed, const char *scale, const char *unit)
{
    printf(" SG_ %s%s%s : %u|%u@1%c (%s,0) [0|0] \"%s\" VPMS_RX\n", name, mux[0] ? " " : "",
           mux, start, len, is_signed ? '-' : '+', scale, unit);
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
           "\tSIG_VALTYPE_\n\nBS_:\n\nBU_: VPMS_TX VPMS_RX\n\n");
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        const vpms_can_pdu_info_t *in = vpms_can_pdu_info(k);
        /* CAN FD: one frame per PDU */
        printf("BO_ %u %s: %u VPMS_TX\n", (unsigned)in->id, in->name, (unsigned)in->fd_len);
        sig("crc16", "", 0, 16, 0, "");
        sig("counter", "", 16, 8, 0, "");
        sig("status", "", 24, 8, 0, "");
        sig_scaled("t", "", 32, 64, 1, "1E-006", "s"); /* raw: integer us */
        unsigned bit = 96;
        for (unsigned i = 0; i < in->n_f64; ++i, bit += 64) {
            sig(in->sig[i], "", bit, 64, 1, in->unit[i]);
        }
        for (unsigned i = 0; i < in->n_u32; ++i, bit += 32) {
            sig(in->sig[in->n_f64 + i], "", bit, 32, 0, in->unit[in->n_f64 + i]);
        }
        printf("\n");
        /* classic CAN: the body in 6-byte chunks, multiplexed by the part index */
        printf("BO_ %u %s_C: 8 VPMS_TX\n", (unsigned)(in->id + VPMS_CAN_CLASSIC_ID_OFFSET),
               in->name);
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
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        const vpms_can_pdu_info_t *in = vpms_can_pdu_info(k);
        printf("CM_ BO_ %u \"%s, CAN FD, %u bytes, %u doubles, %u uint32\";\n", (unsigned)in->id,
               in->name, (unsigned)in->fd_len, (unsigned)in->n_f64, (unsigned)in->n_u32);
        printf("CM_ BO_ %u \"%s, classic CAN variant, %u parts\";\n",
               (unsigned)(in->id + VPMS_CAN_CLASSIC_ID_OFFSET), in->name, (unsigned)in->parts);
    }
    printf("BA_DEF_ BO_ \"VFrameFormat\" ENUM \"StandardCAN\",\"ExtendedCAN\",\"reserved\","
           "\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\","
           "\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\","
           "\"StandardCAN_FD\",\"ExtendedCAN_FD\";\n");
    printf("BA_DEF_ \"BusType\" STRING ;\n");
    printf("BA_DEF_DEF_ \"VFrameFormat\" \"StandardCAN\";\n");
    printf("BA_DEF_DEF_ \"BusType\" \"CAN FD\";\n");
    printf("BA_ \"BusType\" \"CAN FD\";\n");
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        printf("BA_ \"VFrameFormat\" BO_ %u 14;\n", (unsigned)vpms_can_pdu_info(k)->id);
    }
    for (unsigned k = 0; k < VPMS_CAN_N_PDU; ++k) {
        const vpms_can_pdu_info_t *in = vpms_can_pdu_info(k);
        for (unsigned i = 0; i < in->n_f64; ++i) {
            printf("SIG_VALTYPE_ %u %s : 2;\n", (unsigned)in->id, in->sig[i]);
        }
    }
    return 0;
}
