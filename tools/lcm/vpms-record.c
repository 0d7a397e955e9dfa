/*
 * vpms-record: record an LCM bus into a log file without loss under bursts.
 *
 *   vpms-record OUT.lcmlog [--lcm-url URL] [--channels REGEX] [--queue N]
 *               [--idle-s S] [--start-timeout-s S] [--duration S] [--quiet]
 *
 * Why not lcm-logger: LCM queues every subscription's messages between its
 * receive thread and the handler, 30 messages by default, and drops the
 * newest when that queue is full; lcm-logger (1.3.1) keeps the default, so a
 * moment of disk or scheduling latency at a few thousand messages per second
 * loses messages even with a large socket buffer. vpms-record subscribes with
 * a queue of N messages (default 1 000 000: ~0.5 GB at most for the vpms
 * types), so bursts wait instead of being dropped, and writes the standard
 * LCM log format (lcm-logplayer, lcm.EventLog, vpms-bench --replay read it).
 * Stops after --idle-s without any message (once the first has arrived), at
 * --duration, or on SIGINT/SIGTERM. Exit 1 if nothing was recorded or a
 * write failed.
 */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "sim/cli.h"

static const char *const PROG = "vpms-record";
static const char *const SYN = "OUT.lcmlog [options]";
static const char *const PURPOSE =
    "Record an LCM bus into a log file with a deep subscription queue (no drops under\n"
    "bursts, unlike lcm-logger's 30-message default).";
static const cli_opt_t OPTS[] = {
    {"--lcm-url", "URL", "LCM URL; default $LCM_DEFAULT_URL or udpm://239.255.76.67:7667?ttl=0", "the bus"},
    {"--channels", "REGEX", "POSIX regex; default .*", "channels to record"},
    {"--queue", "N", "messages, 100..100000000; default 1000000", "subscription queue depth"},
    {"--idle-s", "S", "s, > 0; default 2", "stop after this long without a message"},
    {"--start-timeout-s", "S", "s, > 0; default 30", "fail if no message arrives within this"},
    {"--duration", "S", "s wall, > 0; default unlimited", "stop after this long"},
    {"--quiet", NULL, NULL, "no summary"},
    {NULL, NULL, NULL, NULL},
};

#define MAX_CH 64
static volatile sig_atomic_t g_stop = 0;
static lcm_eventlog_t *g_log;
static int g_write_error = 0;
static unsigned long long g_n = 0;
static char g_ch[MAX_CH][64];
static unsigned long long g_ch_n[MAX_CH];
static int g_nch = 0;
static double g_last_rx = 0.0;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int64_t realtime_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

static void on_msg(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)user;
    lcm_eventlog_event_t ev;
    ev.eventnum = 0;
    ev.timestamp = rbuf->recv_utime != 0 ? rbuf->recv_utime : realtime_us();
    ev.channellen = (int32_t)strlen(channel);
    ev.datalen = (int32_t)rbuf->data_size;
    ev.channel = (char *)channel;
    ev.data = rbuf->data;
    if (lcm_eventlog_write_event(g_log, &ev) != 0) {
        g_write_error = 1;
        g_stop = 1;
        return;
    }
    ++g_n;
    g_last_rx = now_s();
    int k = 0;
    while (k < g_nch && strcmp(g_ch[k], channel) != 0) {
        ++k;
    }
    if (k == g_nch && g_nch < MAX_CH) {
        snprintf(g_ch[g_nch], sizeof g_ch[0], "%s", channel);
        ++g_nch;
    }
    if (k < MAX_CH) {
        ++g_ch_n[k];
    }
}

int main(int argc, char **argv)
{
    const int pre = cli_prescan(argc, argv, PROG, SYN, PURPOSE, OPTS, 1);
    if (pre >= 0) {
        return pre;
    }
    const char *out = NULL, *url = NULL, *regex = ".*";
    double idle_s = 2.0, start_timeout_s = 30.0, duration = 0.0;
    long long queue = 1000000;
    int quiet = 0;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (a[0] != '-') {
            out = a;
            continue;
        }
        if (strcmp(a, "--quiet") == 0) {
            quiet = 1;
            continue;
        }
        const char *v = argv[++i]; /* cli_prescan: options have their values */
        double d;
        if (strcmp(a, "--lcm-url") == 0) {
            url = v;
        } else if (strcmp(a, "--channels") == 0) {
            regex = v;
        } else if (strcmp(a, "--queue") == 0 && cli_parse_long(v, 100, 100000000, &queue)) {
            /* parsed */
        } else if (strcmp(a, "--idle-s") == 0 && cli_parse_double(v, &d) && d > 0.0) {
            idle_s = d;
        } else if (strcmp(a, "--start-timeout-s") == 0 && cli_parse_double(v, &d) && d > 0.0) {
            start_timeout_s = d;
        } else if (strcmp(a, "--duration") == 0 && cli_parse_double(v, &d) && d > 0.0) {
            duration = d;
        } else {
            return cli_bad_opt(PROG, OPTS, a, v);
        }
    }
    if (out == NULL) {
        cli_print_help(stderr, PROG, SYN, PURPOSE, OPTS);
        return CLI_EXIT_USAGE;
    }
    if (url == NULL) {
        url = getenv("LCM_DEFAULT_URL");
        if (url == NULL || url[0] == '\0') {
            url = "udpm://239.255.76.67:7667?ttl=0";
        }
    }
    char udp_url[4300];
    if (strncmp(url, "udpm://", 7) == 0 && strstr(url, "recv_buf_size=") == NULL) {
        snprintf(udp_url, sizeof udp_url, "%s%crecv_buf_size=8388608", url, strchr(url, '?') ? '&' : '?');
        url = udp_url;
    }
    g_log = lcm_eventlog_create(out, "w");
    if (g_log == NULL) {
        fprintf(stderr, "%s: cannot write %s: %s\n", PROG, out, strerror(errno));
        return 1;
    }
    lcm_t *lcm = lcm_create(url);
    if (lcm == NULL) {
        fprintf(stderr, "%s: cannot open LCM %s\n", PROG, url);
        lcm_eventlog_destroy(g_log);
        return 1;
    }
    lcm_subscription_t *sub = lcm_subscribe(lcm, regex, on_msg, NULL);
    if (sub == NULL || lcm_subscription_set_queue_capacity(sub, (int)queue) != 0) {
        fprintf(stderr, "%s: cannot subscribe to '%s'\n", PROG, regex);
        lcm_destroy(lcm);
        lcm_eventlog_destroy(g_log);
        return 1;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    const double t0 = now_s();
    while (!g_stop) {
        const int r = lcm_handle_timeout(lcm, 50);
        if (r < 0) {
            fprintf(stderr, "%s: LCM error\n", PROG);
            break;
        }
        const double t = now_s();
        if (duration > 0.0 && t - t0 >= duration) {
            break;
        }
        if (g_n == 0u && t - t0 > start_timeout_s) {
            break;
        }
        if (g_n > 0u && r == 0 && t - g_last_rx > idle_s) {
            break;
        }
    }
    /* drain what is queued already */
    while (!g_write_error && lcm_handle_timeout(lcm, 0) > 0) {
    }
    lcm_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
    lcm_eventlog_destroy(g_log);
    if (!quiet) {
        fprintf(stderr, "%s: %llu messages in %s:", PROG, g_n, out);
        for (int k = 0; k < g_nch; ++k) {
            fprintf(stderr, " %s %llu", g_ch[k], g_ch_n[k]);
        }
        fprintf(stderr, "\n");
    }
    if (g_write_error) {
        fprintf(stderr, "%s: write error on %s\n", PROG, out);
        return 1;
    }
    if (g_n == 0u) {
        fprintf(stderr, "%s: FAILED: no message within %.3g s on %s\n", PROG, start_timeout_s, url);
        return 1;
    }
    return 0;
}
