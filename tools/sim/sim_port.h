/**
 * @file sim_port.h
 * @brief HAL port over the simulated scenario (tools/sim/scenario.h).
 *
 * The simulator feeds the library only through this vpms_hal_t, exactly as
 * firmware would: every sensor produces samples on its own fixed grid
 * (IMUs at imu_rate_hz, DS at ds_rate_hz, NS at ns_rate_hz, all starting at
 * t = 0), and read_* hands out the next sample whose time stamp is <= up_to_us.
 * The clock (now_us) is the driver's simulated time, set with
 * sim_port_set_time. publish keeps a copy of the last output.
 */
#ifndef VPMS_PORT_SIM_H
#define VPMS_PORT_SIM_H

#include <stdint.h>

#include "vpms/hal.h"
#include "sim/scenario.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    sim_scenario_t *sc;
    int64_t now_us;
    int64_t end_us;                /**< no sample after this time */
    int64_t period_us[4];          /**< IMU1, IMU2, DS, NS sample periods */
    int64_t next_k[4];             /**< index of the next sample per sensor */
    int64_t latency_us[4];         /**< delivery delay after the sample's grid time
                                        (the NS: preset ns_latency_us; others 0) */
    vpms_status_t last_error;      /**< first scenario error (VPMS_OK if none) */
    vpms_output_t last_out;
    uint64_t n_published;
} sim_port_t;

/**
 * Bind a port to a scenario and fill hal. Sensors run from t = 0 to end_us.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (a rate does not divide 1e6 us).
 */
vpms_status_t sim_port_init(sim_port_t *port, sim_scenario_t *sc, int64_t end_us,
                            vpms_hal_t *hal);

/** Set the simulated clock returned by now_us. */
void sim_port_set_time(sim_port_t *port, int64_t now_us);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_PORT_SIM_H */
