/*
 * vpms-config: the configuration file (tools/config/cfgfile.h).
 *   vpms-config --write-default FILE   every field, its default, unit, range
 *   vpms-config --check FILE           read and validate; exit 0 iff valid
 *   vpms-config --print FILE           read, then write it back in full
 */
#include <stdio.h>
#include <string.h>

#include "config/cfgfile.h"
#include "sim/cli.h"

static const char *const PROG = "vpms-config";
static const char *const SYN = "(--write-default FILE | --check FILE | --print FILE)";
static const char *const PURPOSE = "The vpms configuration file: INI, one key per vpms_config_t field, SI units.";
static const cli_opt_t OPTS[] = {
    {"--write-default", "FILE", "path or - for stdout", "write every field with its default, unit and range"},
    {"--check", "FILE", "INI file", "read and validate (line numbers on error)"},
    {"--print", "FILE", "INI file", "read, validate, write the full configuration to stdout"},
    {NULL, NULL, NULL, NULL},
};

int main(int argc, char **argv)
{
    if (argc < 2) {
        cli_print_help(stderr, PROG, SYN, PURPOSE, OPTS);
        return CLI_EXIT_USAGE;
    }
    if (cli_std_option(argv[1], PROG, SYN, PURPOSE, OPTS)) {
        return 0;
    }
    const char *op = argv[1];
    if (strcmp(op, "--write-default") != 0 && strcmp(op, "--check") != 0 && strcmp(op, "--print") != 0) {
        return cli_unknown(PROG, op);
    }
    if (argc != 3) {
        return cli_bad_value(PROG, op, argc > 3 ? argv[3] : NULL, "one FILE");
    }
    vpms_config_t cfg;
    if (strcmp(op, "--write-default") == 0) {
        vpms_config_default(&cfg);
        FILE *f = strcmp(argv[2], "-") == 0 ? stdout : fopen(argv[2], "w");
        if (f == NULL) {
            perror(argv[2]);
            return 1;
        }
        int rc = cfgfile_write(f, &cfg, "defaults");
        if (f != stdout && fclose(f) != 0) {
            rc = -1;
        }
        if (rc != 0) {
            fprintf(stderr, "%s: %s: write failed\n", PROG, argv[2]);
            return 1;
        }
        return 0;
    }
    char err[512];
    if (cfgfile_read(argv[2], &cfg, err, sizeof err) != 0) {
        fprintf(stderr, "%s: %s\n", PROG, err);
        return 1;
    }
    if (strcmp(op, "--print") == 0) {
        return cfgfile_write(stdout, &cfg, argv[2]) == 0 ? 0 : 1;
    }
    printf("%s: valid\n", argv[2]);
    return 0;
}
