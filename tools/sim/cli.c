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

/* ---- shared conventions --------------------------------------------------- */
#include <string.h>

#include "vpms/version.h"

static void opt_row(FILE *f, const char *name, const char *arg, const char *range, const char *help)
{
    char head[64];
    snprintf(head, sizeof head, "%s%s%s", name, arg ? " " : "", arg ? arg : "");
    fprintf(f, "  %-22s %s", head, help);
    if (range != NULL) {
        fprintf(f, " [%s]", range);
    }
    fputc('\n', f);
}

void cli_print_help(FILE *f, const char *prog, const char *synopsis, const char *purpose,
                    const cli_opt_t *opts)
{
    fprintf(f, "usage: %s %s\n", prog, synopsis);
    if (purpose != NULL) {
        fprintf(f, "%s\n", purpose);
    }
    fprintf(f, "options:\n");
    for (const cli_opt_t *o = opts; o != NULL && o->name != NULL; ++o) {
        opt_row(f, o->name, o->arg, o->range, o->help);
    }
    opt_row(f, "--help", NULL, NULL, "this text, then exit 0");
    opt_row(f, "--version", NULL, NULL, "print the vpms version, then exit 0");
    fprintf(f, "exit status: 0 success, 1 failure, 2 usage error\n");
}

void cli_print_version(const char *prog)
{
    printf("%s (vpms) %s\n", prog, VPMS_VERSION);
}

int cli_std_option(const char *arg, const char *prog, const char *synopsis, const char *purpose,
                   const cli_opt_t *opts)
{
    if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
        cli_print_help(stdout, prog, synopsis, purpose, opts);
        return 1;
    }
    if (strcmp(arg, "--version") == 0) {
        cli_print_version(prog);
        return 1;
    }
    return 0;
}

int cli_unknown(const char *prog, const char *arg)
{
    fprintf(stderr, "%s: unknown option '%s' (try --help)\n", prog, arg);
    return CLI_EXIT_USAGE;
}

int cli_bad_value(const char *prog, const char *opt, const char *value, const char *range)
{
    if (value == NULL) {
        fprintf(stderr, "%s: %s needs a value (%s)\n", prog, opt, range ? range : "see --help");
    } else {
        fprintf(stderr, "%s: %s: bad value '%s' (%s)\n", prog, opt, value, range ? range : "see --help");
    }
    return CLI_EXIT_USAGE;
}

void cli_progress(const char *prog, const char *what, double done, double total, const char *unit)
{
    fprintf(stderr, "%s: %s %.0f/%.0f %s\n", prog, what, done, total, unit);
}

int cli_prescan(int argc, char **argv, const char *prog, const char *synopsis, const char *purpose,
                const cli_opt_t *opts, int max_positional)
{
    for (int i = 1; i < argc; ++i) {
        if (cli_std_option(argv[i], prog, synopsis, purpose, opts)) {
            return 0;
        }
    }
    int positional = 0;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (a[0] != '-' || a[1] == '\0') {
            if (++positional > max_positional) {
                fprintf(stderr, "%s: unexpected argument '%s' (try --help)\n", prog, a);
                return CLI_EXIT_USAGE;
            }
            continue;
        }
        const cli_opt_t *o = opts;
        while (o != NULL && o->name != NULL && strcmp(o->name, a) != 0) {
            ++o;
        }
        if (o == NULL || o->name == NULL) {
            return cli_unknown(prog, a);
        }
        if (o->arg != NULL) {
            if (i + 1 >= argc) {
                return cli_bad_value(prog, a, NULL, o->range);
            }
            ++i;
        }
    }
    return -1;
}

int cli_bad_opt(const char *prog, const cli_opt_t *opts, const char *opt, const char *value)
{
    const cli_opt_t *o = opts;
    while (o != NULL && o->name != NULL && strcmp(o->name, opt) != 0) {
        ++o;
    }
    return cli_bad_value(prog, opt, value, (o != NULL && o->name != NULL) ? o->range : NULL);
}
