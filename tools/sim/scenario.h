/**
 * @file scenario.h
 * @brief Host-side scenario of issue 5: an aircraft parked with engines
 *        running, wing-tip vibration, and every sensor the library reads
 *        (two IMUs, the displacement sensor, the navigation system), with the
 *        error models of the paper (eqs. 5.1, 6.1) and the truth of the
 *        outputs (eq. 8.2).
 *
 * Geometry (ACS = X forward, Y up, Z right wing; "base" = the rigid aircraft):
 *   O  : NS point, fixed on the Earth at the site, attitude A_base.
 *   O1 : IMU1 on the fuselage, r_o1_body from O (default (0,0,1.1) m), small
 *        fuselage vibration.
 *   O2 : IMU2 at the wing tip, r_o2_body from O (default (0,0,9.6) m), with
 *        harmonic bending/torsion modes plus a random-phase multisine whose
 *        amplitudes follow a 2nd-order shaping filter (all closed form, so
 *        rates and specific forces are exact: tools/sim/traj.h).
 *
 * Determinism: everything follows from (preset, seed). Independent streams
 * (xoshiro256**, test/support/rng.h) are derived from the seed for: the
 * per-run constants (biases, scale factors, vibration phases, initial
 * alignment errors, NS and IS systematic errors), IMU1 noise, IMU2 noise, DS
 * noise and NS noise, so one sensor's sample sequence does not depend on the
 * order in which sensors are read.
 *
 * Calling order: sensor samples of one sensor must be requested at strictly
 * increasing times on that sensor's grid (the Markov processes advance by the
 * time elapsed); the truth (sim_truth_tick) once per tick, increasing.
 */
#ifndef VPMS_SIM_SCENARIO_H
#define VPMS_SIM_SCENARIO_H

#include <stdint.h>

#include "vpms/hpf.h"
#include "vpms/vpms.h"
#include "sim/traj.h"
#include "sim/flight.h"
#include "sim/rng.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- presets ---------------------------------------------------------- */

/** One harmonic vibration mode: the same phase for its displacement and its
 *  rotation (a mode shape), phase drawn per run. */
typedef struct {
    double freq_hz;
    double lin_amp_m[3];      /**< displacement amplitude, base ACS */
    double ang_amp_rad[3];    /**< rotation-vector amplitude, base ACS */
} sim_mode_t;

/** Vibration of one IMU point: harmonic modes + band-limited random motion. */
typedef struct {
    unsigned n_modes;
    sim_mode_t modes[4];
    double rand_lin_rms_m[3];   /**< RMS of the random displacement, per axis */
    double rand_ang_rms_rad[3]; /**< RMS of the random rotation, per axis */
    double shape_f0_hz;         /**< shaping filter w0^2/(s^2 + 2 zeta w0 s + w0^2) */
    double shape_zeta;
    double band_lo_hz, band_hi_hz; /**< multisine frequencies drawn in this band */
} sim_vib_t;

/** Rigid fuselage vibration, fuselage axes, carried by the NS point O and
 *  everything mounted on the airframe (NS, IMU1, IMU2 together): harmonic
 *  terms (phase drawn per run) plus a broadband random-phase multisine with a
 *  flat spectrum in [bb_lo_hz, bb_hi_hz]. All zero: a still fuselage. */
typedef struct {
    unsigned n_sines;           /**< used entries of sines[] (<= 4) */
    sim_mode_t sines[4];        /**< amplitudes (not RMS), rotation about O */
    double bb_lin_rms_m[3];     /**< broadband translation RMS per axis, m */
    double bb_rot_rms_rad[3];   /**< broadband rotation RMS per axis, rad */
    double bb_lo_hz, bb_hi_hz;  /**< band of the broadband components, Hz */
    unsigned bb_terms;          /**< components (<= SIM_FUS_BB_MAX) */
} sim_fus_vib_t;

#define SIM_FUS_BB_MAX 16u

/** One damped wing mode driven by turbulence (in-flight preset): the
 *  stationary response of x'' + 2 zeta w x' + w^2 x = white noise, realised as
 *  a random-phase multisine whose frequencies are stratified draws from the
 *  response spectrum |H(f)|^2 on [0.2, 5] f_n (equal power per component), so
 *  the motion is closed form (exact rates and specific forces). lin/rot are
 *  RMS per axis (same modal coordinate, so one phase per component). */
typedef struct {
    double freq_hz, zeta;
    double lin_rms_m[3], rot_rms_rad[3];
} sim_wing_mode_t;

#define SIM_WING_MODES 3
#define SIM_WING_COMP 12u   /* components per mode */

typedef struct {
    unsigned n_modes;
    sim_wing_mode_t mode[SIM_WING_MODES];
    double qs_m_per_g;      /**< quasi-static tip deflection (ACS Y) per (n - 1), m */
    double qs_rad_per_g;    /**< tip slope about ACS X per (n - 1), rad (tip up: < 0) */
} sim_wing_t;


/**
 * A scenario preset: every figure of the simulation, with its unit. The IMU,
 * DS and NS error figures are used both to generate the errors and as the
 * filter's specification (sim_scenario_config), so the filter is matched.
 */
typedef struct {
    const char *name;
    const char *doc;            /**< one-line description */
    uint32_t imu_rate_hz, filter_divisor, ds_rate_hz, ns_rate_hz;
    vpms_imu_spec_t imu;        /**< both IMUs (vpms.h documents each unit) */
    vpms_ds_spec_t ds;
    vpms_ns_spec_t ns;          /**< filter-side NS figures (white noise, IS, virtual) */
    double ns_pos_sys_sigma_m;  /**< NS position systematic error, per ECS axis, 1 sigma */
    double ns_vel_sys_sigma_mps;/**< NS velocity systematic error, per ECS axis, 1 sigma */
    double ns_att_sys_sigma_rad;/**< NS attitude systematic error, per axis, 1 sigma */
    vpms_init_sigma_t init;     /**< initial alignment errors, both IMUs, 1 sigma per axis */
    double lat_deg, lon_deg, h_m;
    double heading_deg, pitch_deg, roll_deg;
    double r_o1_body_m[3], r_o2_body_m[3];
    sim_vib_t vib_imu1, vib_imu2;
    /* ---- beyond the parked aircraft (issue 12); all zero = as before ---- */
    sim_fus_vib_t fus;          /**< rigid fuselage vibration (NS, IMU1, IMU2) */
    sim_mode_t flex;            /**< extra harmonic flex of IMU1 relative to the NS
                                     (freq 0: none), fuselage axes, phase per run */
    uint32_t ns_pos_rate_hz;    /**< NS position fix rate (divides ns_rate_hz; 0 =
                                     every sample). Between fixes the NS reports the
                                     last fix moved on with the velocity of its
                                     instant (dead reckoning, as an NS output) */
    int64_t ns_latency_us;      /**< NS delivery delay after its time stamp, us */
    double ns_jitter_us;        /**< NS time-stamp error sigma (us, Gaussian,
                                     clipped at 3 sigma): content at the grid time,
                                     stamp = grid + jitter */
    const struct sim_flight *flight; /**< in-flight trajectory of the aircraft
                                     frame, or NULL: parked at the site */
    sim_wing_t wing;            /**< turbulence-driven modes of IMU2 (added to
                                     vib_imu2) and its quasi-static deflection
                                     with the flight's load factor (n_modes 0, qs 0:
                                     none) */
} sim_preset_t;

/** The built-in presets, "paper" first. Table documented in scenario.c. */
extern const sim_preset_t sim_preset_paper;
extern const sim_preset_t sim_preset_tactical;
extern const sim_preset_t sim_preset_flight;

/** Look a preset up by name. @return NULL when unknown. */
const sim_preset_t *sim_preset_find(const char *name);

/* ---- scenario state --------------------------------------------------- */

/** Sensor errors of one IMU for one run (eq. 5.1), sensor axes. */
typedef struct {
    double gyro_sys[3], acc_sys[3];          /**< rad/s, m/s^2 (constant) */
    double gyro_dk[3][3], acc_dk[3][3];      /**< scale+misalignment, states.h convention */
    double gyro_stoc[3], acc_stoc[3];        /**< Markov, current value */
    double gyro_wn_sigma, acc_wn_sigma;      /**< per-sample sigma at the IMU rate */
    int64_t t_last_us;                       /**< time of the last sample, or INT64_MIN */
    rng_t rng;
} sim_imu_err_t;

/** DS errors for one run (eq. 6.1), NS axes. */
typedef struct {
    double sys[3];                           /**< m */
    double dk[3][3];                         /**< scale+misalignment (all six) */
    double stoc[3];                          /**< Markov, current value, m */
    int64_t t_last_us;
    rng_t rng;
} sim_ds_err_t;

typedef struct {
    double pos_sys_ecef[3];                  /**< m */
    double vel_sys_ecef[3];                  /**< m/s */
    double att_err[3][3];                    /**< exp(K_delta): A_meas = att_err A_base */
    int64_t t_last_us;
    rng_t rng;
} sim_ns_err_t;

/** Truth at one tick (eq. 8.2 with the TRUE IMU1 attitude), body1 axes. */
typedef struct {
    int64_t t_us;
    double disp_body1_m[3];
    double vel_body1_mps[3];
    double acc_body1_mps2[3];
    double dyn_disp_body1_m[3];   /**< disp through the same high-pass as the core */
    double r_k1_ns_m[3];          /**< true O -> O1, NS axes */
    double r_k2_ns_m[3];          /**< true O1 -> O2, NS axes (what the DS measures) */
    /** Airframe-relative rate and acceleration of R = disp_body1_m: the
     *  derivatives in IMU1's rotating axes (w1 = IMU1's rate relative to ECS):
     *  vel_rel = A1^T (U2 - U1) - w1 x R = vel_body1 - w1 x R,
     *  acc_rel = acc_body1 - w1' x R - 2 w1 x vel_body1 + w1 x (w1 x R)
     *  (i.e. acc_body1 = acc_rel + w1' x R + 2 w1 x vel_rel + w1 x (w1 x R):
     *  Euler, Coriolis, centripetal). */
    double vel_rel_body1_mps[3];
    double acc_rel_body1_mps2[3];
} sim_truth_t;

/** Frames of sim_motion: the two IMUs, then the fuselage at O (NS). */
#define SIM_FUS 2
#define SIM_N_FRAMES 3

typedef struct {
    const sim_preset_t *preset;
    uint64_t seed;
    double r_o_ecef[3];           /**< NS point O */
    double a_base[3][3];          /**< base ACS -> ECS (= NS attitude) */
    vpms_traj_t traj[VPMS_N_IMU]; /**< IMU points: ECS-rooted when the fuselage
                                       is still, else relative to it */
    vpms_traj_t traj_fus;         /**< fuselage frame at O (NS point and axes) */
    int fus_moving;               /**< the fuselage moves (vibration or flight) */
    sim_flight_state_t flight;    /**< in flight: the aircraft frame's evaluator */
    sim_imu_err_t imu_err[VPMS_N_IMU];
    sim_ds_err_t ds_err;
    sim_ns_err_t ns_err;
    double r_k1_stored_ns_m[3];   /**< IS value given to the filter: nominal + error */
    vpms_nav_init_t nav_init[VPMS_N_IMU]; /**< alignment with its errors */
    vpms_hp2_t hp;                /**< truth dynamic displacement */
    double hp_rate_hz;
    /* one-entry cache per trajectory (IMU, DS and truth ask for the same t) */
    int64_t cache_t_us[SIM_N_FRAMES];
    vpms_traj_sample_t cache[SIM_N_FRAMES];
    double ns_fix_r_ecef[3], ns_fix_u_ecef[3]; /**< last NS position fix (with errors) */
    int64_t ns_fix_t_us;
} sim_scenario_t;

/**
 * Build one run: site, trajectories, all per-run constants, initial alignment.
 * @param hp_corner_hz, hp_rate_hz  the dynamic-displacement high-pass (must
 *        be the core's: corner cfg.hp_corner_hz, run at the tick rate).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_RANGE / VPMS_E_FULL from the
 *         trajectory or the high-pass (a bad preset).
 */
vpms_status_t sim_scenario_init(sim_scenario_t *sc, const sim_preset_t *preset,
                                uint64_t seed, double hp_corner_hz, double hp_rate_hz);

/** Fill cfg for this run: vpms_config_default, then the preset's rates and
 *  sensor specifications, the stored R_K1 (with its IS error), correction. */
void sim_scenario_config(const sim_scenario_t *sc, vpms_correction_t correction,
                         vpms_config_t *cfg);

/** Exact motion of IMU `which` (VPMS_IMU1, VPMS_IMU2) or of the fuselage
 *  frame at O (SIM_FUS: the NS point and axes) at t (cached).
 *  @return as vpms_traj_eval. */
vpms_status_t sim_motion(sim_scenario_t *sc, int which, int64_t t_us,
                         const vpms_traj_sample_t **m);

/** IMU sample at t_us with its errors. t_us must increase per IMU. */
vpms_status_t sim_imu_sample(sim_scenario_t *sc, int which, int64_t t_us,
                             vpms_imu_sample_t *s);
/** DS sample: true O1->O2 in NS axes + eq. 6.1 errors. */
vpms_status_t sim_ds_sample(sim_scenario_t *sc, int64_t t_us, vpms_ds_sample_t *s);
/** NS sample: O's position/velocity with systematic + white errors, attitude. */
vpms_status_t sim_ns_sample(sim_scenario_t *sc, int64_t t_us, vpms_ns_sample_t *s);

/** Truth of the outputs at a tick; advances the truth high-pass, so call
 *  exactly once per tick, in order. */
vpms_status_t sim_truth_tick(sim_scenario_t *sc, int64_t t_us, sim_truth_t *tr);

/** Truth without touching the high-pass (dyn_disp_body1_m set to 0). */
vpms_status_t sim_truth_eval(sim_scenario_t *sc, int64_t t_us, sim_truth_t *tr);

/**
 * One run's set-up, as every driver (sim_run, the LCM and CAN tools and their
 * offline references) does it: sim_scenario_init with the high-pass at the
 * tick rate, sim_scenario_config, the corner, validation, vpms_init with the
 * scenario's alignment.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (configuration rejected);
 *         the status of sim_scenario_init or vpms_init.
 */
vpms_status_t sim_scenario_setup(sim_scenario_t *sc, const sim_preset_t *preset, uint64_t seed,
                                 double hp_corner_hz, vpms_correction_t correction,
                                 vpms_config_t *cfg, vpms_t *sys);

/** Stream seed for run `run` of a Monte Carlo started at `seed` (seed + run). */
uint64_t sim_run_seed(uint64_t seed, unsigned run);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_SIM_SCENARIO_H */
