/**
 * @file hal.h
 * @brief The portable boundary between the vpms core and a platform.
 *
 * A port fills a vpms_hal_t (SQLite-VFS style: a struct of function pointers and
 * a context), so one program can take sensors from one port (CAN, LCM, a
 * simulator) and publish to another. The core never includes a port header.
 */
#ifndef VPMS_HAL_H
#define VPMS_HAL_H

#include <stdint.h>

#include "vpms/vpms.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    void *ctx;   /**< passed back to every callback */
    /** Monotonic time in microseconds (the clock the samples are stamped with). */
    int64_t (*now_us)(void *ctx);
    /**
     * Read the next sample of a sensor whose time stamp is <= up_to_us.
     * @return VPMS_OK (one sample written), VPMS_E_EMPTY (none due), or
     *         VPMS_E_FORMAT (a malformed message was dropped; the port counts it).
     * A NULL callback means the sensor is absent.
     */
    vpms_status_t (*read_imu)(void *ctx, int which, int64_t up_to_us, vpms_imu_sample_t *s);
    vpms_status_t (*read_ds)(void *ctx, int64_t up_to_us, vpms_ds_sample_t *s);
    vpms_status_t (*read_ns)(void *ctx, int64_t up_to_us, vpms_ns_sample_t *s);
    /** Publish one output (may be NULL: nothing published). */
    void (*publish)(void *ctx, const vpms_output_t *out);
} vpms_hal_t;

/**
 * One fixed tick through a HAL: read every due sample of each sensor (at most
 * VPMS_QUEUE_LEN per sensor per tick, so the loop is bounded), push them, run
 * vpms_step, publish the output.
 * @return the status of vpms_step; VPMS_E_NULL for NULL arguments. Rejected
 *         samples are counted in the output's health, not returned.
 */
vpms_status_t vpms_run_tick(vpms_t *sys, const vpms_hal_t *hal, vpms_output_t *out);

/**
 * The same with split scheduling (vpms.h, vpms_tick): read and push every due
 * sample, vpms_tick, publish. The firmware's filter task calls vpms_epoch.
 * @return the status of vpms_tick; VPMS_E_NULL for NULL arguments.
 */
vpms_status_t vpms_run_tick_split(vpms_t *sys, const vpms_hal_t *hal, vpms_output_t *out);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_HAL_H */
