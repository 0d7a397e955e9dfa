/**
 * @file cfgfile.h
 * @brief The vpms configuration file (host side only): INI read with libinih,
 *        one key per vpms_config_t field, keys, units, defaults and ranges
 *        from include/vpms/config_table.h.
 *
 *   [system]                 ; top-level fields (imu_rate_hz, r_k1_ns_m[0], ...)
 *   [imu0] [imu1]            ; vpms_imu_spec_t of IMU1 (root) and IMU2 (tip)
 *   [init0] [init1]          ; initial uncertainty of each IMU
 *   [ds] [ns]
 * A file need not name every key: missing keys keep their defaults. An unknown
 * section or key, a value that is not a number, out of its range, not whole
 * for an integer field, or a key given twice is an error with its line number.
 */
#ifndef VPMS_CFGFILE_H
#define VPMS_CFGFILE_H

#include <stddef.h>
#include <stdio.h>

#include "vpms/vpms.h"

/**
 * Read path over the defaults into *cfg, then vpms_config_validate it.
 * @return 0 on success; -1 with a message "path:LINE: ..." in err (the file
 *         cannot be opened, a bad line, or the rule between fields it breaks);
 *         *cfg is written only on success.
 */
int cfgfile_read(const char *path, vpms_config_t *cfg, char *err, size_t errlen);

/* cfgfile_write: sim/cfgwrite.h */
#include "sim/cfgwrite.h"

#endif
