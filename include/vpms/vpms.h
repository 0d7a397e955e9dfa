/**
 * @file vpms.h
 * @brief The vibration parameters measurement system (paper sections 5-8).
 *
 * Two strapdown mechanisations (IMU1 at the wing root, IMU2 at the wing tip),
 * two UD Kalman filters (39 and 51 error states, states.h), closed-loop
 * correction (eq. 8.1) and the vibration outputs of eq. 8.2.
 *
 * Use (firmware or host):
 *   vpms_config_default(&cfg);  ... edit ...;  vpms_config_validate(&cfg, &bad);
 *   vpms_init(&sys, &cfg, &init1, &init2);
 *   every tick: push the samples that arrived (any order between sensors,
 *               time-ordered per sensor), then vpms_step(&sys, &out).
 *
 * Time: integer microseconds (int64) on one monotonic clock shared by all
 * sensors. Tick k of the system is at t0_us + k * 1e6 / imu_rate_hz.
 *
 * Frames: ECS = Greenwich Earth-fixed (eq. 4.1); ACS = X forward, Y up, Z along
 * the right wing. "body1" is IMU1's ACS, "ns" the NS's ACS. The DS measures the
 * vector O1->O2 (IMU1 to IMU2) in NS axes; R_K1 is the stored vector O->O1 in NS
 * axes.
 *
 * Memory: vpms_t is caller-allocated, fixed size, no heap; its members are
 * private (read the output struct instead).
 */
#ifndef VPMS_VPMS_H
#define VPMS_VPMS_H

#include <stddef.h>
#include <stdint.h>

#include "vpms/modal.h"
#include "vpms/status.h"
#include "vpms/states.h"
#include "vpms/opt.h"
#include "vpms/version.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Sample queue depth per sensor (samples waiting for their tick). */
#ifndef VPMS_QUEUE_LEN
#define VPMS_QUEUE_LEN 32
#endif
#if VPMS_QUEUE_LEN < 4 || VPMS_QUEUE_LEN > 1024
#error "VPMS_QUEUE_LEN must be in 4..1024"
#endif

/** Ticks of IMU1 attitude history kept to carry the NS attitude from an NS
 *  sample's time stamp (ns.attitude_carry_imu1): NS latency up to
 *  VPMS_ATT_HIST - 1 ticks is carried exactly (older stamps use the oldest). */
#ifndef VPMS_ATT_HIST
#define VPMS_ATT_HIST 64
#endif
#if VPMS_ATT_HIST < 2 || VPMS_ATT_HIST > 4096
#error "VPMS_ATT_HIST must be in 2..4096"
#endif

/** The caller's ABI tag (version.h): the options these headers were compiled with. */
#define VPMS_ABI_TAG                                                                  \
    VPMS_ABI_TAG_OF(VPMS_VERSION_MAJOR, VPMS_VERSION_MINOR, VPMS_QUEUE_LEN, VPMS_ATT_HIST, \
                    VPMS_UD_MAX_N, VPMS_UD_MAX_Q, VPMS_UD_MAX_M)

enum { VPMS_IMU1 = 0, VPMS_IMU2 = 1, VPMS_N_IMU = 2 };

/** Sensor ids for health counters. */
typedef enum {
    VPMS_SENSOR_IMU1 = 0,
    VPMS_SENSOR_IMU2,
    VPMS_SENSOR_DS,
    VPMS_SENSOR_NS,
    VPMS_N_SENSORS
} vpms_sensor_t;

typedef enum { VPMS_CLOSED_LOOP = 0, VPMS_OPEN_LOOP = 1 } vpms_correction_t;

/* ---- samples --------------------------------------------------------------- */

/** One IMU sample: instantaneous absolute angular rate and specific force, ACS. */
typedef struct {
    int64_t t_us;
    double w_body_rad_s[3];
    double f_body_mps2[3];
} vpms_imu_sample_t;

/** One DS sample: vector O1->O2 in NS axes (m), as measured (with its errors). */
typedef struct {
    int64_t t_us;
    double r_k2_ns_m[3];
} vpms_ds_sample_t;

/** One NS sample: position and velocity of point O in ECS, attitude of the NS
 *  ACS (body->ECS direction-cosine matrix, rows = ECS axes). */
typedef struct {
    int64_t t_us;
    double r_ecef_m[3];
    double u_ecef_mps[3];
    double a_ns_to_ecef[3][3];
} vpms_ns_sample_t;

/** Initial navigation state of one IMU (from alignment, supplied by the caller). */
typedef struct {
    double r_ecef_m[3];
    double u_ecef_mps[3];
    double a_body_to_ecef[3][3];
} vpms_nav_init_t;

/* ---- sensor specifications ------------------------------------------------ */

/**
 * Error specification of one IMU (gyro triad + accelerometer triad).
 *
 * White noise is a DENSITY: gyro angle random walk in rad/s/sqrt(Hz) (= rad/sqrt(s)),
 * accelerometer velocity random walk in m/s^2/sqrt(Hz) (= m/s/sqrt(s)). A per-sample
 * sigma s at sample rate f corresponds to the density s / sqrt(f). The paper's Q
 * (eq. 7.5) is the square of this density; Q1 = Q / T (eq. 7.4).
 * Markov components (eq. 5.1): stationary sigma and correlation time tau = 1/mu;
 * the driving noise of unit intensity enters with gain sigma*sqrt(2*mu), so that
 * the stationary variance is sigma^2.
 * Systematic, scale and misalignment figures are the 1-sigma of the constant
 * realisation (the filter's initial uncertainty, eqs. 7.7, 7.8).
 */
typedef struct {
    double gyro_bias_sigma_rad_s;
    double gyro_arw_rad_s_rthz;
    double gyro_markov_sigma_rad_s;
    double gyro_markov_tau_s;
    double gyro_scale_sigma;
    double gyro_mis_sigma_rad;
    double acc_bias_sigma_mps2;
    double acc_vrw_mps2_rthz;
    double acc_markov_sigma_mps2;
    double acc_markov_tau_s;
    double acc_scale_sigma;
    double acc_mis_sigma_rad;
    double max_rate_rad_s;       /**< larger |w| component is rejected (sensor range);
                                      at most 0.9 x VPMS_MECH_OMEGA_LIMIT_RAD_S */
    double max_specific_force_mps2; /**< larger |f| component is rejected; at most
                                         0.9 x VPMS_MECH_ACCEL_LIMIT_M_S2 */
} vpms_imu_spec_t;

/** Displacement-sensor error specification (eq. 6.1), NS axes. */
typedef struct {
    double bias_sigma_m;
    double white_sigma_m;        /**< per-sample sigma at the DS rate (discrete L1, eq. 7.4) */
    double markov_sigma_m;
    double markov_tau_s;
    double scale_sigma;
    double mis_sigma_rad;
    double max_range_m;          /**< |component| above this is rejected */
} vpms_ds_spec_t;

typedef struct {
    double position_sigma_m;     /**< per-sample white noise of NS position, added to L1 */
    double lever_sigma_m;        /**< 1-sigma of the stored R_K1 error (eq. 7.8, IS) */
    double virtual_sigma_m;      /**< IMU1 virtual measurement noise (eq. 7.6), per sample */
    double max_age_s;            /**< NS older than this at an update -> no measurement */
    /** 1-sigma (rad, per axis, per NS sample) of the NS attitude as a measurement
     *  of IMU1's attitude: NS attitude noise plus the fuselage flex between the
     *  NS and IMU1 mountings (IMU1's axes are nominally the NS's). Beyond the
     *  paper: parked, IMU1's heading is unobservable from positions, and eq. 8.2
     *  projects the 8.5 m wing vector with it. 0 disables the measurement. */
    double attitude_sigma_rad;
    /** How the NS attitude is carried between NS samples (and from an NS
     *  sample's time stamp to the tick it is used at):
     *  0 = with the NS's own mean rate over its last interval (exact for a
     *      still fuselage; wrong by the aliased rotation when the fuselage
     *      rotates above the NS attitude rate's Nyquist);
     *  1 = with IMU1's attitude increment since the stamp (exact where IMU1 is
     *      rigid with the NS; the NS-IMU1 flex since the stamp enters);
     *  2 = both, blended on SO(3) with weights from how well each predicted
     *      the next NS sample (running mean squares of both prediction
     *      residuals, inverse-variance weights); the blend's residual variance
     *      times the lever arm also enters the position measurements' L1;
     *  3 = IMU1's attitude times the IMU1 -> NS mounting low-passed over ~1 s
     *      at the NS stamps (exact for any rotation IMU1 shares with the NS;
     *      IMU1's flex about its mean enters).
     *  Modes 1-3 need use_imu1 (without IMU1: 0). Default 3.
     *  Whatever the mode, the measurement Jacobians take the carried attitude
     *  through a 0.3 Hz tracking low-pass on SO(3) (src/aid_ns.c,
     *  sys_jac_track): rotation the carry gets wrong must not be read as the
     *  rotation that makes the DS bias observable. */
    int attitude_carry;
    /** Fixed 1-sigma (rad, per axis) of the carried NS attitude in the position
     *  measurements, times the lever arm (R_K1, R_K1 + R_K2), added to their
     *  L1 as sigma^2 [rho x][rho x]^T (besides mode 2's measured part).
     *  0 = none (default). */
    double att_lever_sigma_rad;
} vpms_ns_spec_t;

/** Fault handling and integrity (issue 10). Times in s of the tick clock. */
typedef struct {
    /** Bit-identical consecutive samples of one IMU (all six values): from the
     *  stuck_count-th repeat on they are rejected (health.rejected_stuck,
     *  VPMS_E_RANGE) and the tick coasts. A vibrating IMU never repeats; 0
     *  disables. Default 4. */
    uint32_t stuck_count;
    /** A sample stamped more than this ahead of the tick being processed is
     *  rejected on its own (rejected_time); later good samples are not
     *  affected. Default 0.2 s; 1e-3..60. */
    double time_lead_max_s;
    /** Clock step: when every IMU in use has had only time-rejected samples
     *  (too far ahead, late or out of order) for this long, all with the same
     *  offset to the tick grid (within 2 ticks), the grid is moved by that
     *  offset (counted, VPMS_INV_CLOCK_STEP). Default 0.02 s; 2 ticks..1 s. */
    double clock_step_confirm_s;
    /** A filter whose position aiding (NS for IMU1, DS for IMU2) has been
     *  gated without an accepted update for this long is reset from NS + DS:
     *  position, velocity (IMU1: and attitude from the NS), its navigation
     *  covariance block back to cfg.init. Default 2 s; 0.1..60. */
    double recovery_gate_s;
    /** NS step: the NS position innovations of both filters gated and equal
     *  (within 5 sigma + 0.1 m) for this long (at least 2 NS periods: a
     *  single NS spike is held for one) move both mechanisations by their
     *  mean, as one reset (the relative outputs are not touched). Must be
     *  below recovery_gate_s. Default 0.5 s; 0.1..60. */
    double ns_step_confirm_s;
    /** Time constant of the running mean and variance of each IMU's samples:
     *  a coasted tick uses the mean, and the filter's navigation covariance
     *  grows by the variance over the coast. Default 1 s; 0.01..100. */
    double coast_mean_tau_s;
    /** The DS update older than this: VPMS_INV_DS_STALE. Default 0.5 s;
     *  0.01..60. */
    double ds_max_age_s;
    /** After every degraded condition ends, the outputs stay flagged
     *  VPMS_INV_SETTLING for this long. Default 2 s; 0..60. */
    double settle_s;
    /** A position update (accepted or gated) with a scalar NIS above this
     *  flags its epoch VPMS_INV_SUSPECT (the filter and the measurement
     *  disagree: one of them is wrong). Default 9 (3 sigma); 1..gate_nis. */
    double suspect_nis;
} vpms_integrity_config_t;

/** Initial navigation uncertainty of each IMU (eqs. 7.7, 7.8). */
typedef struct {
    double theta_sigma_rad;
    double du_sigma_mps;
    double dr_sigma_m;
} vpms_init_sigma_t;

/* ---- configuration -------------------------------------------------------- */

typedef struct {
    int64_t t0_us;               /**< time stamp of tick 0 */
    uint32_t imu_rate_hz;        /**< mechanisation tick rate; default 1000 */
    uint32_t filter_divisor;     /**< Kalman updates every N ticks; default 10 (100 Hz) */
    uint32_t ds_rate_hz;         /**< default 100; its period must be a whole number
                                      of filter periods (DS is used at Kalman epochs) */
    uint32_t ns_rate_hz;         /**< nominal NS rate, default 10 (validated only: an NS
                                      sample is used while younger than ns.max_age_s) */
    uint32_t phi_order;          /**< series order N of eq. 7.4; default 3; 1..6 */
    /** Split scheduling (vpms_tick + vpms_epoch): the epoch captured at tick k
     *  is applied at tick k + D, the filter task's deadline: D =
     *  epoch_apply_ticks in 1..filter_divisor, or 0 (default) for
     *  filter_divisor / 2, at least 1. Unused by vpms_step, which applies each
     *  epoch at its own tick. */
    uint32_t epoch_apply_ticks;
    /** The outputs' covariance (disp/vel sigma, dispvel_cov, acc sigma) is
     *  recomputed every this many filter epochs (default 10: 10 Hz at the
     *  default rates; it costs about a fifth of an epoch); 1..1000. The filter
     *  reports are refreshed at every epoch. */
    uint32_t output_cov_divisor;
    vpms_correction_t correction;/**< default closed loop (eq. 8.1) */
    int use_imu1;                /**< 1 (default): IMU1 + its filter; 0: NS is the base */
    double r_k1_ns_m[3];         /**< stored vector O->O1 in NS axes (m) */
    double gate_nis;             /**< per-scalar chi-square(1) gate; default 25 (5 sigma) */
    double hp_corner_hz;         /**< dynamic-displacement high-pass corner; default 0.1 */
    vpms_imu_spec_t imu[VPMS_N_IMU];
    vpms_ds_spec_t ds;
    vpms_ns_spec_t ns;
    vpms_init_sigma_t init[VPMS_N_IMU];
    vpms_integrity_config_t integrity;
} vpms_config_t;

/** Fill cfg with the documented defaults (the paper's section 8 figures). */
void vpms_config_default(vpms_config_t *cfg);

/**
 * Check a configuration.
 * @param bad_field  if not NULL, receives the name of the first bad field
 *                   (a static string) or NULL when the configuration is valid.
 * @return VPMS_OK, VPMS_E_NULL (cfg NULL), VPMS_E_CONFIG (a field is bad).
 */
vpms_status_t vpms_config_validate(const vpms_config_t *cfg, const char **bad_field);

/* ---- health and output ---------------------------------------------------- */

typedef struct {
    uint32_t accepted;
    uint32_t rejected_nonfinite;
    uint32_t rejected_range;     /**< out of range; for the DS also: its update could
                                      not be processed (the step's status says why) */
    uint32_t rejected_time;      /**< out of order or duplicate time stamp */
    uint32_t rejected_late;      /**< arrived after its tick was processed (not for the
                                      NS: it is held and extrapolated by its time stamp) */
    uint32_t rejected_gate;      /**< failed the innovation gate (DS, NS attitude); for the
                                      DS also: no NS within ns.max_age_s to form the
                                      measurement with (counted, not hidden) */
    uint32_t rejected_full;      /**< queue full */
    uint32_t missing;            /**< tick/epoch with no sample: coasted */
    uint32_t rejected_stuck;     /**< IMU: bit-identical repeat (integrity.stuck_count) */
} vpms_sensor_health_t;

/** Why the vibration outputs are not valid (vpms_output_t.integrity; 0 = valid). */
enum {
    VPMS_INV_COAST_IMU1 = 1u << 0,  /**< IMU1 sample missing, non-finite or stuck this tick: coasting */
    VPMS_INV_COAST_IMU2 = 1u << 1,  /**< IMU2 likewise */
    VPMS_INV_STUCK = 1u << 2,       /**< an IMU repeats bit-identical samples */
    VPMS_INV_STOPPED = 1u << 3,     /**< a filter has stopped (vpms_step returns VPMS_E_NOT_POSDEF) */
    VPMS_INV_RESET = 1u << 4,       /**< a filter reset or an NS step within settle_s */
    VPMS_INV_NO_BASE = 1u << 5,     /**< no base (no IMU1 and no usable NS) */
    VPMS_INV_CLOCK_STEP = 1u << 6,  /**< the tick grid was re-synchronised within settle_s, or
                                         samples are being rejected for their time stamps */
    VPMS_INV_DS_STALE = 1u << 7,    /**< no accepted DS update for integrity.ds_max_age_s */
    VPMS_INV_GATED = 1u << 8,       /**< a filter's position aiding gated 10 epochs in a row */
    VPMS_INV_NS_STALE = 1u << 9,    /**< no usable NS sample (older than ns.max_age_s) */
    VPMS_INV_SETTLING = 1u << 10,   /**< one of the above ended less than settle_s ago */
    VPMS_INV_SUSPECT = 1u << 11     /**< the last position update of a filter had a scalar NIS
                                         above integrity.suspect_nis (this epoch only: not
                                         followed by SETTLING) */
};

/** Fault-handling counters (since vpms_init). */
typedef struct {
    uint32_t resets[VPMS_N_IMU]; /**< recoveries of filter i from NS + DS (gate timeout) */
    uint32_t ns_steps;           /**< lasting NS position steps followed (one reset of both) */
    uint32_t clock_steps;        /**< tick-grid re-synchronisations */
    uint32_t coasted_ticks[VPMS_N_IMU]; /**< ticks mechanised without a valid sample */
} vpms_integrity_counters_t;

typedef struct {
    double gyro_sys_rad_s[3], gyro_sys_sigma[3];
    double acc_sys_mps2[3], acc_sys_sigma[3];
    double gyro_stoc_rad_s[3], acc_stoc_mps2[3];
    double gyro_scale[3], acc_scale[3];
    double extra_sys_m[3], extra_sys_sigma[3]; /**< DS bias (IMU2) or R_K1 error (IMU1) */
    double innovation_m[3];      /**< last position innovations (decorrelated units: m) */
    double nis[3];               /**< last normalised innovation squared, per scalar */
    double pos_sigma_m[3], vel_sigma_mps[3], theta_sigma_rad[3]; /**< ECS */
    /** INS position error estimate, ECS (m): open loop, the whole error of the
     *  uncorrected mechanisation; closed loop, the last correction fed back. */
    double ins_pos_err_m[3];
} vpms_filter_report_t;

/** Scheduling of the filter epochs (split mode: vpms_tick + vpms_epoch). */
typedef struct {
    uint32_t epochs_applied;     /**< epochs whose corrections were applied */
    uint32_t epochs_late;        /**< not done by their hand-off tick: applied at the
                                      first tick after (outputs then depend on timing) */
    uint32_t epochs_skipped;     /**< epoch ticks at which the previous epoch was still
                                      in hand: no capture, the interval joins the next */
} vpms_sched_health_t;

typedef struct {
    int64_t t_us;                /**< time of the tick */
    uint64_t tick;
    int filter_updated;          /**< 1 when a Kalman epoch's correction was applied at
                                      this tick (vpms_step: the epoch ticks) */
    /* eq. 8.2, IMU1 axes (body1): */
    double disp_body1_m[3];      /**< R_K2O: O1->O2 */
    double vel_body1_mps[3];
    double acc_body1_mps2[3];
    double dyn_disp_body1_m[3];  /**< disp through the causal high-pass */
    double disp_sigma_m[3];
    double vel_sigma_mps[3];
    double acc_sigma_mps2[3];
    double dispvel_cov[6][6];    /**< covariance of (disp, vel), body1 */
    /* Beyond the paper (issue 12): the motion of the tip as seen from the
     * airframe, i.e. the derivatives of disp_body1_m in IMU1's rotating axes
     * (w1 = IMU1's rate relative to ECS, body1; w1' its backward difference
     * over one tick): vel_rel = vel_body1 - w1 x disp,
     * acc_rel = acc_body1 - w1' x disp - 2 w1 x vel_body1 + w1 x (w1 x disp).
     * Eq. 8.2's vel/acc are ECS derivatives seen in IMU1 axes; they differ
     * from these whenever the fuselage rotates (vibration, a turn). */
    double vel_rel_body1_mps[3];
    double acc_rel_body1_mps2[3];
    double vel_rel_sigma_mps[3];  /**< vel_sigma with the gyro white noise x |disp| */
    double acc_rel_sigma_mps2[3]; /**< acc_sigma with the differenced gyro noise x |disp| */
    vpms_filter_report_t filter[VPMS_N_IMU];
    vpms_sensor_health_t health[VPMS_N_SENSORS];
    vpms_sched_health_t sched;
    /** Integrity of this tick's vibration outputs: 0 = valid, else the
     *  VPMS_INV_* reasons. Use the outputs only while valid: the rule kept is
     *  that a valid output's error stays within 5 of its own sigmas on every
     *  axis (and its sigmas are honest also while invalid). */
    uint32_t integrity;
    int valid;                   /**< integrity == 0 */
    double ds_age_s;             /**< time since the last accepted DS update (since t0 if none) */
    vpms_integrity_counters_t counters;
    /** Modal figures of the attached tracker (vpms_attach_modal), copied at
     *  every tick from its last solve; modal.attached = 0 (numbers NaN) when
     *  none is attached. */
    vpms_modal_output_t modal;
} vpms_output_t;

/* ---- the system ----------------------------------------------------------- */

/** Bytes vpms_t reserves for the private system state: the filters, the
 *  mechanisations, the epoch hand-off and scratch and the fault-handling state (~46 KiB) plus the sample
 *  queues (272 B per slot) and IMU1's attitude history (72 B per tick,
 *  VPMS_ATT_HIST).
 *  src/sys_init.c checks at compile time that the private state fits and that the
 *  reserve is not more than 4 KiB too large. */
#define VPMS_SYSTEM_BYTES_OF(qlen, hist) (48128u + 272u * (unsigned)(qlen) + 72u * (unsigned)(hist))
#define VPMS_SYSTEM_BYTES VPMS_SYSTEM_BYTES_OF(VPMS_QUEUE_LEN, VPMS_ATT_HIST)

/** Opaque, caller-allocated system state (FreeRTOS StaticTask_t style). */
typedef struct {
    union {
        double align_d;
        int64_t align_i;
        unsigned char bytes[VPMS_SYSTEM_BYTES];
    } opaque;
} vpms_t;

/**
 * Initialise the system (through the macro below: first the ABI check,
 * VPMS_E_ABI). Validates cfg and both initial states first and
 * writes nothing on failure (init1 may be NULL when cfg->use_imu1 is 0).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (vpms_config_validate fails);
 *         VPMS_E_NONFINITE (NaN/Inf in an initial state); VPMS_E_RANGE (an
 *         initial attitude that is not a proper rotation, or a position
 *         outside the gravity model's domain).
 */
vpms_status_t(vpms_init)(vpms_t *sys, const vpms_config_t *cfg, const vpms_nav_init_t *init1,
                         const vpms_nav_init_t *init2);

/**
 * vpms_init with the caller's ABI check (what the vpms_init macro calls):
 * abi_tag and sys_size must be the library's VPMS_ABI_TAG and sizeof(vpms_t).
 * Checked first, before any pointer is looked at.
 * @return VPMS_E_ABI on a mismatch (nothing written, not even inside *sys);
 *         else as vpms_init.
 */
vpms_status_t vpms_init_abi(vpms_t *sys, const vpms_config_t *cfg, const vpms_nav_init_t *init1,
                            const vpms_nav_init_t *init2, uint64_t abi_tag, size_t sys_size);

/** vpms_init as called by applications: checked against the options this
 *  translation unit was compiled with (version.h). Call (vpms_init)(...) to
 *  bypass the check (not recommended). */
#define vpms_init(sys, cfg, init1, init2) \
    vpms_init_abi((sys), (cfg), (init1), (init2), VPMS_ABI_TAG, sizeof(vpms_t))

/**
 * Queue a sample. Samples of one sensor must come in increasing time order.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE or VPMS_E_RANGE (bad values);
 *         VPMS_E_TIME (not after the previous sample of this sensor, older
 *         than the tick already processed, or stamped more than
 *         integrity.time_lead_max_s ahead of the next tick, for an IMU at most
 *         VPMS_QUEUE_LEN / 2 ticks); VPMS_E_FULL (queue full). vpms_push_imu:
 *         VPMS_E_RANGE also for a stuck sample (integrity.stuck_count).
 *         A rejected sample may re-synchronise the tick grid (clock step,
 *         integrity.clock_step_confirm_s).
 *         Every rejection is counted in the sensor's health.
 *         vpms_push_imu also returns VPMS_E_RANGE for a bad `which` and
 *         VPMS_E_STATE for IMU1 when cfg.use_imu1 is 0 (not counted: no such
 *         sensor), or when the system is not initialised.
 */
vpms_status_t vpms_push_imu(vpms_t *sys, int which, const vpms_imu_sample_t *s);
vpms_status_t vpms_push_ds(vpms_t *sys, const vpms_ds_sample_t *s);
vpms_status_t vpms_push_ns(vpms_t *sys, const vpms_ns_sample_t *s);

/**
 * Run one fixed tick: mechanisation of both IMUs with this tick's samples
 * (a missing, non-finite or stuck one is counted and the tick coasts on the
 * running mean of that IMU's recent samples, the filter's covariance growing
 * by what that can be wrong by), and every
 * filter_divisor ticks the Kalman time update, the DS/NS measurement updates
 * and the correction. Fills out (may be NULL).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_STATE (not initialised);
 *         VPMS_E_NOT_POSDEF on every tick once a filter has stopped: its
 *         covariance failed its check, or a time update or a correction could
 *         not be made; the system keeps running on the mechanisation. Else the
 *         first error of this tick's steps (e.g. VPMS_E_RANGE from a correction
 *         beyond the mechanisation's limits), the filter having been stopped.
 *
 * The status says whether the step could run, not whether its outputs can be
 * used: firmware uses the vibration outputs only while out->valid (then each
 * displacement error is within 5 of its sigmas), and reads out->integrity
 * (VPMS_INV_*) for why not, out->ds_age_s and out->counters for the faults
 * handled (resets, NS steps, clock steps). Coasting, recoveries and clock
 * re-synchronisation happen inside; VPMS_E_NOT_POSDEF (a stopped filter)
 * needs vpms_init again.
 */
vpms_status_t vpms_step(vpms_t *sys, vpms_output_t *out);

/**
 * Split scheduling for firmware, in two contexts of one core:
 *  - vpms_tick, the 1 kHz context (e.g. the IMU interrupt): what vpms_step
 *    does except the filter epoch. At an epoch tick it captures the epoch's
 *    inputs (a few kB of copies); it applies a finished epoch's corrections at
 *    tick k + cfg.epoch_apply_ticks; it never waits.
 *  - vpms_epoch, a lower-priority task: runs the captured epoch (time update,
 *    measurement updates, output covariance) on the copies, then an attached
 *    modal tracker's due solve; preempting it with vpms_tick is safe. Call it
 *    at least once per filter period; it returns at once when nothing is
 *    pending.
 * Outputs are deterministic (the same for any preemption pattern) as long as
 * each epoch finishes before its hand-off tick; else sched.epochs_late counts
 * it. Closed loop only (VPMS_E_CONFIG for open loop). Do not mix with vpms_step
 * on one object.
 * @return vpms_tick: as vpms_step. vpms_epoch: VPMS_OK; VPMS_E_NULL;
 *         VPMS_E_STATE (not initialised); VPMS_E_CONFIG (open loop).
 *         A failed step inside the epoch is reported by the vpms_tick that
 *         applies it.
 */
vpms_status_t vpms_tick(vpms_t *sys, vpms_output_t *out);
vpms_status_t vpms_epoch(vpms_t *sys);

/**
 * Attach a modal tracker (modal.h, flutter monitoring), or detach with trk
 * NULL. The tracker is caller-owned static memory outside vpms_t (it is
 * ~33 KB; it may live in another RAM bank than the system); vpms_t keeps a
 * pointer. Once attached, every tick feeds it the tick's dyn_disp_body1_m
 * while the output is valid (invalid ticks are skipped and counted in
 * out.modal.n_skipped), and copies its last solve into out.modal (attached,
 * n_valid, warn, per mode frequency, damping, sigmas, trend; `fresh` at the
 * tick a new solve appears). The solve (~0.4 M instructions every
 * solve_every decimated samples) runs at the end of vpms_step's tick, or in
 * vpms_epoch with split scheduling (the filter task, after its epoch; the
 * tracker's solve_in_push must then be 0, else the tick runs it).
 * vpms_init detaches. Attach and detach only while neither vpms_tick nor
 * vpms_epoch runs. The tracker's configuration is the caller's (rate_hz must
 * be cfg.imu_rate_hz).
 * @return VPMS_OK; VPMS_E_NULL (sys); VPMS_E_STATE (sys not initialised, or
 *         trk not through vpms_modal_init); VPMS_E_CONFIG (trk's rate_hz is
 *         not the system's tick rate). Nothing changes on failure.
 */
vpms_status_t vpms_attach_modal(vpms_t *sys, vpms_modal_t *trk);

/** Time stamp (us) of the next tick vpms_step will process. */
int64_t vpms_next_tick_us(const vpms_t *sys);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_VPMS_H */
