/**
 * @file version.h
 * @brief Library version and the ABI tag of the build options.
 *
 * VPMS_VERSION is the version of these headers; vpms_version() the version the
 * library was built as. VPMS_ABI_TAG encodes the major and minor version and
 * every compile-time option that changes the size or layout of a public type
 * (VPMS_QUEUE_LEN, VPMS_ATT_HIST: sizeof(vpms_t); VPMS_UD_MAX_N, _Q, _M: the
 * ud.h types).
 * vpms_init() is a macro that passes this tag and sizeof(vpms_t) to
 * vpms_init_abi(), which refuses (VPMS_E_ABI, nothing written) a caller
 * compiled with other options than the library (zlib's deflateInit_ idea).
 * Use the compiler flags of the installed vpms.pc (`pkg-config --cflags vpms`).
 */
#ifndef VPMS_VERSION_H
#define VPMS_VERSION_H

#include <stddef.h>
#include <stdint.h>

#include "vpms/opt.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VPMS_VERSION_MAJOR 0
#define VPMS_VERSION_MINOR 2
#define VPMS_VERSION_PATCH 0
#define VPMS_VERSION "0.2.0"
/** major * 10000 + minor * 100 + patch, for #if comparisons. */
#define VPMS_VERSION_NUMBER (VPMS_VERSION_MAJOR * 10000 + VPMS_VERSION_MINOR * 100 + VPMS_VERSION_PATCH)

/* Fields of the ABI tag (uint64): bits 56..63 major, 48..55 minor, 37..47
 * VPMS_QUEUE_LEN (<= 1024), 24..36 VPMS_ATT_HIST (<= 4096), 16..23
 * VPMS_UD_MAX_N (<= 128), 8..15 VPMS_UD_MAX_Q, 3..7 VPMS_UD_MAX_M (<= 16),
 * 0..2 tag format (2). The patch level is not part of it. */
#define VPMS_ABI_TAG_OF(major, minor, qlen, atth, udn, udq, udm)                             \
    (((uint64_t)(major) << 56) | ((uint64_t)(minor) << 48) | ((uint64_t)(qlen) << 37) |    \
     ((uint64_t)(atth) << 24) | ((uint64_t)(udn) << 16) | ((uint64_t)(udq) << 8) |        \
     ((uint64_t)(udm) << 3) | 2u)

/**
 * Library version string ("MAJOR.MINOR.PATCH") as built; compare with
 * VPMS_VERSION to see whether headers and library agree. Never NULL.
 */
const char *vpms_version(void);

/**
 * ABI tag the library was built with (VPMS_ABI_TAG_OF its options; the caller's
 * own is VPMS_ABI_TAG, defined in vpms.h where VPMS_QUEUE_LEN is known).
 */
uint64_t vpms_abi_tag(void);

/** sizeof(vpms_t) as the library was built (what vpms_init_abi expects). */
size_t vpms_abi_sizeof(void);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_VERSION_H */
