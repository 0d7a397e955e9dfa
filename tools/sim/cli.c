#include "sim/cli.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>

int cli_parse_u64(const char *s, unsigned long long *v)
{
    char *end;
    if (s == NULL || s[0] == '-' || s[0] == '+') {
        return 0;
    }
    errno = 0;
    const unsigned long long x = strtoull(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0') {
        return 0;
    }
    *v = x;
    return 1;
}

int cli_parse_double(const char *s, double *v)
{
    char *end;
    if (s == NULL) {
        return 0;
    }
    errno = 0;
    const double x = strtod(s, &end);
    if (errno != 0 || end == s || *end != '\0' || !isfinite(x)) {
        return 0;
    }
    *v = x;
    return 1;
}

int cli_parse_long(const char *s, long long lo, long long hi, long long *v)
{
    char *end;
    if (s == NULL) {
        return 0;
    }
    errno = 0;
    const long long x = strtoll(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || x < lo || x > hi) {
        return 0;
    }
    *v = x;
    return 1;
}
