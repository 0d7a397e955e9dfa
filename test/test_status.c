/* Status names: every code has its own distinct, non-empty name. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "vpms/status.h"

static void test_names_distinct(void **state)
{
    (void)state;
    for (int a = 0; a < VPMS_STATUS_COUNT; ++a) {
        const char *na = vpms_status_str((vpms_status_t)a);
        assert_non_null(na);
        assert_true(strncmp(na, "VPMS_", 5) == 0);
        for (int b = a + 1; b < VPMS_STATUS_COUNT; ++b) {
            assert_string_not_equal(na, vpms_status_str((vpms_status_t)b));
        }
    }
    assert_string_equal(vpms_status_str(VPMS_OK), "VPMS_OK");
    assert_string_equal(vpms_status_str(VPMS_STATUS_COUNT), "VPMS_E_UNKNOWN");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_names_distinct),
    };
    return cmocka_run_group_tests_name("status", tests, NULL, NULL);
}
