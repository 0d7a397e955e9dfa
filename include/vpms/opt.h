/**
 * @file opt.h
 * @brief Compile-time options of the vpms core (lwIP opt.h style).
 *
 * Every option has a default behind #ifndef; override with -D on the compiler
 * command line or in a header named by -DVPMS_USER_OPT_H="file.h".
 * Inconsistent options stop the build with #error.
 */
#ifndef VPMS_OPT_H
#define VPMS_OPT_H

#ifdef VPMS_USER_OPT_H
#include VPMS_USER_OPT_H
#endif

/** Largest state dimension a UD filter instance can hold (IMU2 filter: 51). */
#ifndef VPMS_UD_MAX_N
#define VPMS_UD_MAX_N 51
#endif

/** Largest number of process-noise inputs (columns of Gamma). */
#ifndef VPMS_UD_MAX_Q
#define VPMS_UD_MAX_Q 24
#endif

/** Largest dimension of a vector measurement that vpms_ud_decorrelate() whitens
 *  (the position fix is 3). Sizes a stack array of VPMS_UD_MAX_M^2 doubles. */
#ifndef VPMS_UD_MAX_M
#define VPMS_UD_MAX_M 6
#endif

/** Default IMU (mechanisation) rate in Hz. */
#ifndef VPMS_DEFAULT_IMU_RATE_HZ
#define VPMS_DEFAULT_IMU_RATE_HZ 1000
#endif

#if VPMS_UD_MAX_N < 9
#error "VPMS_UD_MAX_N must hold at least the 9 navigation error states"
#endif
#if VPMS_UD_MAX_N > 128
#error "VPMS_UD_MAX_N above 128 is not supported (packed storage and scratch sizes)"
#endif
#if VPMS_UD_MAX_Q < 1 || VPMS_UD_MAX_Q > VPMS_UD_MAX_N
#error "VPMS_UD_MAX_Q must be in 1..VPMS_UD_MAX_N"
#endif
#if VPMS_UD_MAX_M < 1 || VPMS_UD_MAX_M > 16
#error "VPMS_UD_MAX_M must be in 1..16"
#endif
#if VPMS_DEFAULT_IMU_RATE_HZ < 50 || VPMS_DEFAULT_IMU_RATE_HZ > 10000
#error "VPMS_DEFAULT_IMU_RATE_HZ must be in 50..10000"
#endif

#endif /* VPMS_OPT_H */
