/*
 * vpms-can-sim: put a scenario's sensor frames on a (virtual) CAN bus (issue 7).
 *   vpms-can-sim --can IFACE [--scenario paper|tactical] [--seed S] [--duration T]
 *                [--classic] [--window N] [--realtime [--slow N]]
 *                [--fault-crc N] [--fault-repeat N] [--fault-errframes]
 * --window N: flow control, at most N ticks ahead of the consumer's FLOW frames.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can/can_sim.h"
#include "sim/cli.h"

static const char *const PROG = "vpms-can-sim";
static const char *const SYN = "--can IFACE [options]";
static const char *const PURPOSE = "Put a scenario's sensor frames on a (virtual) CAN bus (port/socketcan/PROTOCOL.md).";
static const cli_opt_t OPTS[] = {
    {"--can", "IFACE", "SocketCAN interface", "the bus (required)"},
    {"--scenario", "NAME", "paper|tactical; default paper", "simulator scenario"},
    {"--seed", "S", "integer >= 0; default 1", "simulator seed"},
    {"--duration", "T", "s, 0.001..1e6", "simulated time"},
    {"--classic", NULL, NULL, "classic CAN frames (8 bytes) instead of CAN FD"},
    {"--window", "N", "ticks, 1..100000", "flow control: at most N ticks ahead of the consumer's FLOW frames"},
    {"--realtime", NULL, NULL, "pace at real time instead of flow control"},
    {"--slow", "N", "1..100; default 1", "--realtime: N s of wall time per s of data (a slow machine, an emulator)"},
    {"--fault-crc", "N", "0..1000000", "corrupt the CRC of every N-th frame (0: never)"},
    {"--fault-repeat", "N", "0..1000000", "repeat every N-th frame (0: never)"},
    {"--fault-errframes", NULL, NULL, "inject error frames"},
    {NULL, NULL, NULL, NULL},
};

int main(int argc, char **argv)
{
    const int pre = cli_prescan(argc, argv, PROG, SYN, PURPOSE, OPTS, 0);
    if (pre >= 0) {
        return pre;
    }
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
        } else { /* cli_prescan: every other option has its value */
            ++i;
            if (strcmp(a, "--can") == 0) {
                iface = v;
            } else if (strcmp(a, "--scenario") == 0) {
                o.preset = sim_preset_find(v);
                if (o.preset == NULL) {
                    return cli_bad_value(PROG, a, v, "paper|tactical");
                }
            } else if (strcmp(a, "--seed") == 0 && cli_parse_u64(v, &u)) {
                o.seed = (uint64_t)u;
            } else if (strcmp(a, "--duration") == 0 && cli_parse_double(v, &o.duration_s)) {
                /* parsed in place */
            } else if (strcmp(a, "--slow") == 0 && cli_parse_long(v, 1, 100, &n)) {
                o.slow = (uint32_t)n;
            } else if (strcmp(a, "--window") == 0 && cli_parse_long(v, 1, 100000, &n)) {
                o.window_ticks = (int)n;
            } else if (strcmp(a, "--fault-crc") == 0 && cli_parse_long(v, 0, 1000000, &n)) {
                o.fault_crc = (unsigned)n;
            } else if (strcmp(a, "--fault-repeat") == 0 && cli_parse_long(v, 0, 1000000, &n)) {
                o.fault_repeat = (unsigned)n;
            } else {
                return cli_bad_opt(PROG, OPTS, a, v);
            }
        }
    }
    if (iface == NULL || !(o.duration_s >= 0.001 && o.duration_s <= 1e6)) {
        fprintf(stderr, "%s: --can IFACE is required, --duration in 0.001..1e6 (try --help)\n", PROG);
        return CLI_EXIT_USAGE;
    }
    return can_sim_stream(iface, &o, stdout);
}
