/**
 * @file lcm_msgs.h
 * @brief Conversions between the library's structs (vpms.h) and the LCM
 *        message types of package vpms (the .lcm files in port/lcm/types, generated
 *        into $(BUILD)/lcm by lcm-gen). Host side; pure copies, no I/O.
 *
 * Every conversion copies the doubles unchanged, so a round trip through
 * encode/decode is bit-exact.
 */
#ifndef VPMS_PORT_LCM_MSGS_H
#define VPMS_PORT_LCM_MSGS_H

#include <stdint.h>

#include "vpms/vpms.h"
#include "vpms_imu_msg_t.h"
#include "vpms_ds_msg_t.h"
#include "vpms_ns_msg_t.h"
#include "vpms_output_msg_t.h"
#include "vpms_health_msg_t.h"
#include "vpms_truth_msg_t.h"
#include "vpms_modes_msg_t.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Port indices of the four sensor channels (same order as vpms_sensor_t). */
enum { VLCM_IMU1 = 0, VLCM_IMU2 = 1, VLCM_DS = 2, VLCM_NS = 3, VLCM_N_SENSORS = 4 };

/** Transport counters of one sensor channel (see sensor_health_msg_t.lcm). */
typedef struct {
    uint64_t received;      /**< messages that arrived on the channel */
    uint64_t decode_errors; /**< truncated / wrong fingerprint: dropped */
    uint64_t nonfinite;     /**< NaN/Inf field: dropped */
    uint64_t status_bad;    /**< nonzero status word or wrong sensor id: dropped */
    uint64_t seq_gaps;      /**< sequence numbers never received */
    uint64_t seq_rejected;  /**< duplicate / out-of-order sequence numbers: dropped */
    uint64_t overflow;      /**< port queue full: dropped */
    uint64_t timeouts;      /**< ticks run without this sensor's due sample */
    uint64_t delivered;     /**< samples handed to the library */
} vlcm_counters_t;

void vlcm_imu_to_msg(const vpms_imu_sample_t *s, int which, int64_t seq, vpms_imu_msg_t *m);
void vlcm_ds_to_msg(const vpms_ds_sample_t *s, int64_t seq, vpms_ds_msg_t *m);
void vlcm_ns_to_msg(const vpms_ns_sample_t *s, int64_t seq, vpms_ns_msg_t *m);

/** @return 1 when every double of the message is finite. */
int vlcm_imu_msg_finite(const vpms_imu_msg_t *m);
int vlcm_ds_msg_finite(const vpms_ds_msg_t *m);
int vlcm_ns_msg_finite(const vpms_ns_msg_t *m);

void vlcm_imu_from_msg(const vpms_imu_msg_t *m, vpms_imu_sample_t *s);
void vlcm_ds_from_msg(const vpms_ds_msg_t *m, vpms_ds_sample_t *s);
void vlcm_ns_from_msg(const vpms_ns_msg_t *m, vpms_ns_sample_t *s);

void vlcm_output_to_msg(const vpms_output_t *o, int64_t seq, vpms_output_msg_t *m);

/**
 * Health message of one tick.
 * @param pc  the port's counters per sensor (VLCM_N_SENSORS entries), or NULL
 *            (the port_* fields are then -1: not known on this link).
 */
void vlcm_health_to_msg(const vpms_output_t *o, const vlcm_counters_t *pc, int32_t step_status,
                        int64_t seq, vpms_health_msg_t *m);

/** Modal message of a tick (o->modal; slots beyond VPMS_MODES: flags 0, NaN). */
void vlcm_modes_to_msg(const vpms_output_t *o, int64_t seq, vpms_modes_msg_t *m);

/** Fill o->modal (attached = 1, fresh = 1) from a modal message.
 *  @return 1, or 0 (o untouched) when n_modes is not VPMS_MODES. */
int vlcm_modes_from_msg(const vpms_modes_msg_t *m, vpms_output_t *o);

/** Fill the output fields of o from an output message (health, filter left 0). */
void vlcm_output_from_msg(const vpms_output_msg_t *m, vpms_output_t *o);

/** Fill the filter reports and library health counters of o from a health message. */
void vlcm_health_into_output(const vpms_health_msg_t *m, vpms_output_t *o);

/**
 * Compare two outputs field by field, bit for bit (memcmp of each double),
 * skipping padding.
 * @return NULL when equal, else the name of the first differing field.
 */
const char *vlcm_output_diff(const vpms_output_t *a, const vpms_output_t *b);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_PORT_LCM_MSGS_H */
