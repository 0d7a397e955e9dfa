/**
 * @file can_socket.h
 * @brief Linux SocketCAN bus for can_runner_t (issue 7): a CAN_RAW socket with
 *        CAN FD frames, kernel id filters for our PDUs only, non-blocking
 *        reads with poll, kernel receive time stamps (SO_TIMESTAMPNS), the
 *        socket drop counter (SO_RXQ_OVFL), error frames (CAN_RAW_ERR_FILTER:
 *        bus-off, error-passive, controller overflow) counted, and reconnect
 *        after the interface goes down and up. Host only.
 */
#ifndef VPMS_PORT_CAN_SOCKET_H
#define VPMS_PORT_CAN_SOCKET_H

#include <stdint.h>

#include "socketcan/can_runner.h"

#define IFNAMSIZ_VPMS 16 /* = IFNAMSIZ, without <net/if.h> here */

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    char ifname[IFNAMSIZ_VPMS];
    int fd;                      /**< -1 while the link is down */
    unsigned n_filter;
    uint32_t filter_id[2 * VPMS_CAN_N_PDU];
    uint32_t drops_seen;         /**< last SO_RXQ_OVFL value */
    int64_t next_try_ns;         /**< down: next reopen attempt */
    uint32_t bus_off, err_passive, overflow, reconnect, link_down, send_retry;
    int send_block_ms;           /**< ENOBUFS: retry this long (ms) before dropping */
} can_socket_t;

/**
 * Open a raw CAN FD socket on ifname receiving only the listed PDUs (both the
 * FD and the classic id of each) and the error frames; fill bus.
 * @return 0, or -1 with errno (no AF_CAN, no such interface, no CAN FD MTU).
 */
int can_socket_open(can_socket_t *s, const char *ifname, const unsigned *pdus, unsigned n_pdus,
                    can_bus_t *bus);

void can_socket_close(can_socket_t *s);

/** Send one frame on s (what bus->send does). 0 ok, -1 dropped. */
int can_socket_send(can_socket_t *s, const vpms_can_frame_t *f);

/** Send a raw error frame (fault injection on a virtual bus): class = CAN_ERR_* bits,
 *  data[0..7] as in linux/can/error.h. 0 ok, -1 failed. */
int can_socket_send_error(can_socket_t *s, uint32_t err_class, const uint8_t data[8]);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_PORT_CAN_SOCKET_H */
