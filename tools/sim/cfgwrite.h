/**
 * @file cfgwrite.h
 * @brief Write a vpms configuration file (the format of tools/config/cfgfile.h).
 */
#ifndef VPMS_SIM_CFGWRITE_H
#define VPMS_SIM_CFGWRITE_H

#include <stdio.h>

#include "vpms/vpms.h"

/** Write every field of cfg with its unit, range and description as comments;
 *  title goes in the first comment line. @return 0, or -1 on a write error. */
int cfgfile_write(FILE *f, const vpms_config_t *cfg, const char *title);

#endif
