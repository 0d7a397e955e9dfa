/* Linux SocketCAN bus (can_socket.h). */
#define _DEFAULT_SOURCE 1
#include "socketcan/can_socket.h"

#include <errno.h>
#include <stdio.h>
#include <net/if.h>
#include <poll.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

static int64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int64_t wall_cb(void *ctx)
{
    (void)ctx;
    return mono_ns();
}

static int link_up(const char *ifname)
{
    const int fd = socket(AF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        return 0;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, IFNAMSIZ, "%s", ifname);
    const int ok = ioctl(fd, SIOCGIFFLAGS, &ifr) == 0 && (ifr.ifr_flags & IFF_UP);
    close(fd);
    return ok;
}

static int open_fd(can_socket_t *s)
{
    const int fd = socket(AF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        return -1;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, s->ifname, IFNAMSIZ - 1);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) != 0) {
        goto fail;
    }
    const int one = 1;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &one, sizeof one) != 0) {
        goto fail;
    }
    struct can_filter flt[2 * VPMS_CAN_N_PDU];
    for (unsigned i = 0; i < s->n_filter; ++i) {
        flt[i].can_id = s->filter_id[i];
        flt[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, flt, (socklen_t)(sizeof flt[0] * s->n_filter)) != 0) {
        goto fail;
    }
    const can_err_mask_t em = CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_RESTARTED;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em) != 0) {
        goto fail;
    }
    (void)setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
    (void)setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one);
    const int rcvbuf = 1 << 20;
    (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
        goto fail;
    }
    s->fd = fd;
    s->drops_seen = 0;
    return 0;
fail:
    {
        const int e = errno;
        close(fd);
        errno = e;
    }
    return -1;
}

static void go_down(can_socket_t *s)
{
    if (s->fd >= 0) {
        close(s->fd);
        s->fd = -1;
        ++s->link_down;
        ++s->bus_off;     /* the node is off the bus, as in bus-off */
    }
    s->next_try_ns = mono_ns() + 50000000;
}

static void error_frame(can_socket_t *s, const struct canfd_frame *cf)
{
    if (cf->can_id & CAN_ERR_BUSOFF) {
        ++s->bus_off;
    }
    if (cf->can_id & CAN_ERR_CRTL) {
        if (cf->data[1] & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
            ++s->err_passive;
        }
        if (cf->data[1] & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) {
            ++s->overflow;
        }
    }
}

static int recv_cb(void *ctx, vpms_can_frame_t *f, int64_t *rx_ns, int timeout_ms)
{
    can_socket_t *s = ctx;
    const int64_t end = mono_ns() + (int64_t)timeout_ms * 1000000;
    for (;;) {
        if (s->fd < 0) {
            const int64_t now = mono_ns();
            if (now >= s->next_try_ns) {
                if (link_up(s->ifname) && open_fd(s) == 0) {
                    ++s->reconnect;
                    return CAN_BUS_RESYNC;
                }
                s->next_try_ns = now + 50000000;
            }
            if (now >= end) {
                return CAN_BUS_TIMEOUT;
            }
            int64_t ms = (s->next_try_ns < end ? s->next_try_ns : end) - now;
            struct timespec ts = { (time_t)(ms / 1000000000), (long)(ms % 1000000000) };
            nanosleep(&ts, NULL);
            continue;
        }
        struct pollfd pfd = { s->fd, POLLIN, 0 };
        const int64_t left = end - mono_ns();
        const int pr = poll(&pfd, 1, left > 0 ? (int)((left + 999999) / 1000000) : 0);
        if (pr < 0 && errno != EINTR) {
            return CAN_BUS_ERROR;
        }
        if (pr <= 0) {
            if (mono_ns() >= end) {
                return CAN_BUS_TIMEOUT;
            }
            continue;
        }
        struct canfd_frame cf;
        char ctrl[CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t)) + 64];
        struct iovec iov = { &cf, sizeof cf };
        struct msghdr msg;
        memset(&msg, 0, sizeof msg);
        msg.msg_iov = &iov;
        msg.msg_iovlen = 1;
        msg.msg_control = ctrl;
        msg.msg_controllen = sizeof ctrl;
        const ssize_t n = recvmsg(s->fd, &msg, MSG_DONTWAIT);
        if (n < 0) {
            if (errno == EAGAIN || errno == EINTR) {
                continue;
            }
            if (errno == ENETDOWN || errno == ENODEV || errno == ENXIO) {
                go_down(s);
                continue;
            }
            return CAN_BUS_ERROR;
        }
        if (pfd.revents & POLLERR) {
            /* socket error reported along with data: read it and keep going */
        }
        *rx_ns = 0;
        for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c != NULL; c = CMSG_NXTHDR(&msg, c)) {
            if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMPNS) {
                struct timespec ts;
                memcpy(&ts, CMSG_DATA(c), sizeof ts);
                *rx_ns = (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
            } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
                uint32_t drops;
                memcpy(&drops, CMSG_DATA(c), sizeof drops);
                if (drops > s->drops_seen) {
                    s->overflow += drops - s->drops_seen;
                }
                s->drops_seen = drops;
            }
        }
        if (n != CAN_MTU && n != CANFD_MTU) {
            continue;
        }
        if (cf.can_id & CAN_ERR_FLAG) {
            error_frame(s, &cf);
            continue;
        }
        if (cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) {
            continue;
        }
        f->id = cf.can_id & CAN_SFF_MASK;
        f->fd = (n == CANFD_MTU) ? 1u : 0u;
        f->len = cf.len > VPMS_CAN_FD_MAX_LEN ? (uint8_t)VPMS_CAN_FD_MAX_LEN : cf.len;
        memcpy(f->data, cf.data, f->len);
        return CAN_BUS_FRAME;
    }
}

int can_socket_send(can_socket_t *s, const vpms_can_frame_t *f)
{
    if (s->fd < 0) {
        const int64_t now = mono_ns();
        if (now < s->next_try_ns) {
            return -1;   /* down: retry the link every 50 ms, not on every frame */
        }
        if (!link_up(s->ifname) || open_fd(s) != 0) {
            s->next_try_ns = now + 50000000;
            return -1;
        }
        ++s->reconnect;
    }
    struct canfd_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id & CAN_SFF_MASK;
    cf.len = f->len;
    memcpy(cf.data, f->data, f->len);
    const size_t mtu = f->fd ? CANFD_MTU : CAN_MTU;
    for (int tries = 0; tries <= s->send_block_ms; ++tries) {
        if (write(s->fd, &cf, mtu) == (ssize_t)mtu) {
            return 0;
        }
        if (errno == ENETDOWN || errno == ENODEV || errno == ENXIO) {
            go_down(s);
            return -1;
        }
        if (errno != ENOBUFS && errno != EAGAIN && errno != EINTR) {
            return -1;
        }
        ++s->send_retry;
        struct timespec ts = { 0, 1000000 };
        nanosleep(&ts, NULL);
    }
    return -1;
}

int can_socket_send_error(can_socket_t *s, uint32_t err_class, const uint8_t data[8])
{
    if (s->fd < 0) {
        return -1;
    }
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = CAN_ERR_FLAG | (err_class & CAN_ERR_MASK);
    cf.len = CAN_ERR_DLC;
    memcpy(cf.data, data, 8);
    return write(s->fd, &cf, CAN_MTU) == (ssize_t)CAN_MTU ? 0 : -1;
}

static int send_cb(void *ctx, const vpms_can_frame_t *f)
{
    return can_socket_send(ctx, f);
}

static void counters_cb(void *ctx, uint32_t ph[VPMS_CAN_N_PH])
{
    const can_socket_t *s = ctx;
    ph[VPMS_CAN_PH_BUS_OFF] += s->bus_off;
    ph[VPMS_CAN_PH_ERR_PASSIVE] += s->err_passive;
    ph[VPMS_CAN_PH_OVERFLOW] += s->overflow;
    ph[VPMS_CAN_PH_RECONNECT] += s->reconnect;
}

int can_socket_open(can_socket_t *s, const char *ifname, const unsigned *pdus, unsigned n_pdus,
                    can_bus_t *bus)
{
    if (s == NULL || ifname == NULL || bus == NULL || (pdus == NULL && n_pdus > 0) ||
        n_pdus > VPMS_CAN_N_PDU || strlen(ifname) >= IFNAMSIZ) {
        errno = EINVAL;
        return -1;
    }
    memset(s, 0, sizeof *s);
    s->fd = -1;
    s->send_block_ms = 200;
    strncpy(s->ifname, ifname, sizeof s->ifname - 1);
    for (unsigned i = 0; i < n_pdus; ++i) {
        const vpms_can_pdu_info_t *in = vpms_can_pdu_info(pdus[i]);
        if (in == NULL) {
            errno = EINVAL;
            return -1;
        }
        s->filter_id[s->n_filter++] = in->id;
        s->filter_id[s->n_filter++] = in->id + VPMS_CAN_CLASSIC_ID_OFFSET;
    }
    if (open_fd(s) != 0) {
        return -1;
    }
    /* the interface must carry CAN FD (MTU 72) */
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, s->ifname, IFNAMSIZ - 1);
    if (ioctl(s->fd, SIOCGIFMTU, &ifr) == 0 && ifr.ifr_mtu != (int)CANFD_MTU) {
        close(s->fd);
        s->fd = -1;
        errno = EPROTONOSUPPORT;
        return -1;
    }
    bus->ctx = s;
    bus->recv = recv_cb;
    bus->send = send_cb;
    bus->counters = counters_cb;
    bus->wall_ns = wall_cb;
    return 0;
}

void can_socket_close(can_socket_t *s)
{
    if (s != NULL && s->fd >= 0) {
        close(s->fd);
        s->fd = -1;
    }
}
