/* ABI guard: this file is compiled with another VPMS_QUEUE_LEN than the
 * library (8 against the default 32), as an application built with other flags
 * would be. vpms_init must refuse with VPMS_E_ABI and write nothing, neither in
 * the (smaller) object nor past it; with the library's own tag and size it
 * runs. */
#define VPMS_QUEUE_LEN 8
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "vpms/version.h"
#include "vpms/vpms.h"

/* The library's sizeof(vpms_t) (default VPMS_QUEUE_LEN 32), from the reserve
 * formula of vpms.h. */
#define LIB_SYS_BYTES VPMS_SYSTEM_BYTES_OF(32u, VPMS_ATT_HIST)

static union {
    double align;
    struct {
        vpms_t sys;                          /* this TU's, smaller */
        unsigned char guard[LIB_SYS_BYTES];  /* would be overwritten */
    } s;
    unsigned char lib_sys[LIB_SYS_BYTES];    /* a library-sized object */
} mem;

static void nav(vpms_nav_init_t *in)
{
    memset(in, 0, sizeof *in);
    in->r_ecef_m[0] = 6378137.0;
    in->a_body_to_ecef[0][0] = in->a_body_to_ecef[1][1] = in->a_body_to_ecef[2][2] = 1.0;
}

static size_t count_not(const unsigned char *p, size_t n, unsigned char v)
{
    size_t c = 0;
    for (size_t i = 0; i < n; ++i) {
        c += p[i] != v;
    }
    return c;
}

static void test_mismatch_refused(void **state)
{
    (void)state;
    vpms_config_t cfg;
    vpms_nav_init_t in;
    vpms_config_default(&cfg);
    nav(&in);
    assert_true(sizeof(vpms_t) == VPMS_SYSTEM_BYTES_OF(8u, VPMS_ATT_HIST));
    assert_true(sizeof(vpms_t) < LIB_SYS_BYTES);
    memset(&mem, 0xA5, sizeof mem);
    assert_int_equal(vpms_init(&mem.s.sys, &cfg, &in, &in), VPMS_E_ABI);
    assert_int_equal(count_not((const unsigned char *)&mem, sizeof mem, 0xA5), 0);
    assert_string_equal(vpms_status_str(VPMS_E_ABI), "VPMS_E_ABI");
    /* the tags say why: same version, other queue length (bits 32..42) */
    assert_true(vpms_abi_tag() != VPMS_ABI_TAG);
    assert_int_equal((vpms_abi_tag() >> 32) & 0x7ffu, 32);
    assert_int_equal((VPMS_ABI_TAG >> 32) & 0x7ffu, 8);
    assert_int_equal(vpms_abi_tag() >> 48, VPMS_ABI_TAG >> 48);
    assert_string_equal(vpms_version(), VPMS_VERSION);
    /* the right tag with the wrong size, and the reverse: refused too */
    assert_int_equal(vpms_init_abi((vpms_t *)mem.lib_sys, &cfg, &in, &in, vpms_abi_tag(), sizeof(vpms_t)),
                     VPMS_E_ABI);
    assert_int_equal(vpms_init_abi((vpms_t *)mem.lib_sys, &cfg, &in, &in, VPMS_ABI_TAG, LIB_SYS_BYTES),
                     VPMS_E_ABI);
    /* the ABI check comes first, before the NULL check */
    assert_int_equal(vpms_init_abi(NULL, NULL, NULL, NULL, VPMS_ABI_TAG, sizeof(vpms_t)), VPMS_E_ABI);
    assert_int_equal(count_not((const unsigned char *)&mem, sizeof mem, 0xA5), 0);
}

static void test_library_abi_runs(void **state)
{
    (void)state;
    vpms_config_t cfg;
    vpms_nav_init_t in;
    vpms_config_default(&cfg);
    nav(&in);
    memset(&mem, 0xA5, sizeof mem);
    assert_int_equal(vpms_init_abi((vpms_t *)mem.lib_sys, &cfg, &in, &in, vpms_abi_tag(), LIB_SYS_BYTES),
                     VPMS_OK);
    assert_true(count_not(mem.lib_sys, LIB_SYS_BYTES, 0xA5) > 0);
    assert_int_equal(vpms_init_abi(NULL, &cfg, &in, &in, vpms_abi_tag(), LIB_SYS_BYTES), VPMS_E_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mismatch_refused),
        cmocka_unit_test(test_library_abi_runs),
    };
    return cmocka_run_group_tests_name("abi", tests, NULL, NULL);
}
