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
