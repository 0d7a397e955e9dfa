/* Configuration defaults, ranges and validation: all from the one table of
 * include/vpms/config_table.h (the paper's section 8 figures).
 *
 * Notes on the defaults. Paper, section 8: systematic errors and the sigma of
 * the random components "of the order of 0.3 deg/h, 0.001 m/s^2". Read here as:
 * bias sigma as stated; white noise of that per-sample sigma at a 1000 Hz IMU
 * rate (density = sigma / sqrt(1000 Hz)). The paper names first-order Markov
 * components but gives no figures: 10 % of the systematic sigma with a 300 s
 * correlation time (a Markov part as large as the bias would make the two
 * inseparable within the paper's 300 s). Scale and misalignment are not given
 * either: 100 ppm and 0.1 mrad, typical of a calibrated MEMS unit, except the
 * accelerometer scale, 10 ppm: parked, the vertical accelerometer reads g, so
 * its bias and g times its scale error are observed as one sum, and the
 * paper's 3e-4 m/s^2 vertical bias estimate needs g * scale << 3e-4. Sensor
 * ranges: +-2000 deg/s and 16 g, common MEMS figures, and below 90 % of the
 * mechanisation's limits so that corrections never push an accepted sample
 * past them (sys_step.c). Initial alignment errors: the paper's. DS: the paper's 0.02 m
 * systematic and random (per sample at 100 Hz). */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "vpms/config_table.h"
#include "vpms/vpms.h"

#define ROW(sec, key, member, type, unit, def, lo, hi, doc) \
    {sec, key, #member, offsetof(vpms_config_t, member), \
     sizeof(((vpms_config_t *)0)->member), VPMS_CFG_##type, unit, (double)(def), lo, hi, doc},
static const vpms_config_field_t rows[] = {VPMS_CONFIG_TABLE(ROW)};
#undef ROW
#define N_ROWS (sizeof rows / sizeof rows[0])

const vpms_config_field_t *vpms_config_fields(size_t *n)
{
    if (n != NULL) {
        *n = N_ROWS;
    }
    return rows;
}

void vpms_config_default(vpms_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
#define SET_DEFAULT(sec, key, member, type, unit, def, lo, hi, doc) cfg->member = (def);
    VPMS_CONFIG_TABLE(SET_DEFAULT)
#undef SET_DEFAULT
}

vpms_status_t vpms_config_get(const vpms_config_t *cfg, const vpms_config_field_t *row, double *value)
{
    if (cfg == NULL || row == NULL || value == NULL) {
        return VPMS_E_NULL;
    }
    const unsigned char *p = (const unsigned char *)cfg + row->offset;
    switch (row->type) {
    case VPMS_CFG_U32: {
        uint32_t u;
        memcpy(&u, p, sizeof u);
        *value = (double)u;
        break;
    }
    case VPMS_CFG_I32:
        if (row->size == sizeof(int)) {
            int i;
            memcpy(&i, p, sizeof i);
            *value = (double)i;
        } else { /* short enum of non-negative values: unsigned char */
            unsigned char c;
            memcpy(&c, p, sizeof c);
            *value = (double)c;
        }
        break;
    case VPMS_CFG_I64: {
        int64_t i;
        memcpy(&i, p, sizeof i);
        *value = (double)i;
        break;
    }
    case VPMS_CFG_F64:
    default:
        memcpy(value, p, sizeof *value);
        break;
    }
    return VPMS_OK;
}

vpms_status_t vpms_config_set(vpms_config_t *cfg, const vpms_config_field_t *row, double value)
{
    if (cfg == NULL || row == NULL) {
        return VPMS_E_NULL;
    }
    if (!isfinite(value)) {
        return VPMS_E_NONFINITE;
    }
    if (value < row->min || value > row->max || (row->type != VPMS_CFG_F64 && floor(value) != value)) {
        return VPMS_E_RANGE;
    }
    unsigned char *p = (unsigned char *)cfg + row->offset;
    switch (row->type) {
    case VPMS_CFG_U32: {
        const uint32_t u = (uint32_t)value;
        memcpy(p, &u, sizeof u);
        break;
    }
    case VPMS_CFG_I32:
        if (row->size == sizeof(int)) {
            const int i = (int)value;
            memcpy(p, &i, sizeof i);
        } else {
            const unsigned char c = (unsigned char)value;
            memcpy(p, &c, sizeof c);
        }
        break;
    case VPMS_CFG_I64: {
        const int64_t i = (int64_t)value;
        memcpy(p, &i, sizeof i);
        break;
    }
    case VPMS_CFG_F64:
    default:
        memcpy(p, &value, sizeof value);
        break;
    }
    return VPMS_OK;
}

/* Rules between fields, checked at the row of the field they constrain (rows
 * come in an order where the fields a rule reads are already valid). */
static int rule_ok(const vpms_config_t *cfg, size_t offset)
{
    const uint32_t imu = cfg->imu_rate_hz;
    if (offset == offsetof(vpms_config_t, imu_rate_hz)) {
        return 1000000u % imu == 0u;
    }
    if (offset == offsetof(vpms_config_t, filter_divisor)) {
        return cfg->filter_divisor <= imu;
    }
    if (offset == offsetof(vpms_config_t, ds_rate_hz)) {
        /* DS samples are used at Kalman epochs: its period must be a whole
         * number of filter periods, or samples between epochs would be dropped */
        return cfg->ds_rate_hz <= imu && imu % cfg->ds_rate_hz == 0u &&
               (imu / cfg->ds_rate_hz) % cfg->filter_divisor == 0u;
    }
    if (offset == offsetof(vpms_config_t, epoch_apply_ticks)) {
        return cfg->epoch_apply_ticks <= cfg->filter_divisor;
    }
    if (offset == offsetof(vpms_config_t, ns_rate_hz)) {
        return cfg->ns_rate_hz <= imu;
    }
    if (offset == offsetof(vpms_config_t, hp_corner_hz)) {
        return cfg->hp_corner_hz <= 0.25 * (double)imu;
    }
    return 1;
}

vpms_status_t vpms_config_validate_row(const vpms_config_t *cfg, const vpms_config_field_t **bad)
{
    if (bad != NULL) {
        *bad = NULL;
    }
    if (cfg == NULL) {
        return VPMS_E_NULL;
    }
    for (size_t k = 0; k < N_ROWS; ++k) {
        double v = 0.0;
        (void)vpms_config_get(cfg, &rows[k], &v);
        int ok = isfinite(v) && v >= rows[k].min && v <= rows[k].max;
        if (ok && rows[k].type == VPMS_CFG_I64) {
            /* exactly, in integers: the double above may have rounded */
            int64_t t;
            memcpy(&t, (const unsigned char *)cfg + rows[k].offset, sizeof t);
            ok = t >= (int64_t)rows[k].min && t <= (int64_t)rows[k].max;
        }
        if (!ok || !rule_ok(cfg, rows[k].offset)) {
            if (bad != NULL) {
                *bad = &rows[k];
            }
            return VPMS_E_CONFIG;
        }
    }
    return VPMS_OK;
}

vpms_status_t vpms_config_validate(const vpms_config_t *cfg, const char **bad_field)
{
    const vpms_config_field_t *row = NULL;
    const vpms_status_t st = vpms_config_validate_row(cfg, &row);
    if (bad_field != NULL) {
        *bad_field = (row != NULL) ? row->path : NULL;
    }
    return st;
}
