/*
 * vpms-lcm-stream: stream a scenario's sensor data and truth over LCM
 * (port/lcm/lcm_stream.h), the entry point behind `vpms-sim --lcm`.
 *
 *   vpms-lcm-stream [--lcm-url URL] [--speed X] [--scenario paper|tactical]
 *                   [--seed S] [--duration T] [--hp-corner HZ] [--prefix P]
 *                   [--no-truth] [--quiet]
 *
 * Prints the messages sent per channel ("sent_imu1 N" ... lines) at the end.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lcm/lcm_stream.h"

static int parse_u64(const char *s, unsigned long long *v)
{
    char *end;
    errno = 0;
    *v = strtoull(s, &end, 10);
    return errno == 0 && end != s && *end == '\0' && s[0] != '-';
}

static int parse_double(const char *s, double *v)
{
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    return errno == 0 && end != s && *end == '\0' && isfinite(*v);
}

int main(int argc, char **argv)
{
    vlcm_stream_config_t c;
    vlcm_stream_config_default(&c);
    const char *url = NULL;
    int quiet = 0;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
        unsigned long long u;
        double d;
        if (strcmp(a, "--no-truth") == 0) {
            c.truth = 0;
            continue;
        }
        if (strcmp(a, "--quiet") == 0) {
            quiet = 1;
            continue;
        }
        if (v == NULL) {
            fprintf(stderr, "vpms-lcm-stream: bad option %s\n", a);
            return 2;
        }
        ++i;
        if (strcmp(a, "--lcm-url") == 0 || strcmp(a, "--lcm") == 0) {
            url = v;
        } else if (strcmp(a, "--speed") == 0 && parse_double(v, &d) && d >= 0.0) {
            c.speed = d;
        } else if (strcmp(a, "--scenario") == 0 && sim_preset_find(v) != NULL) {
            c.preset = sim_preset_find(v);
        } else if (strcmp(a, "--seed") == 0 && parse_u64(v, &u)) {
            c.seed = (uint64_t)u;
        } else if (strcmp(a, "--duration") == 0 && parse_double(v, &d) && d > 0.0) {
            c.duration_s = d;
        } else if (strcmp(a, "--hp-corner") == 0 && parse_double(v, &d) && d > 0.0) {
            c.hp_corner_hz = d;
        } else if (strcmp(a, "--prefix") == 0) {
            c.prefix = v;
        } else {
            fprintf(stderr, "vpms-lcm-stream: bad option or value: %s %s\n", a, v);
            return 2;
        }
    }
    c.progress = !quiet;
    lcm_t *lcm = lcm_create(url);
    if (lcm == NULL) {
        fprintf(stderr, "vpms-lcm-stream: cannot open LCM %s\n", url != NULL ? url : "(default)");
        return 1;
    }
    vlcm_stream_result_t r;
    const vpms_status_t st = vlcm_stream_run(lcm, &c, &r);
    lcm_destroy(lcm);
    if (st != VPMS_OK) {
        fprintf(stderr, "vpms-lcm-stream: %s\n", vpms_status_str(st));
        return 1;
    }
    printf("sent_imu1 %llu\nsent_imu2 %llu\nsent_ds %llu\nsent_ns %llu\nsent_truth %llu\n",
           (unsigned long long)r.sent[0], (unsigned long long)r.sent[1],
           (unsigned long long)r.sent[2], (unsigned long long)r.sent[3],
           (unsigned long long)r.sent[4]);
    printf("publish_errors %llu\nticks %lld\nwall_s %.3f\nmax_lag_ms %.3f\n",
           (unsigned long long)r.publish_errors, (long long)r.ticks, r.wall_s,
           (double)r.max_lag_us * 1e-3);
    return r.publish_errors == 0u ? 0 : 1;
}
