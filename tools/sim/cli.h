/**
 * @file cli.h
 * @brief Strict command-line number parsing for the host tools: a value is
 *        accepted only if the whole string is a number in range, so a typo is
 *        an error, never a silent 0.
 */
#ifndef VPMS_SIM_CLI_H
#define VPMS_SIM_CLI_H

/** Unsigned decimal; no sign. @return 1 on success (v written), else 0. */
int cli_parse_u64(const char *s, unsigned long long *v);

/** Finite double. @return 1 on success (v written), else 0. */
int cli_parse_double(const char *s, double *v);

/** Signed decimal in [lo, hi]. @return 1 on success (v written), else 0. */
int cli_parse_long(const char *s, long long lo, long long hi, long long *v);

#endif

/* ---- Conventions shared by every vpms tool (issue 13) -------------------------
 * --help: usage, then each option with its argument, unit and range; exit 0.
 * --version: "PROG (vpms) VERSION"; exit 0.
 * An unknown option: "PROG: unknown option 'X' (try --help)"; exit 2.
 * A bad value: "PROG: OPTION: bad value 'V' (RANGE)"; exit 2.
 * Any other failure: "PROG: ..." on stderr, exit 1.
 * Progress: "PROG: <what> <done>/<total> <unit>" lines on stderr (cli_progress). */
#include <stdio.h>

#define CLI_EXIT_USAGE 2

/** One option for the --help listing: name ("--seed"), argument ("S" or NULL),
 *  unit/range text ("integer >= 0, default 1" or NULL), one-line help. */
typedef struct {
    const char *name;
    const char *arg;
    const char *range;
    const char *help;
} cli_opt_t;

/** Print "usage: PROG SYNOPSIS", the purpose, then every option of opts (ended
 *  by a {NULL} row) and the common --help/--version rows. */
void cli_print_help(FILE *f, const char *prog, const char *synopsis, const char *purpose,
                    const cli_opt_t *opts);

/** "PROG (vpms) VERSION" on stdout. */
void cli_print_version(const char *prog);

/**
 * Handle --help and --version for argv[i]: prints and returns 1 (caller exits
 * 0); else 0.
 */
int cli_std_option(const char *arg, const char *prog, const char *synopsis, const char *purpose,
                   const cli_opt_t *opts);

/** Report an unknown option; @return CLI_EXIT_USAGE. */
int cli_unknown(const char *prog, const char *arg);

/** Report a missing or bad option value with the accepted range; @return CLI_EXIT_USAGE. */
int cli_bad_value(const char *prog, const char *opt, const char *value, const char *range);

/** One progress line on stderr: "PROG: WHAT DONE/TOTAL UNIT". */
void cli_progress(const char *prog, const char *what, double done, double total, const char *unit);

/**
 * Check a whole command line against opts before it is parsed: --help and
 * --version anywhere are answered (exit 0); an option not in opts is an
 * unknown option, one that takes a value (arg != NULL) and has none is
 * reported, and more than max_positional non-option arguments are refused
 * (all exit CLI_EXIT_USAGE), so the tool's own loop only sees known options.
 * @return -1 to go on parsing, else the exit status.
 */
int cli_prescan(int argc, char **argv, const char *prog, const char *synopsis, const char *purpose,
                const cli_opt_t *opts, int max_positional);

/** cli_bad_value with the range of opt's row in opts (cli_prescan checked it is there). */
int cli_bad_opt(const char *prog, const cli_opt_t *opts, const char *opt, const char *value);
