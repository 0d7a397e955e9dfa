/*
 * Footprint unit: the whole system state a firmware image holds, as one static
 * object (both filters, both mechanisations, queues and scratch). make cross
 * prints its .bss size next to the core's code size.
 */
#include "vpms/vpms.h"

vpms_t vpms_footprint_system;
vpms_output_t vpms_footprint_output;
