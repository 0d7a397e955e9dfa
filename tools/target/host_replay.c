/*
 * host-replay: the firmware application (fw_app.c) on the host over the
 * generated stream (the same C file the firmware compiles in). Proves the
 * generated configuration and samples reproduce the recorded run, so a target
 * mismatch is the target's, not the recording's.
 *   host-replay    exit 0 and "host-replay: digest ... OK" when equal
 */
#include <inttypes.h>
#include <stdio.h>

#include "fw_app.h"

extern const fw_stream_t fw_stream;

static vpms_t g_sys;
static vpms_output_t g_out;

int main(void)
{
    int ok_all = 1;
    for (int m = 0; m < 2; ++m) {
        fw_result_t res;
        vpms_status_t st = fw_run(&fw_stream, (fw_mode_t)m, &g_sys, &g_out, &res);
        if (st != VPMS_OK) {
            printf("host-replay: vpms_init: %s\n", vpms_status_str(st));
            return 1;
        }
        const int ok = res.digest == fw_stream.digest[m] && res.first_mismatch < 0;
        printf("host-replay: %s: %" PRIu32 " ticks, %" PRIu32 " epochs, %" PRIu32
               " step errors, digest %016" PRIx64 " (recorded %016" PRIx64 ") %s\n",
               m ? "split" : "step", res.ticks, res.epochs, res.step_errors, res.digest,
               fw_stream.digest[m], ok ? "OK" : "MISMATCH");
        if (!ok && res.first_mismatch >= 0) {
            printf("host-replay: first differing tick %" PRId32 "\n", res.first_mismatch);
        }
        ok_all = ok_all && ok;
    }
    return ok_all ? 0 : 1;
}
