/* Writing the vpms configuration file (no library needed; reading it is
 * tools/config/cfgfile.c, with libinih). */
#include "sim/cfgwrite.h"

#include <stdlib.h>
#include <string.h>

#include "vpms/config_table.h"

/* Shortest of %.15g / %.17g that reads back exactly. */
static const char *num(char *buf, size_t n, double v)
{
    snprintf(buf, n, "%.15g", v);
    if (strtod(buf, NULL) != v) {
        snprintf(buf, n, "%.17g", v);
    }
    return buf;
}

int cfgfile_write(FILE *f, const vpms_config_t *cfg, const char *title)
{
    size_t n = 0;
    const vpms_config_field_t *rows = vpms_config_fields(&n);
    const char *section = "";
    fprintf(f, "; vpms configuration (%s). INI: every vpms_config_t field, SI units.\n"
               "; Missing keys keep their defaults; unknown keys and out-of-range values are errors.\n",
            title != NULL ? title : "vpms-config");
    for (size_t k = 0; k < n; ++k) {
        if (strcmp(section, rows[k].section) != 0) {
            section = rows[k].section;
            fprintf(f, "\n[%s]\n", section);
        }
        double v = 0.0;
        vpms_config_get(cfg, &rows[k], &v);
        char a[32], b[32], c[32], d[32];
        fprintf(f, "; %s [%s; %s .. %s; default %s]\n", rows[k].doc, rows[k].unit,
                num(a, sizeof a, rows[k].min), num(b, sizeof b, rows[k].max), num(c, sizeof c, rows[k].def));
        fprintf(f, "%s = %s\n", rows[k].key, num(d, sizeof d, v));
    }
    return ferror(f) ? -1 : 0;
}
