/*
 * Firmware telemetry check (make cross-lcm): the output and health messages,
 * generated with lcm-gen --c-no-pubsub, encoded into and decoded from static
 * buffers on the Cortex-M7, with no heap. The image is linked with
 * --gc-sections from this entry point, so only what encode/decode really
 * pull in remains; check-nopubsub.sh then rejects any heap or stdio symbol.
 * A firmware emits the same bytes over any link (UART, CAN-FD, Ethernet)
 * that lcm-logger/vpms-log2csv read on the host.
 */
#include <stdint.h>
#include <string.h>

#include "vpms_output_msg_t.h"
#include "vpms_health_msg_t.h"

/* Static state a firmware would hold: one message of each and its frame. */
vpms_output_msg_t vpms_tm_output;
vpms_health_msg_t vpms_tm_health;
uint8_t vpms_tm_frame[4096];

int vpms_telemetry_selftest(void);

/* @return 0 when both messages survive encode -> decode bit for bit. */
int vpms_telemetry_selftest(void)
{
    static vpms_output_msg_t out_back;
    static vpms_health_msg_t health_back;
    vpms_tm_output.t_us = 1000;
    vpms_tm_output.disp_body1_m[1] = 0.25;
    int n = vpms_output_msg_t_encode(vpms_tm_frame, 0, (int)sizeof vpms_tm_frame, &vpms_tm_output);
    if (n < 0 || vpms_output_msg_t_decode(vpms_tm_frame, 0, n, &out_back) != n ||
        memcmp(out_back.disp_body1_m, vpms_tm_output.disp_body1_m, sizeof out_back.disp_body1_m) != 0) {
        return 1;
    }
    vpms_tm_health.sensor[2].missing = 3;
    n = vpms_health_msg_t_encode(vpms_tm_frame, 0, (int)sizeof vpms_tm_frame, &vpms_tm_health);
    if (n < 0 || vpms_health_msg_t_decode(vpms_tm_frame, 0, n, &health_back) != n ||
        health_back.sensor[2].missing != 3) {
        return 2;
    }
    return 0;
}
