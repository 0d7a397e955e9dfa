/**
 * @file status.h
 * @brief Status codes returned by every vpms function that can fail.
 *
 * Convention (as NASA cFS OSAL): a function checks all its arguments first and
 * returns the first failure it finds without touching any state; only when all
 * checks pass does it do the work. VPMS_OK is zero so that `if (st != VPMS_OK)`
 * reads naturally.
 */
#ifndef VPMS_STATUS_H
#define VPMS_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    VPMS_OK = 0,          /**< success */
    VPMS_E_NULL,          /**< a required pointer argument was NULL */
    VPMS_E_NONFINITE,     /**< an input contained NaN or Inf */
    VPMS_E_RANGE,         /**< an input was outside its documented or configured range */
    VPMS_E_SIZE,          /**< a dimension was zero, inconsistent or above its compile-time limit */
    VPMS_E_TIME,          /**< a time stamp was out of order, duplicated or too late */
    VPMS_E_NOT_POSDEF,    /**< a covariance (or its factor) is not positive (semi)definite */
    VPMS_E_CONFIG,        /**< a configuration field is invalid */
    VPMS_E_STATE,         /**< the object is not in a state that allows this call */
    VPMS_E_GATE,          /**< a measurement failed its chi-square innovation gate */
    VPMS_E_FULL,          /**< a queue or buffer is full; the item was not stored */
    VPMS_E_EMPTY,         /**< nothing to read */
    VPMS_E_FORMAT,        /**< a message or frame is malformed (length, checksum, counter) */
    VPMS_E_ABI,           /**< the caller was compiled against another vpms version or other
                               build options (VPMS_QUEUE_LEN, VPMS_UD_MAX_*) than the library:
                               sizeof(vpms_t) or the version tag differ (vpms_init) */
    VPMS_STATUS_COUNT     /**< number of codes; not a status */
} vpms_status_t;

/**
 * @brief Short, constant, human-readable name of a status code.
 * @return never NULL; "VPMS_E_UNKNOWN" for values outside the enum.
 */
const char *vpms_status_str(vpms_status_t status);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_STATUS_H */
