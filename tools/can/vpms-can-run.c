/*
 * vpms-can-run: the library fed from CAN in lockstep with the data (issue 7),
 * or the same scenario offline, each closing with a RESULT line (digest of every
 * output) so the two can be compared.
 *   vpms-can-run (--can IFACE | --offline) [--scenario S] [--seed S] [--duration T]
 *                [--stall-ms MS] [--realtime BUDGET_US] [--no-publish]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can/can_run.h"
#include "sim/cli.h"

int main(int argc, char **argv)
{
    can_run_opts_t o;
    can_run_opts_default(&o);
    const char *iface = NULL;
    int offline = 0;
    unsigned long long u;
    long long n;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--offline") == 0) {
            offline = 1;
        } else if (strcmp(a, "--no-publish") == 0) {
            o.publish_outputs = 0;
        } else if (v == NULL) {
            fprintf(stderr, "vpms-can-run: bad option %s\n", a);
            return 2;
        } else {
            ++i;
            if (strcmp(a, "--can") == 0) {
                iface = v;
            } else if (strcmp(a, "--scenario") == 0) {
                o.preset = sim_preset_find(v);
                if (o.preset == NULL) {
                    fprintf(stderr, "vpms-can-run: unknown scenario %s\n", v);
                    return 2;
                }
            } else if (strcmp(a, "--seed") == 0 && cli_parse_u64(v, &u)) {
                o.seed = (uint64_t)u;
            } else if (strcmp(a, "--duration") == 0 && cli_parse_double(v, &o.duration_s)) {
                /* parsed in place */
            } else if (strcmp(a, "--stall-ms") == 0 && cli_parse_long(v, 1, 3600000, &n)) {
                o.stall_timeout_ms = (int)n;
            } else if (strcmp(a, "--realtime") == 0 && cli_parse_long(v, 1, 3600000000LL, &n)) {
                o.rt_budget_us = (int64_t)n;
            } else {
                fprintf(stderr, "vpms-can-run: bad option or value: %s %s\n", a, v);
                return 2;
            }
        }
    }
    if ((iface != NULL && offline) || (iface == NULL && !offline) ||
        !(o.duration_s >= 0.001 && o.duration_s <= 1e6)) {
        fprintf(stderr, "usage: vpms-can-run (--can IFACE | --offline) [options]\n");
        return 2;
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
    if (can_run_socket(iface, &o, &r, stderr) != 0) {
        return 1;
    }
    can_run_print(stdout, "can", &r);
    return 0;
}
