/*
 * vpms-can-run: the library fed from CAN in lockstep with the data (issue 7),
 * or the same scenario offline, each closing with a RESULT line (digest of every
 * output) so the two can be compared.
 *   vpms-can-run (--can IFACE | --offline | --monitor IFACE) [--scenario S] [--seed S]
 *                [--duration T] [--stall-ms MS] [--realtime BUDGET_US] [--no-publish]
 *                [--slow N] [--judge FROM:TO]
 * --monitor: decode the output frames another vpms-can-run puts on the bus and judge
 * them against the truth (RESULT monitor ...); --csv FILE writes them as CSV.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can/can_run.h"
#include "sim/cli.h"

static const char *const PROG = "vpms-can-run";
static const char *const SYN = "(--can IFACE | --offline | --monitor IFACE) [options]";
static const char *const PURPOSE =
    "The library fed from CAN in lockstep with the data, or the same scenario offline;\n"
    "closes with a RESULT line (digest of every output) so the two can be compared.";
static const cli_opt_t OPTS[] = {
    {"--can", "IFACE", "SocketCAN interface", "consume the frames of vpms-can-sim"},
    {"--offline", NULL, NULL, "run the scenario without CAN (the reference digest)"},
    {"--monitor", "IFACE", "SocketCAN interface", "decode the output frames on the bus and judge them against the truth"},
    {"--csv", "FILE", "path", "--monitor: every decoded output as a CSV row (vpms-log2csv's column names)"},
    {"--judge", "FROM:TO", "s of data time; default the last 2 s", "window of the accuracy judged on valid outputs"},
    {"--scenario", "NAME", "paper|tactical; default paper", "simulator scenario"},
    {"--seed", "S", "integer >= 0; default 1", "simulator seed"},
    {"--duration", "T", "s, 0.001..1e6", "simulated time"},
    {"--stall-ms", "MS", "ms, 1..3600000", "fail when no frame arrives for this long"},
    {"--realtime", "BUDGET_US", "us, 1..3.6e9", "count ticks over this processing budget"},
    {"--slow", "N", "1..100; default 1", "--realtime: N s of wall time per s of data (as vpms-can-sim --slow)"},
    {"--no-publish", NULL, NULL, "do not put the output frames on the bus"},
    {NULL, NULL, NULL, NULL},
};

int main(int argc, char **argv)
{
    const int pre = cli_prescan(argc, argv, PROG, SYN, PURPOSE, OPTS, 0);
    if (pre >= 0) {
        return pre;
    }
    can_run_opts_t o;
    can_run_opts_default(&o);
    const char *iface = NULL, *mon = NULL, *csv = NULL;
    int offline = 0;
    unsigned long long u;
    long long n;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--offline") == 0) {
            offline = 1;
        } else if (strcmp(a, "--no-publish") == 0) {
            o.publish_outputs = 0;
        } else { /* cli_prescan: every other option has its value */
            ++i;
            if (strcmp(a, "--can") == 0) {
                iface = v;
            } else if (strcmp(a, "--monitor") == 0) {
                mon = v;
            } else if (strcmp(a, "--csv") == 0) {
                csv = v;
            } else if (strcmp(a, "--judge") == 0 &&
                       sscanf(v, "%lf:%lf", &o.judge_from_s, &o.judge_to_s) == 2 &&
                       o.judge_to_s > o.judge_from_s) {
                /* parsed in place */
            } else if (strcmp(a, "--scenario") == 0) {
                o.preset = sim_preset_find(v);
                if (o.preset == NULL) {
                    return cli_bad_value(PROG, a, v, "paper|tactical");
                }
            } else if (strcmp(a, "--seed") == 0 && cli_parse_u64(v, &u)) {
                o.seed = (uint64_t)u;
            } else if (strcmp(a, "--duration") == 0 && cli_parse_double(v, &o.duration_s)) {
                /* parsed in place */
            } else if (strcmp(a, "--stall-ms") == 0 && cli_parse_long(v, 1, 3600000, &n)) {
                o.stall_timeout_ms = (int)n;
            } else if (strcmp(a, "--slow") == 0 && cli_parse_long(v, 1, 100, &n)) {
                o.rt_slow = (uint32_t)n;
            } else if (strcmp(a, "--realtime") == 0 && cli_parse_long(v, 1, 3600000000LL, &n)) {
                o.rt_budget_us = (int64_t)n;
            } else {
                return cli_bad_opt(PROG, OPTS, a, v);
            }
        }
    }
    if ((iface != NULL) + (mon != NULL) + offline != 1 ||
        !(o.duration_s >= 0.001 && o.duration_s <= 1e6)) {
        fprintf(stderr, "%s: one of --can IFACE, --offline or --monitor IFACE, and --duration in 0.001..1e6 (try --help)\n",
                PROG);
        return CLI_EXIT_USAGE;
    }
    can_run_result_t r;
    if (offline) {
        const vpms_status_t st = can_run_offline(&o, &r);
        if (st != VPMS_OK) {
            fprintf(stderr, "vpms-can-run: %s\n", vpms_status_str(st));
            return 1;
        }
        can_run_print(stdout, "offline", &r);
        return 0;
    }
    if (mon != NULL) {
        if (csv != NULL && (o.csv = fopen(csv, "w")) == NULL) {
            fprintf(stderr, "%s: cannot write %s\n", PROG, csv);
            return 1;
        }
        const int rc = can_run_monitor(mon, &o, &r, stderr);
        if (o.csv != NULL && fclose(o.csv) != 0) {
            fprintf(stderr, "%s: cannot write %s\n", PROG, csv);
            return 1;
        }
        if (rc != 0) {
            return 1;
        }
        can_run_print_monitor(stdout, &r);
        return 0;
    }
    if (can_run_socket(iface, &o, &r, stderr) != 0) {
        return 1;
    }
    can_run_print(stdout, "can", &r);
    return 0;
}
