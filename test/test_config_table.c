/* The configuration table (config_table.h): it covers every vpms_config_t
 * member, its defaults are vpms_config_default's and lie in range, each row's
 * range is what vpms_config_validate enforces, and the row is reported. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "vpms/config_table.h"
#include "vpms/vpms.h"

static void test_covers_struct(void **state)
{
    (void)state;
    size_t n = 0;
    const vpms_config_field_t *r = vpms_config_fields(&n);
    unsigned char cov[sizeof(vpms_config_t)];
    memset(cov, 0, sizeof cov);
    assert_true(n > 50);
    for (size_t k = 0; k < n; ++k) {
        assert_true(r[k].offset + r[k].size <= sizeof cov);
        for (size_t b = 0; b < r[k].size; ++b) {
            assert_int_equal(cov[r[k].offset + b], 0); /* no overlap: a row per member */
            cov[r[k].offset + b] = 1;
        }
    }
    /* uncovered bytes are alignment padding only: no gap of 8 bytes or more
     * (an 8-byte or 4-byte member missing from the table would show as a gap
     * next to an aligned member; 4-byte gaps must precede an 8-aligned row) */
    size_t gap = 0, total_gap = 0;
    for (size_t b = 0; b <= sizeof cov; ++b) {
        if (b < sizeof cov && !cov[b]) {
            ++gap;
            continue;
        }
        assert_true(gap < 8);
        if (gap > 0) {
            assert_true(b % 8 == 0);
        }
        total_gap += gap;
        gap = 0;
    }
    /* today: three 4-byte holes before 8-aligned members (system block,
     * ns.attitude_carry, integrity.stuck_count) */
    assert_true(total_gap <= 12);
}

static void test_defaults(void **state)
{
    (void)state;
    size_t n = 0;
    const vpms_config_field_t *r = vpms_config_fields(&n);
    vpms_config_t a, b;
    memset(&a, 0x5A, sizeof a);
    memset(&b, 0x5A, sizeof b);
    vpms_config_default(&a);
    for (size_t k = 0; k < n; ++k) {
        double v = NAN;
        assert_int_equal(vpms_config_get(&a, &r[k], &v), VPMS_OK);
        assert_true(v == r[k].def);
        assert_true(r[k].def >= r[k].min && r[k].def <= r[k].max);
        assert_int_equal(vpms_config_set(&b, &r[k], r[k].def), VPMS_OK);
    }
    assert_memory_equal(&a, &b, sizeof a);
    /* independent figures: the paper's 0.3 deg/h per sample at 1000 Hz as a density */
    assert_true(fabs(a.imu[1].gyro_arw_rad_s_rthz - 0.3 * 3.14159265358979 / 180.0 / 3600.0 / sqrt(1000.0)) < 1e-20);
    assert_true(a.r_k1_ns_m[2] == 1.1 && a.ds.white_sigma_m == 0.02 && a.imu_rate_hz == 1000u);
    assert_int_equal(vpms_config_validate(&a, NULL), VPMS_OK);
}

static void test_ranges_enforced(void **state)
{
    (void)state;
    size_t n = 0;
    const vpms_config_field_t *r = vpms_config_fields(&n);
    vpms_config_t def;
    vpms_config_default(&def);
    for (size_t k = 0; k < n; ++k) {
        const double step = r[k].type == VPMS_CFG_F64 ? 0.0 : (r[k].type == VPMS_CFG_I64 ? 1e9 : 1.0);
        const double out[2] = {step > 0 ? r[k].min - step : nextafter(r[k].min, -INFINITY),
                               step > 0 ? r[k].max + step : nextafter(r[k].max, INFINITY)};
        for (int s = 0; s < 2; ++s) {
            vpms_config_t c = def, before;
            /* the setter refuses out-of-range values and writes nothing */
            before = c;
            assert_int_equal(vpms_config_set(&c, &r[k], out[s]), VPMS_E_RANGE);
            assert_memory_equal(&c, &before, sizeof c);
            if (r[k].type == VPMS_CFG_I64 || (r[k].type == VPMS_CFG_U32 && out[s] < 0)) {
                continue; /* not representable in the member */
            }
            /* written directly, validate reports this very row */
            unsigned char *p = (unsigned char *)&c + r[k].offset;
            if (r[k].type == VPMS_CFG_F64) {
                memcpy(p, &out[s], 8);
            } else if (r[k].type == VPMS_CFG_U32) {
                uint32_t u = (uint32_t)out[s];
                memcpy(p, &u, 4);
            } else if (r[k].size == sizeof(int)) {
                int i = (int)out[s];
                memcpy(p, &i, sizeof i);
            } else {
                continue; /* short enum: an out-of-range value is not representable */
            }
            const vpms_config_field_t *bad = NULL;
            const char *name = NULL;
            assert_int_equal(vpms_config_validate_row(&c, &bad), VPMS_E_CONFIG);
            assert_ptr_equal(bad, &r[k]);
            assert_int_equal(vpms_config_validate(&c, &name), VPMS_E_CONFIG);
            assert_string_equal(name, r[k].path);
        }
        /* the range ends themselves are accepted by the setter */
        vpms_config_t c = def;
        assert_int_equal(vpms_config_set(&c, &r[k], r[k].max), VPMS_OK);
        assert_int_equal(vpms_config_set(&c, &r[k], r[k].min), VPMS_OK);
    }
    /* a rule between fields: reported at the constrained row, range in its doc */
    vpms_config_t c = def;
    c.ds_rate_hz = 300;
    const vpms_config_field_t *bad = NULL;
    assert_int_equal(vpms_config_validate_row(&c, &bad), VPMS_E_CONFIG);
    assert_string_equal(bad->path, "ds_rate_hz");
    assert_true(bad->min == 1.0 && bad->max == 10000.0);
    assert_int_equal(vpms_config_set(&c, bad, 0.5), VPMS_E_RANGE); /* not whole */
    assert_int_equal(vpms_config_set(&c, bad, NAN), VPMS_E_NONFINITE);
}

/* The accessors' NULL arguments; validate without a report pointer; a
 * one-byte enum row (arm-none-eabi packs enums: -fshort-enums) read and
 * written through a row of that size, its neighbours untouched. */
static void test_accessors(void **state)
{
    (void)state;
    size_t n = 0;
    const vpms_config_field_t *r = vpms_config_fields(&n);
    assert_ptr_equal(vpms_config_fields(NULL), r);
    vpms_config_t c, before;
    vpms_config_default(&c);
    double v = 5.0;
    assert_int_equal(vpms_config_get(NULL, &r[0], &v), VPMS_E_NULL);
    assert_int_equal(vpms_config_get(&c, NULL, &v), VPMS_E_NULL);
    assert_int_equal(vpms_config_get(&c, &r[0], NULL), VPMS_E_NULL);
    assert_int_equal(vpms_config_set(NULL, &r[0], 1.0), VPMS_E_NULL);
    assert_int_equal(vpms_config_set(&c, NULL, 1.0), VPMS_E_NULL);
    assert_true(v == 5.0);
    assert_int_equal(vpms_config_validate_row(&c, NULL), VPMS_OK);
    assert_int_equal(vpms_config_validate_row(NULL, NULL), VPMS_E_NULL);
    before = c;
    c.imu_rate_hz = 7u;
    assert_int_equal(vpms_config_validate_row(&c, NULL), VPMS_E_CONFIG);
    c = before;
    /* an integer row refuses a fraction, also above its minimum; a real row takes it */
    const vpms_config_field_t *row_u = NULL, *row_i = NULL, *row_f = NULL;
    for (size_t k = 0; k < n; ++k) {
        if (r[k].type == VPMS_CFG_U32 && row_u == NULL && r[k].max - r[k].min >= 2.0) {
            row_u = &r[k];
        }
        if (r[k].type == VPMS_CFG_I32 && row_i == NULL && r[k].max - r[k].min >= 1.0) {
            row_i = &r[k];
        }
        if (r[k].type == VPMS_CFG_F64 && row_f == NULL && r[k].max - r[k].min >= 1.0) {
            row_f = &r[k];
        }
    }
    assert_non_null(row_u);
    assert_non_null(row_i);
    assert_non_null(row_f);
    assert_int_equal(vpms_config_set(&c, row_u, row_u->min + 0.5), VPMS_E_RANGE);
    assert_memory_equal(&c, &before, sizeof c);
    assert_int_equal(vpms_config_set(&c, row_f, row_f->min + 0.5), VPMS_OK);
    assert_int_equal(vpms_config_get(&c, row_f, &v), VPMS_OK);
    assert_true(v == row_f->min + 0.5);
    /* the one-byte enum row */
    vpms_config_field_t b1 = *row_i;
    b1.size = 1;
    c = before;
    unsigned char *p = (unsigned char *)&c + b1.offset;
    const unsigned char keep_next = p[1];
    p[0] = 0xEE;
    assert_int_equal(vpms_config_set(&c, &b1, b1.min + 1.0), VPMS_OK);
    assert_int_equal(p[0], (unsigned char)(b1.min + 1.0));
    assert_int_equal(p[1], keep_next);
    assert_int_equal(vpms_config_get(&c, &b1, &v), VPMS_OK);
    assert_true(v == b1.min + 1.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_covers_struct),
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_ranges_enforced),
        cmocka_unit_test(test_accessors),
    };
    return cmocka_run_group_tests_name("config_table", tests, NULL, NULL);
}
