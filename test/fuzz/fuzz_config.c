/* libFuzzer target: vpms_config_validate + vpms_init (src/config.c, src/vpms.c).
 * Input: edits [slot, op, 8 bytes] applied to the paper scenario's valid
 * configuration and alignment, seen as arrays of 8-byte slots (op: set raw
 * bits, scale by a power of two, negate, zero, NaN, +Inf, +-1 ulp, copy from
 * another slot). Oracle: status in the documented set; bad_field set iff the
 * status is not OK; validate is a pure function (same answer twice, cfg not
 * written); vpms_init agrees with validate (VPMS_E_CONFIG iff validate fails)
 * and, on failure, leaves a previously initialised system byte-identical
 * (FUZZ_STRICT=1; by default a failure that clears the system is accepted:
 * a known finding, test/fuzz/findings/). */
#include <math.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sim/scenario.h"
#include "vpms/vpms.h"

#define REQUIRE(c) do { if (!(c)) { abort(); } } while (0)

static sim_scenario_t g_sc;
static vpms_config_t g_cfg0;
static vpms_t g_sys0, g_sys;
static int g_ready;
static int g_strict;      /* FUZZ_STRICT=1: the documented "writes nothing on failure" */
static unsigned long g_wiped;

static void setup(void)
{
    REQUIRE(sim_scenario_init(&g_sc, &sim_preset_paper, 1u, 0.1, 1000.0) == VPMS_OK);
    sim_scenario_config(&g_sc, VPMS_CLOSED_LOOP, &g_cfg0);
    REQUIRE(vpms_config_validate(&g_cfg0, NULL) == VPMS_OK);
    REQUIRE(vpms_init(&g_sys0, &g_cfg0, &g_sc.nav_init[0], &g_sc.nav_init[1]) == VPMS_OK);
    const char *e = getenv("FUZZ_STRICT");
    g_strict = e != NULL && e[0] == '1';
    g_ready = 1;
}

static void edit(uint8_t *base, size_t nslots, const uint8_t *e)
{
    const size_t slot = e[0] % nslots;
    uint8_t *p = base + 8 * slot;
    double d;
    memcpy(&d, p, 8);
    switch (e[1] % 10u) {
    case 0: memcpy(p, e + 2, 8); return;
    case 1: d = ldexp(d, (int)(e[2] % 64u) - 32); break;
    case 2: d = -d; break;
    case 3: d = 0.0; break;
    case 4: d = NAN; break;
    case 5: d = (e[2] & 1u) ? INFINITY : -INFINITY; break;
    case 6: d = nextafter(d, (e[2] & 1u) ? INFINITY : -INFINITY); break;
    case 7: memcpy(p, base + 8 * (e[2] % nslots), 8); return;
    case 8: { /* small integer in either half (the uint32/int fields) */
        const uint32_t v = (uint32_t)e[2] | ((uint32_t)e[3] << 8);
        memcpy(p + 4 * (e[4] & 1u), &v, 4);
        return;
    }
    default: d *= 1.0 + ((double)e[2] - 128.0) / 64.0; break;
    }
    memcpy(p, &d, 8);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!g_ready) {
        setup();
    }
    vpms_config_t cfg = g_cfg0;
    vpms_nav_init_t ni[2] = { g_sc.nav_init[0], g_sc.nav_init[1] };
    for (size_t i = 0; i + 11 <= size; i += 11) {
        if (data[i] & 0x80u) {
            const uint8_t which = data[i] & 1u;
            edit((uint8_t *)&ni[which], sizeof ni[0] / 8, data + i + 1);
        } else {
            edit((uint8_t *)&cfg, sizeof cfg / 8, data + i);
        }
    }
    const vpms_config_t keep = cfg;
    const char *bad = (const char *)1;
    const vpms_status_t v = vpms_config_validate(&cfg, &bad);
    REQUIRE(v == VPMS_OK || v == VPMS_E_CONFIG);
    REQUIRE((v == VPMS_OK) == (bad == NULL));
    REQUIRE(memcmp(&keep, &cfg, sizeof cfg) == 0);
    const char *bad2 = NULL;
    REQUIRE(vpms_config_validate(&cfg, &bad2) == v && bad2 == bad);
    const int no_imu1 = !cfg.use_imu1 && (size & 1u);
    memcpy(&g_sys, &g_sys0, sizeof g_sys);
    const vpms_status_t st = vpms_init(&g_sys, &cfg, no_imu1 ? NULL : &ni[0], &ni[1]);
    REQUIRE(st == VPMS_OK || st == VPMS_E_CONFIG || st == VPMS_E_NONFINITE || st == VPMS_E_RANGE ||
            st == VPMS_E_NULL);
    REQUIRE((st == VPMS_E_CONFIG) == (v != VPMS_OK));
    if (st != VPMS_OK && memcmp(&g_sys, &g_sys0, sizeof g_sys) != 0 && !g_strict) {
        /* Known finding (test/fuzz/findings/init-range-wipes-system.bin): a
         * failure found after the up-front checks (vpms_mech_init, filter or
         * high-pass init) clears the system instead of leaving it untouched.
         * Accepted unless FUZZ_STRICT=1, as long as the system is then cleanly
         * uninitialised. */
        vpms_output_t o2;
        REQUIRE(vpms_step(&g_sys, &o2) == VPMS_E_STATE);
        ++g_wiped;
    } else if (st != VPMS_OK && memcmp(&g_sys, &g_sys0, sizeof g_sys) != 0) {
        size_t first = 0;
        while (first < sizeof g_sys && g_sys.opaque.bytes[first] == g_sys0.opaque.bytes[first]) {
            ++first;
        }
        fprintf(stderr, "fuzz_config: vpms_init returned %s but wrote the system (first byte %zu)\n",
                vpms_status_str(st), first);
        abort();
    }
    if (st != VPMS_OK) {
    } else {
        vpms_output_t out;
        const vpms_status_t s2 = vpms_step(&g_sys, &out);
        REQUIRE((int)s2 >= 0 && s2 < VPMS_STATUS_COUNT);
    }
    return 0;
}
