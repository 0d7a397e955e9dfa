/**
 * @file fw_app.h
 * @brief The example firmware's application, portable C99 (it builds for the
 *        board and for the host): a HAL filled from a sample table, the 1 kHz
 *        tick loop through vpms_run_tick, and a digest of every output.
 *
 * A board port supplies the table (here a recorded scenario stream compiled
 * into the image, tools/target/vpms-target-record.c) and the marker hooks
 * the instruction-counting plugin watches (tools/target/insn_plugin.c). On a
 * real board the table HAL is replaced by drivers filling the same callbacks.
 */
#ifndef VPMS_FW_APP_H
#define VPMS_FW_APP_H

#include <stddef.h>
#include <stdint.h>

#include "vpms/hal.h"
#include "vpms/vpms.h"

#ifdef __cplusplus
extern "C" {
#endif

/** A recorded stream: every sample in the order the HAL hands them out, the
 *  initial alignments, the tick count and the reference digests of the host
 *  for both ways of scheduling (index FW_STEP, FW_SPLIT). */
typedef enum { FW_STEP = 0, FW_SPLIT = 1 } fw_mode_t;
typedef struct {
    const vpms_imu_sample_t *imu[VPMS_N_IMU];
    uint32_t n_imu[VPMS_N_IMU];
    const vpms_ds_sample_t *ds;
    uint32_t n_ds;
    const vpms_ns_sample_t *ns;
    uint32_t n_ns;
    vpms_nav_init_t init[VPMS_N_IMU];
    uint32_t n_ticks;                 /**< ticks 0 .. n_ticks - 1 are run */
    uint64_t digest[2];               /**< host: fw_digest chained over all ticks */
    const uint32_t *tick_hash[2];     /**< host: low 32 bits of each tick's digest, or NULL */
    /** Fill the run's configuration (vpms_config_default, then the recorded fields). */
    void (*config)(vpms_config_t *cfg);
} fw_stream_t;

/** HAL context over a stream: read positions per sensor. */
typedef struct {
    const fw_stream_t *st;
    uint32_t next_imu[VPMS_N_IMU], next_ds, next_ns;
    int64_t now_us;
} fw_table_hal_t;

/** Bind a table HAL to a stream and fill hal (publish is left NULL). */
void fw_table_hal_init(fw_table_hal_t *t, const fw_stream_t *st, vpms_hal_t *hal);

/** FNV-1a (64-bit) step over n bytes. */
uint64_t fw_fnv(uint64_t h, const void *p, size_t n);
/** Chain one tick into the digest: the step status and every output byte that is
 *  not padding (t_us, tick, filter_updated, then disp_body1_m .. the end). */
uint64_t fw_digest(uint64_t h, vpms_status_t st, const vpms_output_t *out);
#define FW_DIGEST_SEED 1469598103934665603ull

typedef struct {
    uint64_t digest;
    uint32_t ticks, epochs, step_errors;
    int32_t first_mismatch;           /**< first tick whose hash differs, -1 none */
    vpms_status_t init_status;
    vpms_sched_health_t sched;        /**< split mode: the last output's counters */
} fw_result_t;

/* Marker hooks, defined by the platform: the firmware's are noinline functions
 * the plugin counts between (host: empty). The task markers bracket each
 * vpms_epoch call of the filter task (split mode). */
void fw_mark_tick_begin(void);
void fw_mark_tick_end(void);
void fw_mark_epoch(void);
void fw_mark_task_begin(void);
void fw_mark_task_end(void);
/* target only (fw_marks.c): around the plugin's calibration block */
void fw_mark_calib_begin(void);
void fw_mark_calib_end(void);

/** One run in progress: what the 1 kHz context and the filter task share. */
typedef struct {
    const fw_stream_t *st;
    vpms_t *sys;
    vpms_output_t *out;
    fw_mode_t mode;
    vpms_hal_t hal;
    int64_t t0_us, period_us;
    uint32_t k;                       /**< next tick */
    uint64_t h;
    uint64_t last_tick_hash;          /**< fw_digest of the last tick alone */
    fw_result_t res;
} fw_ctx_t;

/**
 * Start a run: configure, vpms_init with the recorded alignments, bind the
 * table HAL. sys and out are the caller's (static on a board).
 * @return VPMS_OK, else the status of vpms_init (res.init_status).
 */
vpms_status_t fw_start(fw_ctx_t *c, const fw_stream_t *st, vpms_t *sys, vpms_output_t *out,
                       fw_mode_t mode);

/**
 * One 1 kHz tick between the tick markers: vpms_run_tick (FW_STEP) or
 * vpms_run_tick_split (FW_SPLIT), then its digest. Call it from the tick
 * interrupt (split) or a loop (step).
 * @return 1 when a tick ran, 0 once all n_ticks are done (nothing done).
 */
int fw_tick(fw_ctx_t *c);

/** The filter task's step (split mode): vpms_epoch between the task markers. */
void fw_task(fw_ctx_t *c);

/** Close the run: the chained digest and the comparisons with the stream. */
void fw_finish(fw_ctx_t *c, fw_result_t *res);

/**
 * The whole stream in one context: fw_start, then every tick, in split mode
 * with the filter task right after each tick (the host reference of split
 * scheduling, as vpms-sim --sched split runs it), then fw_finish.
 * @return as fw_start.
 */
vpms_status_t fw_run(const fw_stream_t *st, fw_mode_t mode, vpms_t *sys, vpms_output_t *out,
                     fw_result_t *res);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_FW_APP_H */
