#include "config/cfgfile.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "vpms/config_table.h"

typedef struct {
    FILE *f;
    int line;              /* line being parsed (counted by our reader) */
    vpms_config_t cfg;
    unsigned char seen[256];
    int err_line;
    char msg[256];
} parse_t;

static char *reader(char *buf, int n, void *stream)
{
    parse_t *p = stream;
    char *r = fgets(buf, n, p->f);
    if (r != NULL) {
        p->line += 1;
    }
    return r;
}

static int fail(parse_t *p, const char *fmt, ...)
{
    if (p->err_line == 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(p->msg, sizeof p->msg, fmt, ap);
        va_end(ap);
        p->err_line = p->line;
    }
    return 0;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    parse_t *p = user;
    size_t n = 0;
    const vpms_config_field_t *rows = vpms_config_fields(&n);
    int known_section = 0;
    for (size_t k = 0; k < n; ++k) {
        if (strcmp(rows[k].section, section) != 0) {
            continue;
        }
        known_section = 1;
        if (strcmp(rows[k].key, name) != 0) {
            continue;
        }
        if (k < sizeof p->seen && p->seen[k]) {
            return fail(p, "[%s] %s given twice", section, name);
        }
        char *end;
        errno = 0;
        const double v = strtod(value, &end);
        if (end == value || *end != '\0' || errno != 0) {
            return fail(p, "[%s] %s: '%s' is not a number (%s)", section, name, value, rows[k].unit);
        }
        const vpms_status_t st = vpms_config_set(&p->cfg, &rows[k], v);
        if (st != VPMS_OK) {
            return fail(p, "[%s] %s = %s: out of range %.15g .. %.15g %s%s", section, name, value,
                        rows[k].min, rows[k].max, rows[k].unit,
                        rows[k].type != VPMS_CFG_F64 ? ", whole numbers" : "");
        }
        if (k < sizeof p->seen) {
            p->seen[k] = 1;
        }
        return 1;
    }
    if (!known_section) {
        return fail(p, "unknown section [%s] (system, imu0, imu1, init0, init1, ds, ns)", section);
    }
    return fail(p, "unknown key '%s' in [%s]", name, section);
}

int cfgfile_read(const char *path, vpms_config_t *cfg, char *err, size_t errlen)
{
    static parse_t p; /* ~1 KB; one reader at a time */
    memset(&p, 0, sizeof p);
    p.f = fopen(path, "r");
    if (p.f == NULL) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    vpms_config_default(&p.cfg);
    const int rc = ini_parse_stream(reader, &p, handler, &p);
    fclose(p.f);
    if (rc != 0 || p.err_line != 0) {
        if (p.err_line != 0) {
            snprintf(err, errlen, "%s:%d: %s", path, p.err_line, p.msg);
        } else {
            snprintf(err, errlen, "%s:%d: not a 'key = value' line", path, rc);
        }
        return -1;
    }
    const vpms_config_field_t *bad = NULL;
    if (vpms_config_validate_row(&p.cfg, &bad) != VPMS_OK) {
        snprintf(err, errlen, "%s: [%s] %s: breaks its rule: %s", path, bad->section, bad->key, bad->doc);
        return -1;
    }
    *cfg = p.cfg;
    return 0;
}

