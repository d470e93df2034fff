/* can_port.c - node_transport_t over SocketCAN, raw CAN FD or classic CAN (see can_port.h). */
#ifndef _DEFAULT_SOURCE
#define _DEFAULT_SOURCE 1 /* struct ifreq, SIOCGIFMTU */
#endif
#include "can_port.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#define BACKOFF_FIRST_US 50
#define BACKOFF_MAX_US 5000
#define DEFAULT_ENOBUFS_BUDGET_US 1000000

static volatile sig_atomic_t g_interrupted;

static void on_signal(int sig)
{
    (void)sig;
    g_interrupted = 1;
}

void can_port_handle_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal; /* no SA_RESTART: poll returns EINTR */
    sigemptyset(&sa.sa_mask);
    (void)sigaction(SIGINT, &sa, NULL);
    (void)sigaction(SIGTERM, &sa, NULL);
    (void)sigaction(SIGHUP, &sa, NULL); /* a closed terminal: as SIGINT (safe command, exit 5) */
}

bool can_port_interrupted(void)
{
    return g_interrupted != 0;
}

int64_t can_port_now_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + (int64_t)(ts.tv_nsec / 1000);
}

static void sleep_us(int64_t us)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(us / 1000000);
    ts.tv_nsec = (long)((us % 1000000) * 1000);
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR && !g_interrupted) {
    }
}

static void perr(const can_port_t *p, const char *what)
{
    fprintf(stderr, "%s: %s on %s: %s\n", p->prog != NULL ? p->prog : "can_port", what,
            p->ifname, strerror(errno));
}

/* One candump -L line: "(sec.usec) IFNAME ID##F<hex>" (FD) or "ID#<hex>" (classic). */
static void log_frame(can_port_t *p, uint32_t id, const uint8_t *data, size_t len, bool fd,
                      uint8_t flags)
{
    if (p->log == NULL) {
        return;
    }
    struct timespec ts;
    (void)clock_gettime(CLOCK_REALTIME, &ts);
    char line[64 + 2u * CANFD_MAX_DLEN];
    int n;
    if ((id & CAN_ERR_FLAG) != 0u) {
        n = snprintf(line, 64, "(%lld.%06ld) %s %08" PRIX32 "#", (long long)ts.tv_sec,
                     ts.tv_nsec / 1000L, p->ifname, id & (CAN_ERR_MASK | CAN_ERR_FLAG));
    } else if ((id & CAN_EFF_FLAG) != 0u) {
        n = snprintf(line, 64, "(%lld.%06ld) %s %08" PRIX32 "#%s", (long long)ts.tv_sec,
                     ts.tv_nsec / 1000L, p->ifname, id & CAN_EFF_MASK, fd ? "#" : "");
    } else {
        n = snprintf(line, 64, "(%lld.%06ld) %s %03" PRIX32 "#%s", (long long)ts.tv_sec,
                     ts.tv_nsec / 1000L, p->ifname, id & CAN_SFF_MASK, fd ? "#" : "");
    }
    if (n < 0 || n >= 64) {
        p->stats.log_errors += 1u;
        return;
    }
    static const char hex[] = "0123456789ABCDEF";
    size_t pos = (size_t)n;
    if (fd && (id & CAN_ERR_FLAG) == 0u) {
        line[pos++] = hex[flags & 0x0Fu];
    }
    for (size_t i = 0u; i < len && i < CANFD_MAX_DLEN; ++i) {
        line[pos++] = hex[data[i] >> 4];
        line[pos++] = hex[data[i] & 0x0Fu];
    }
    line[pos++] = '\n';
    if (fwrite(line, 1u, pos, p->log) != pos) {
        p->stats.log_errors += 1u;
    }
}

int can_port_open(can_port_t *p, const char *prog, const char *ifname, can_role_t role,
                  const char *log_path)
{
    return can_port_open_profile(p, prog, ifname, role, log_path, CAN_PROFILE_FD);
}

int can_port_open_profile(can_port_t *p, const char *prog, const char *ifname, can_role_t role,
                          const char *log_path, can_profile_t profile)
{
    if (p == NULL) {
        return -1;
    }
    memset(&p->stats, 0, sizeof p->stats);
    p->profile = profile;
    can_seg_tx_init(&p->seg_tx);
    can_seg_rx_init(&p->seg_rx);
    p->fd = -1;
    p->log = NULL;
    p->role = role;
    p->prog = prog;
    p->kernel_drops = 0u;
    p->enobufs_budget_us = DEFAULT_ENOBUFS_BUDGET_US;
    p->ifname[0] = '\0';
    if (ifname == NULL || ifname[0] == '\0' || strlen(ifname) >= CAN_PORT_IFNAME_MAX) {
        fprintf(stderr, "%s: invalid CAN interface name\n", prog != NULL ? prog : "can_port");
        return -1;
    }
    memcpy(p->ifname, ifname, strlen(ifname) + 1u);

    const int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        perr(p, "socket(PF_CAN) (does this kernel have CAN? modprobe can_raw)");
        return -1;
    }
    p->fd = fd;
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, p->ifname, strlen(p->ifname) + 1u);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
        perr(p, "no such interface");
        (void)can_port_close(p);
        return -1;
    }
    const int ifindex = ifr.ifr_ifindex;
    if (ioctl(fd, SIOCGIFMTU, &ifr) < 0) {
        perr(p, "SIOCGIFMTU");
        (void)can_port_close(p);
        return -1;
    }
    const bool classic = profile == CAN_PROFILE_CLASSIC;
    if (classic ? (ifr.ifr_mtu != (int)CAN_MTU && ifr.ifr_mtu != (int)CANFD_MTU)
                : ifr.ifr_mtu != (int)CANFD_MTU) {
        if (classic) {
            fprintf(stderr, "%s: %s is not a CAN interface (mtu %d, need %d or %d)\n",
                    prog != NULL ? prog : "can_port", p->ifname, ifr.ifr_mtu, (int)CAN_MTU,
                    (int)CANFD_MTU);
        } else {
            fprintf(stderr, "%s: %s is not a CAN FD interface (mtu %d, need %d: ip link set %s mtu 72)\n",
                    prog != NULL ? prog : "can_port", p->ifname, ifr.ifr_mtu, (int)CANFD_MTU, p->ifname);
        }
        (void)can_port_close(p);
        return -1;
    }
    const int on = 1;
    /* classic: no CAN_RAW_FD_FRAMES, so FD frames never reach this socket (as on a classic bus) */
    if (!classic && setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) {
        perr(p, "CAN_RAW_FD_FRAMES");
        (void)can_port_close(p);
        return -1;
    }
    /* the navctl block of standard data frames; the role's inputs are picked in software */
    struct can_filter flt;
    flt.can_id = CAN_ID_BLOCK_BASE;
    flt.can_mask = CAN_ID_BLOCK_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, &flt, sizeof flt) < 0) {
        perr(p, "CAN_RAW_FILTER");
        (void)can_port_close(p);
        return -1;
    }
    const can_err_mask_t err_mask = CAN_ERR_MASK;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
        perr(p, "CAN_RAW_ERR_FILTER");
        (void)can_port_close(p);
        return -1;
    }
    (void)setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on); /* counting only: optional */
    const int fl = fcntl(fd, F_GETFL, 0);
    if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0) {
        perr(p, "O_NONBLOCK");
        (void)can_port_close(p);
        return -1;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        perr(p, "bind");
        (void)can_port_close(p);
        return -1;
    }
    if (log_path != NULL) {
        p->log = fopen(log_path, "w");
        if (p->log == NULL) {
            fprintf(stderr, "%s: cannot create the CAN log %s: %s\n",
                    prog != NULL ? prog : "can_port", log_path, strerror(errno));
            (void)can_port_close(p);
            return -1;
        }
        (void)setvbuf(p->log, p->log_buf, _IOFBF, sizeof p->log_buf);
    }
    return 0;
}

/* One frame on the wire: CAN FD (BRS) of len <= 64, or classic of len <= 8 (mtu CAN_MTU). */
static int send_wire(can_port_t *p, uint32_t id, const uint8_t *data, size_t len, bool fd)
{
    struct canfd_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = id & CAN_SFF_MASK;
    f.len = (uint8_t)len;
    f.flags = fd ? CANFD_BRS : 0u;
    if (len > 0u) {
        memcpy(f.data, data, len);
    }
    const size_t mtu = fd ? sizeof f : (size_t)CAN_MTU; /* struct can_frame is the head of it */
    int64_t waited = 0;
    int64_t backoff = BACKOFF_FIRST_US;
    for (;;) {
        const ssize_t w = write(p->fd, &f, mtu);
        if (w == (ssize_t)mtu) {
            break;
        }
        if (w < 0 && (errno == ENOBUFS || errno == EAGAIN)) {
            p->stats.enobufs += 1u;
            if (waited >= p->enobufs_budget_us || g_interrupted) {
                fprintf(stderr, "%s: the transmit queue of %s stayed full for %" PRId64
                        " ms (ENOBUFS); giving up\n", p->prog != NULL ? p->prog : "can_port",
                        p->ifname, waited / 1000);
                return -1;
            }
            sleep_us(backoff);
            waited += backoff;
            backoff = backoff * 2 > BACKOFF_MAX_US ? BACKOFF_MAX_US : backoff * 2;
            continue;
        }
        if (w < 0 && errno == EINTR && !g_interrupted) {
            continue;
        }
        if (w >= 0) {
            errno = EIO; /* short write */
        }
        perr(p, "write");
        return -1;
    }
    p->stats.tx_frames += 1u;
    log_frame(p, f.can_id, f.data, len, fd, f.flags);
    return 0;
}

int can_port_send_frame(can_port_t *p, uint32_t id, const uint8_t *data, size_t len)
{
    if (p == NULL || p->fd < 0 || (data == NULL && len > 0u) || len > CANFD_MAX_DLEN) {
        return -1;
    }
    if (p->profile != CAN_PROFILE_CLASSIC) {
        return send_wire(p, id, data, len, true);
    }
    const uint8_t tag = can_seg_tx_next(&p->seg_tx);
    const uint32_t n = can_seg_parts(len);
    for (uint32_t i = 0u; i < n; ++i) {
        uint8_t part[CAN_SEG_FRAME];
        uint8_t dlc = 0u;
        if (can_seg_part(data, len, tag, i, part, &dlc) != 0 ||
            send_wire(p, id, part, dlc, false) != 0) {
            return -1;
        }
    }
    return 0;
}

static void take_drops(can_port_t *p, struct msghdr *mh)
{
    for (struct cmsghdr *c = CMSG_FIRSTHDR(mh); c != NULL; c = CMSG_NXTHDR(mh, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
            uint32_t drops;
            memcpy(&drops, CMSG_DATA(c), sizeof drops);
            p->stats.rx_dropped += drops - p->kernel_drops; /* the kernel's count is cumulative */
            p->kernel_drops = drops;
        }
    }
}

/* One frame from the wire (see can_port_recv_frame). */
static int recv_wire(can_port_t *p, int64_t deadline_us, uint32_t *id, uint8_t *data,
                     size_t *len)
{
    for (;;) {
        if (g_interrupted) {
            return -1;
        }
        struct canfd_frame f;
        union {
            char buf[CMSG_SPACE(sizeof(uint32_t))];
            struct cmsghdr align;
        } ctl;
        struct iovec iov;
        iov.iov_base = &f;
        iov.iov_len = sizeof f;
        struct msghdr mh;
        memset(&mh, 0, sizeof mh);
        mh.msg_iov = &iov;
        mh.msg_iovlen = 1;
        mh.msg_control = ctl.buf;
        mh.msg_controllen = sizeof ctl.buf;
        const ssize_t r = recvmsg(p->fd, &mh, 0);
        if (r >= 0) {
            take_drops(p, &mh);
            if (r != (ssize_t)CAN_MTU && r != (ssize_t)CANFD_MTU) {
                p->stats.rx_frames += 1u;
                p->stats.malformed += 1u; /* cannot happen with a raw socket; counted anyway */
                continue;
            }
            const bool fd = (r == (ssize_t)CANFD_MTU);
            size_t n = f.len;
            if (n > (fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN)) {
                n = fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN;
            }
            p->stats.rx_frames += 1u;
            log_frame(p, f.can_id, f.data, n, fd, fd ? f.flags : 0u);
            *id = f.can_id;
            memcpy(data, f.data, n);
            *len = n;
            return 1;
        }
        if (errno == EINTR) {
            continue;
        }
        if (errno != EAGAIN && errno != EWOULDBLOCK) {
            perr(p, "read");
            return -1;
        }
        const int64_t now = can_port_now_us();
        if (now >= deadline_us) {
            return 0;
        }
        const int64_t rem = deadline_us - now;
        const int64_t ms64 = (rem + 999) / 1000; /* round up: never wake before the deadline */
        struct pollfd pfd;
        pfd.fd = p->fd;
        pfd.events = POLLIN;
        pfd.revents = 0;
        const int pr = poll(&pfd, 1, ms64 > 60000 ? 60000 : (int)ms64);
        if (pr < 0 && errno != EINTR) {
            perr(p, "poll");
            return -1;
        }
        if (pr > 0 && (pfd.revents & (POLLERR | POLLNVAL)) != 0 && (pfd.revents & POLLIN) == 0) {
            errno = EIO;
            perr(p, "poll reported an error");
            return -1;
        }
    }
}

int can_port_recv_frame(can_port_t *p, int64_t deadline_us, uint32_t *id, uint8_t *data,
                        size_t *len)
{
    if (p == NULL || p->fd < 0 || id == NULL || data == NULL || len == NULL) {
        return -1;
    }
    if (p->profile != CAN_PROFILE_CLASSIC) {
        return recv_wire(p, deadline_us, id, data, len);
    }
    for (;;) {
        const int r = recv_wire(p, deadline_us, id, data, len);
        if (r <= 0 || (*id & (CAN_ERR_FLAG | CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0u) {
            return r; /* error and non-navctl frames as they are: the callers count them */
        }
        can_seg_msg_t m;
        const can_seg_status_t s = can_seg_rx_feed(&p->seg_rx, *id & CAN_SFF_MASK, data, *len, &m);
        if (s == CAN_SEG_DONE) {
            memcpy(data, m.data, m.len);
            *len = m.len;
            return 1;
        }
        if (s < 0) {
            *len = 0u; /* the message is lost: handed up as an empty frame (malformed) */
            return 1;
        }
    }
}

int can_port_send_msg(can_port_t *p, const node_msg_t *m)
{
    if (p == NULL || m == NULL) {
        return -1;
    }
    uint8_t buf[CAN_FRAME_PAYLOAD];
    uint32_t id = 0u;
    const can_frames_status_t s = can_frames_encode(p->role, m, &id, buf);
    if (s == CAN_FRAMES_E_KIND) {
        return 0; /* nothing of this kind goes on the wire from this role */
    }
    if (s != CAN_FRAMES_OK) {
        fprintf(stderr, "%s: encoding a frame failed: %s\n", p->prog != NULL ? p->prog : "can_port",
                can_frames_status_str(s));
        return -1;
    }
    return can_port_send_frame(p, id, buf, sizeof buf);
}

static bool is_input(can_role_t role, uint32_t id)
{
    if (role == CAN_ROLE_NODE) {
        return id == CAN_ID_TRACK_STATE || id == CAN_ID_TRACK_STATE_M || id == CAN_ID_RUN_PLANT;
    }
    return id == CAN_ID_TRACK_CMD || id == CAN_ID_TRACK_CMD_M || id == CAN_ID_RUN_NODE ||
           id == CAN_ID_NODE_STATUS;
}

int can_port_wait_msg(can_port_t *p, int64_t deadline_us, node_msg_t *in)
{
    if (in == NULL) {
        return -1;
    }
    in->kind = NODE_MSG_NONE;
    for (;;) {
        uint32_t id = 0u;
        uint8_t data[CANFD_MAX_DLEN];
        size_t len = 0u;
        const int r = can_port_recv_frame(p, deadline_us, &id, data, &len);
        if (r <= 0) {
            in->kind = NODE_MSG_NONE;
            return r;
        }
        if ((id & CAN_ERR_FLAG) != 0u) {
            p->stats.error_frames += 1u;
            continue;
        }
        if ((id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0u || !is_input(p->role, id & CAN_SFF_MASK)) {
            p->stats.unknown_id += 1u;
            continue;
        }
        const can_frames_status_t s = can_frames_decode(id & CAN_SFF_MASK, data, len, in);
        if (s == CAN_FRAMES_E_CRC) {
            p->stats.crc_errors += 1u;
        } else if (s != CAN_FRAMES_OK) {
            p->stats.malformed += 1u;
            in->kind = NODE_MSG_MALFORMED;
        }
        p->stats.rx_inputs += 1u;
        return 1;
    }
}

static int tp_send(void *ctx, const node_msg_t *m)
{
    return can_port_send_msg((can_port_t *)ctx, m);
}

static int tp_wait(void *ctx, int64_t deadline_us, node_msg_t *in)
{
    return can_port_wait_msg((can_port_t *)ctx, deadline_us, in);
}

static int64_t tp_now(void *ctx)
{
    (void)ctx;
    return can_port_now_us();
}

void can_port_transport(can_port_t *p, node_transport_t *tp)
{
    if (tp == NULL) {
        return;
    }
    tp->ctx = p;
    tp->send = tp_send;
    tp->wait = tp_wait;
    tp->now_us = tp_now;
}

int can_port_close(can_port_t *p)
{
    if (p == NULL) {
        return 0;
    }
    int rc = p->stats.log_errors == 0u ? 0 : -1;
    if (p->fd >= 0) {
        (void)close(p->fd);
        p->fd = -1;
    }
    if (p->log != NULL) {
        if (fclose(p->log) != 0) {
            rc = -1;
        }
        p->log = NULL;
    }
    return rc;
}

int can_port_pump_now(void *ctx)
{
    const can_port_t *p = ctx;
    return (p == NULL || p->fd < 0) ? -1 : 0;
}
