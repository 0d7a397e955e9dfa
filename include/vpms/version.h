/**
 * @file version.h
 * @brief Library version and the ABI tag of the build options.
 *
 * VPMS_VERSION is the version of these headers; vpms_version() the version the
 * library was built as. VPMS_ABI_TAG encodes the major and minor version and
 * every compile-time option that changes the size or layout of a public type
 * (VPMS_QUEUE_LEN: sizeof(vpms_t); VPMS_UD_MAX_N, _Q, _M: the ud.h types).
 * vpms_init() is a macro that passes this tag and sizeof(vpms_t) to
 * vpms_init_abi(), which refuses (VPMS_E_ABI, nothing written) a caller
 * compiled with other options than the library (zlib's deflateInit_ idea).
 * Use the compiler flags of the installed vpms.pc (`pkg-config --cflags vpms`).
 */
#ifndef VPMS_VERSION_H
#define VPMS_VERSION_H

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

/* Fields of the ABI tag (uint64): bits 56..63 major, 48..55 minor, 32..42
 * VPMS_QUEUE_LEN, 24..31 VPMS_UD_MAX_N, 16..23 VPMS_UD_MAX_Q, 8..15
 * VPMS_UD_MAX_M, 0..7 tag format (1). The patch level is not part of it. */
#define VPMS_ABI_TAG_OF(major, minor, qlen, udn, udq, udm)                          \
    (((uint64_t)(major) << 56) | ((uint64_t)(minor) << 48) | ((uint64_t)(qlen) << 32) | \
     ((uint64_t)(udn) << 24) | ((uint64_t)(udq) << 16) | ((uint64_t)(udm) << 8) | 1u)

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

#ifdef __cplusplus
}
#endif

#endif /* VPMS_VERSION_H */
