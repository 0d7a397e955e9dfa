/*
 * vpms-can-sim: put a scenario's sensor frames on a (virtual) CAN bus (issue 7).
 *   vpms-can-sim --can IFACE [--scenario paper|tactical] [--seed S] [--duration T]
 *                [--classic] [--window N] [--realtime]
 *                [--fault-crc N] [--fault-repeat N] [--fault-errframes]
 * --window N: flow control, at most N ticks ahead of the consumer's FLOW frames.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can/can_sim.h"
#include "sim/cli.h"

int main(int argc, char **argv)
{
    can_sim_opts_t o;
    can_sim_opts_default(&o);
    const char *iface = NULL;
    unsigned long long u;
    long long n;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--classic") == 0) {
            o.classic = 1;
        } else if (strcmp(a, "--realtime") == 0) {
            o.realtime = 1;
        } else if (strcmp(a, "--fault-errframes") == 0) {
            o.fault_errframes = 1;
        } else if (v == NULL) {
            fprintf(stderr, "vpms-can-sim: bad option %s (see the file header)\n", a);
            return 2;
        } else {
            ++i;
            if (strcmp(a, "--can") == 0) {
                iface = v;
            } else if (strcmp(a, "--scenario") == 0) {
                o.preset = sim_preset_find(v);
                if (o.preset == NULL) {
                    fprintf(stderr, "vpms-can-sim: unknown scenario %s\n", v);
                    return 2;
                }
            } else if (strcmp(a, "--seed") == 0 && cli_parse_u64(v, &u)) {
                o.seed = (uint64_t)u;
            } else if (strcmp(a, "--duration") == 0 && cli_parse_double(v, &o.duration_s)) {
                /* parsed in place */
            } else if (strcmp(a, "--window") == 0 && cli_parse_long(v, 1, 100000, &n)) {
                o.window_ticks = (int)n;
            } else if (strcmp(a, "--fault-crc") == 0 && cli_parse_long(v, 0, 1000000, &n)) {
                o.fault_crc = (unsigned)n;
            } else if (strcmp(a, "--fault-repeat") == 0 && cli_parse_long(v, 0, 1000000, &n)) {
                o.fault_repeat = (unsigned)n;
            } else {
                fprintf(stderr, "vpms-can-sim: bad option or value: %s %s\n", a, v);
                return 2;
            }
        }
    }
    if (iface == NULL || !(o.duration_s >= 0.001 && o.duration_s <= 1e6)) {
        fprintf(stderr, "usage: vpms-can-sim --can IFACE [options] (see the file header)\n");
        return 2;
    }
    return can_sim_stream(iface, &o, stdout);
}
