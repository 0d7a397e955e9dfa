/* Scenario of issue 5: presets, truth, sensor errors (eqs. 5.1, 6.1). */
#include "sim/scenario.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "vpms/vmath.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)
#define DEG_PER_H (DEG / 3600.0)
#define G0 9.80665
/* terms of one IMU point's vibration (modes + multisine), fixed so that the
 * draws of a seed do not depend on VPMS_TRAJ_MAX_TERMS */
#define SIM_VIB_TERMS 8u

/*
 * ======================= Preset "paper" (section 8) =======================
 *
 * Figure                         value             unit / interpretation
 * ---------------------------------------------------------------------------
 * IMU rate / filter rate         1000 / 100        Hz (filter every 10 ticks)
 * DS rate / NS rate              100 / 10          Hz
 * gyro systematic                0.3               deg/h, 1 sigma per axis, drawn
 *                                                  once per run (constant)
 * gyro white noise               0.3 deg/h per sample at 1000 Hz
 *                                = density 0.3/sqrt(1000) deg/h/sqrt(Hz)
 *                                = 4.6e-8 rad/s/sqrt(Hz)   (INTERPRETED)
 * gyro Markov                    0.03 deg/h sigma, tau 300 s  (not in paper)
 * acc systematic                 0.001 m/s^2, 1 sigma per axis, per run
 * acc white noise                0.001 m/s^2 per sample at 1000 Hz
 *                                = density 3.16e-5 m/s^2/sqrt(Hz) (INTERPRETED)
 * acc Markov                     1e-4 m/s^2 sigma, tau 300 s   (not in paper)
 * gyro scale factor              1e-4 (100 ppm), 1 sigma      (not in paper)
 * acc scale factor               1e-5 (10 ppm), 1 sigma       (not in paper; see
 *                                below why it must be this small)
 * gyro/acc misalignment          1e-4 rad, 1 sigma            (not in paper)
 * DS systematic                  0.02 m, 1 sigma per NS axis, per run
 * DS white noise                 0.02 m per sample at 100 Hz
 * DS Markov                      0.002 m sigma, tau 10 s      (not in paper)
 * DS scale / misalignment        1e-4 / 1e-4 rad              (not in paper)
 * NS position systematic         20 m, 1 sigma per ECS axis, per run
 * NS velocity systematic         0.1 m/s, 1 sigma per ECS axis, per run
 * NS position white              0.01 m per sample at 10 Hz   (not in paper)
 * NS attitude error              0 (the paper's NS is "high-precision")
 * IS (stored R_K1) systematic    0.002 m, 1 sigma per axis    (not in paper: a
 *                                surveyed 1.1 m lever arm)
 * initial alignment              1e-2 rad, 0.05 m/s, 10 m, 1 sigma per ECS
 *                                axis, independent for IMU1 and IMU2
 * geometry                       O->O1 (0,0,1.1) m, O->O2 (0,0,9.6) m (ACS)
 * site                           55.97 N, 37.41 E, 190 m; heading 65 deg,
 *                                pitch 0.8 deg, roll -0.3 deg
 *
 * The paper's "systematic errors ... and their standard deviations of the
 * random components ... of the order of 0.3 deg/h, 0.001 m/s^2" is read as:
 * the bias sigma and the per-sample sigma of the white noise at the IMU rate.
 * This is the library's vpms_config_default reading too. The paper gives no
 * Markov figures, correlation times, scale factors or misalignments; the
 * values above are ours, chosen so that the paper's own results are
 * reachable at all: a Markov part as large as the bias (tau 100 s) cannot be
 * told from it within 300 s, and parked, the vertical accelerometer reads g,
 * so its bias and g times its scale error are observed as one sum: the
 * paper's 3e-4 m/s^2 vertical bias estimate needs g * sigma_scale << 3e-4,
 * i.e. a scale error of ~10 ppm (100 ppm leaves ~5e-4; the tactical preset
 * shows that case).
 *
 * Wing-tip vibration (IMU2), base ACS axes, amplitude (not RMS):
 *   mode 1  1.6 Hz  first bending   lin (4, 45, 1) mm, rot (-0.45, 0, 0) deg
 *   mode 2  4.1 Hz  first torsion   lin (2, 8, 0) mm,  rot (0, 0.2, 2.0) deg
 *   mode 3  7.3 Hz  second bending  lin (1, 6, 0) mm,  rot (-0.5, 0, 0.3) deg
 *   random  band 0.5-12 Hz, shaped by a 2nd-order filter (f0 3 Hz, zeta 0.3),
 *           RMS lin (3, 8, 0.5) mm, rot (0.2, 0.1, 0.5) deg
 *   -> peak about 0.065-0.08 m vertical and about 3.5 deg (paper: "in the
 *      orders of 0.065 m and 3.5 deg").
 * Fuselage (IMU1): modes 3.2 Hz lin (0.2, 0.5, 0.1) mm rot (0.01, 0.005,
 *   0.02) deg and 12 Hz lin 0.1 mm rot 0.005 deg; random RMS 0.1 mm, 0.005 deg.
 * Phases of every mode and every multisine component, the multisine
 * frequencies and the axis signs are drawn per run.
 *
 * ======================= Preset "tactical" =================================
 * Same scenario, the IMUs replaced by datasheet-like tactical-grade MEMS:
 * gyro ARW 0.15 deg/sqrt(h) = 4.36e-5 rad/s/sqrt(Hz) (density);
 * gyro in-run bias 0.5 deg/h -> Markov sigma 0.5 deg/h, tau 100 s;
 * gyro turn-on (systematic) 1 deg/h (INTERPRETED: datasheets give in-run
 * stability; the residual turn-on bias after calibration is taken as 2x);
 * acc VRW 0.07 m/s/sqrt(h) = 1.17e-3 m/s^2/sqrt(Hz) (density);
 * acc in-run bias 0.05 mg = 4.9e-4 m/s^2 -> Markov sigma, tau 100 s;
 * acc systematic 0.2 mg = 1.96e-3 m/s^2 (INTERPRETED, as above);
 * scale factor 3e-4, misalignment 3e-4 rad (calibrated unit).
 */

#define PAPER_IMU_SPEC                                                       \
    {                                                                        \
        .gyro_bias_sigma_rad_s = 0.3 * DEG_PER_H,                            \
        .gyro_arw_rad_s_rthz = 0.3 * DEG_PER_H / 31.62277660168379332,       \
        .gyro_markov_sigma_rad_s = 0.03 * DEG_PER_H,                         \
        .gyro_markov_tau_s = 300.0,                                          \
        .gyro_scale_sigma = 1e-4,                                            \
        .gyro_mis_sigma_rad = 1e-4,                                          \
        .acc_bias_sigma_mps2 = 1e-3,                                         \
        .acc_vrw_mps2_rthz = 1e-3 / 31.62277660168379332,                    \
        .acc_markov_sigma_mps2 = 1e-4,                                       \
        .acc_markov_tau_s = 300.0,                                           \
        .acc_scale_sigma = 1e-5,                                             \
        .acc_mis_sigma_rad = 1e-4,                                           \
        .max_rate_rad_s = 2000.0 * DEG,                                      \
        .max_specific_force_mps2 = 16.0 * G0,                                \
    }

#define TACTICAL_IMU_SPEC                                                    \
    {                                                                        \
        .gyro_bias_sigma_rad_s = 1.0 * DEG_PER_H,                            \
        .gyro_arw_rad_s_rthz = 0.15 * DEG / 60.0,                            \
        .gyro_markov_sigma_rad_s = 0.5 * DEG_PER_H,                          \
        .gyro_markov_tau_s = 100.0,                                          \
        .gyro_scale_sigma = 3e-4,                                            \
        .gyro_mis_sigma_rad = 3e-4,                                          \
        .acc_bias_sigma_mps2 = 0.2e-3 * G0,                                  \
        .acc_vrw_mps2_rthz = 0.07 / 60.0,                                    \
        .acc_markov_sigma_mps2 = 0.05e-3 * G0,                               \
        .acc_markov_tau_s = 100.0,                                           \
        .acc_scale_sigma = 3e-4,                                             \
        .acc_mis_sigma_rad = 3e-4,                                           \
        .max_rate_rad_s = 2000.0 * DEG,                                      \
        .max_specific_force_mps2 = 16.0 * G0,                                \
    }

#define COMMON_DS                                                            \
    {                                                                        \
        .bias_sigma_m = 0.02, .white_sigma_m = 0.02, .markov_sigma_m = 0.002, \
        .markov_tau_s = 10.0, .scale_sigma = 1e-4, .mis_sigma_rad = 1e-4,    \
        .max_range_m = 50.0,                                                 \
    }
#define COMMON_NS                                                            \
    {                                                                        \
        .position_sigma_m = 0.01, .lever_sigma_m = 0.002, .virtual_sigma_m = 0.01, \
        .max_age_s = 0.5, .attitude_sigma_rad = 5e-4,                        \
        .attitude_carry = 3, .att_lever_sigma_rad = 0.0,                     \
    }

#define VIB_IMU2                                                             \
    {                                                                        \
        3u,                                                                  \
        {{1.6, {0.004, 0.045, 0.001}, {-0.45 * DEG, 0.0, 0.0}},              \
         {4.1, {0.002, 0.008, 0.0}, {0.0, 0.2 * DEG, 2.0 * DEG}},            \
         {7.3, {0.001, 0.006, 0.0}, {-0.5 * DEG, 0.0, 0.3 * DEG}},           \
         {0.0, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}}},                           \
        {0.003, 0.008, 0.0005}, {0.2 * DEG, 0.1 * DEG, 0.5 * DEG},           \
        3.0, 0.3, 0.5, 12.0                                                  \
    }

#define VIB_IMU1                                                             \
    {                                                                        \
        2u,                                                                  \
        {{3.2, {0.0002, 0.0005, 0.0001}, {0.01 * DEG, 0.005 * DEG, 0.02 * DEG}}, \
         {12.0, {0.0001, 0.0001, 0.0001}, {0.005 * DEG, 0.005 * DEG, 0.005 * DEG}}, \
         {0.0, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}},                            \
         {0.0, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}}},                           \
        {0.0001, 0.0001, 0.0001}, {0.005 * DEG, 0.005 * DEG, 0.005 * DEG},   \
        5.0, 0.3, 0.5, 20.0                                                  \
    }

/* Everything but the IMUs: the DS and NS, NS systematic errors (20 m, 0.1 m/s,
 * attitude 0), initial alignment, site and attitude, geometry, vibration. Both
 * presets share it: "same scenario, the IMUs replaced". */
#define SCENARIO_COMMON                                                      \
    COMMON_DS, COMMON_NS, 20.0, 0.1, 0.0, {1e-2, 0.05, 10.0},                \
        55.97, 37.41, 190.0, 65.0, 0.8, -0.3,                                \
        {0.0, 0.0, 1.1}, {0.0, 0.0, 9.6}, VIB_IMU1, VIB_IMU2

#define Z3 {0.0, 0.0, 0.0}
#define NO_MODE {0.0, Z3, Z3}
/* the issue-12 fields of a parked preset: still fuselage, no extra flex, NS
 * position with every sample, no latency or jitter, parked */
#define PARKED_EXTRA                                                         \
    {0u, {NO_MODE, NO_MODE, NO_MODE, NO_MODE}, Z3, Z3, 0.0, 0.0, 0u},        \
        NO_MODE, 0u, 0, 0.0, NULL,                                           \
        {0u, {{0.0, 0.0, Z3, Z3}, {0.0, 0.0, Z3, Z3}, {0.0, 0.0, Z3, Z3}}, 0.0, 0.0}

const sim_preset_t sim_preset_paper = {
    "paper",
    "paper section 8: 0.3 deg/h, 0.001 m/s^2, DS 0.02 m, NS 20 m / 0.1 m/s",
    1000u, 10u, 100u, 10u,
    PAPER_IMU_SPEC,
    SCENARIO_COMMON,
    PARKED_EXTRA,
};

const sim_preset_t sim_preset_tactical = {
    "tactical",
    "tactical MEMS: ARW 0.15 deg/rt-h, 0.5 deg/h in-run, VRW 0.07 m/s/rt-h, 0.05 mg",
    1000u, 10u, 100u, 10u,
    TACTICAL_IMU_SPEC,
    SCENARIO_COMMON,
    PARKED_EXTRA,
};

/*
 * ======================= Preset "flight" (issue 12) ========================
 * Cruise at 200 m/s, 10 km, from the paper's site, heading 65 deg; script
 * (sim_flight_default): 30 deg banked turn right 40-80 s, 2 g pull-up 110 s
 * (6 s, then a 1.5 g-less push-over of 10.5 s), 360 deg roll 150-158 s, 30 deg
 * turn left 180-220 s, roll back 250-258 s; quiet from 258 s (the statistics
 * window, last 50 s, is straight flight after the manoeuvres).
 * Wing (IMU2): the paper's harmonic modes off; turbulence-driven damped modes
 * first bending 2.5 Hz zeta 2 % (RMS lin (2, 15, 0.5) mm, rot 0.15 deg about X),
 * torsion 6 Hz zeta 3 % (lin 3 mm Y, rot 0.5 deg about Z), second bending 8 Hz
 * zeta 2 % (lin 2 mm Y, rot 0.1 deg X); quasi-static tip deflection 0.10 m per
 * g of load factor change (slope -0.014 rad/g about X).
 * Fuselage: broadband 0.5-30 Hz RMS 0.005 deg, 0.1 mm (rigid, NS and IMUs).
 * NS: 50 Hz attitude, 10 Hz position fixes, 20 ms latency. DS, IMUs, NS
 * errors, IMU1 flex: as "paper".
 */
const sim_flight_t sim_flight_default = {
    55.97, 37.41, 10000.0, 65.0, 200.0, 5u,
    {{SIM_MAN_TURN, 40.0, 40.0, 4.0, 30.0 * DEG},
     {SIM_MAN_PULLUP, 110.0, 6.0, 1.5, 2.0},
     {SIM_MAN_ROLL, 150.0, 8.0, 0.0, 2.0 * PI},
     {SIM_MAN_TURN, 180.0, 40.0, 4.0, -30.0 * DEG},
     {SIM_MAN_ROLL, 250.0, 8.0, 0.0, -2.0 * PI}},
};

#define VIB_IMU2_FLIGHT                                                      \
    {0u, {NO_MODE, NO_MODE, NO_MODE, NO_MODE}, Z3, Z3, 3.0, 0.3, 0.5, 12.0}

const sim_preset_t sim_preset_flight = {
    "flight",
    "in flight: 200 m/s at 10 km, turns, 2 g pull-up, rolls, turbulence-driven wing modes",
    1000u, 10u, 100u, 50u,
    PAPER_IMU_SPEC,
    COMMON_DS, COMMON_NS, 20.0, 0.1, 0.0, {1e-2, 0.05, 10.0},
    55.97, 37.41, 10000.0, 65.0, 0.0, 0.0,
    {0.0, 0.0, 1.1}, {0.0, 0.0, 9.6}, VIB_IMU1, VIB_IMU2_FLIGHT,
    {0u, {NO_MODE, NO_MODE, NO_MODE, NO_MODE}, {1e-4, 1e-4, 1e-4},
     {0.005 * DEG, 0.005 * DEG, 0.005 * DEG}, 0.5, 30.0, SIM_FUS_BB_MAX},
    NO_MODE, 10u, 20000, 0.0, &sim_flight_default,
    {3u,
     {{2.5, 0.02, {0.002, 0.015, 0.0005}, {0.15 * DEG, 0.0, 0.0}},
      {6.0, 0.03, {0.0, 0.003, 0.0}, {0.0, 0.0, 0.5 * DEG}},
      {8.0, 0.02, {0.0, 0.002, 0.0}, {0.1 * DEG, 0.0, 0.0}}},
     0.10, -0.014},
};

const sim_preset_t *sim_preset_find(const char *name)
{
    if (name == NULL) {
        return NULL;
    }
    if (strcmp(name, sim_preset_paper.name) == 0) {
        return &sim_preset_paper;
    }
    if (strcmp(name, sim_preset_tactical.name) == 0) {
        return &sim_preset_tactical;
    }
    if (strcmp(name, sim_preset_flight.name) == 0) {
        return &sim_preset_flight;
    }
    return NULL;
}

vpms_status_t sim_scenario_setup(sim_scenario_t *sc, const sim_preset_t *preset, uint64_t seed,
                                 double hp_corner_hz, vpms_correction_t correction,
                                 vpms_config_t *cfg, vpms_t *sys)
{
    if (sc == NULL || preset == NULL || cfg == NULL || sys == NULL) {
        return VPMS_E_NULL;
    }
    vpms_status_t st = sim_scenario_init(sc, preset, seed, hp_corner_hz, (double)preset->imu_rate_hz);
    if (st != VPMS_OK) {
        return st;
    }
    sim_scenario_config(sc, correction, cfg);
    cfg->hp_corner_hz = hp_corner_hz;
    if (vpms_config_validate(cfg, NULL) != VPMS_OK) {
        return VPMS_E_CONFIG;
    }
    return vpms_init(sys, cfg, &sc->nav_init[VPMS_IMU1], &sc->nav_init[VPMS_IMU2]);
}

uint64_t sim_run_seed(uint64_t seed, unsigned run)
{
    return seed + (uint64_t)run;
}

/* Independent stream `id` of a run seed (splitmix-style mixing of the pair). */
static void stream_seed(rng_t *r, uint64_t seed, uint64_t id)
{
    uint64_t z = seed * 0x9E3779B97F4A7C15ULL + (id + 1u) * 0xD1B54A32D192ED03ULL;
    z = (z ^ (z >> 31)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 29)) * 0x94D049BB133111EBULL;
    rng_seed(r, z ^ (z >> 32));
}

enum {
    STREAM_SETUP = 0, STREAM_IMU1 = 1, STREAM_IMU2 = 2, STREAM_DS = 3, STREAM_NS = 4,
    STREAM_FUS = 5 /* fuselage vibration, flex (issue 12): the older draws stay */
};

static void normal3(rng_t *r, double sigma, double out[3])
{
    for (int i = 0; i < 3; ++i) {
        out[i] = sigma * rng_normal(r);
    }
}

/* dK of states.h: diagonal scale, off-diagonal misalignment. full = 0 keeps
 * only T_xy, T_zx, T_zy (accelerometer triad defines the axes). */
static void draw_dk(rng_t *r, double scale_sigma, double mis_sigma, int full, double dk[3][3])
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            dk[i][j] = 0.0;
        }
    }
    for (int i = 0; i < 3; ++i) {
        dk[i][i] = scale_sigma * rng_normal(r);
    }
    if (full) {
        /* gyro order T_xy, T_xz, T_yx, T_yz, T_zx, T_zy */
        dk[0][1] = mis_sigma * rng_normal(r);
        dk[0][2] = mis_sigma * rng_normal(r);
        dk[1][0] = mis_sigma * rng_normal(r);
        dk[1][2] = mis_sigma * rng_normal(r);
        dk[2][0] = mis_sigma * rng_normal(r);
        dk[2][1] = mis_sigma * rng_normal(r);
    } else {
        dk[0][1] = mis_sigma * rng_normal(r);
        dk[2][0] = mis_sigma * rng_normal(r);
        dk[2][1] = mis_sigma * rng_normal(r);
    }
}

/* |shaping filter|^2 at f: w0^4 / ((w0^2 - w^2)^2 + (2 zeta w0 w)^2). */
static double shape_gain2(double f, double f0, double zeta)
{
    const double r = f / f0;
    const double a = 1.0 - r * r, b = 2.0 * zeta * r;
    return 1.0 / (a * a + b * b);
}

/* Random-phase multisine: n components with frequencies drawn log-uniformly in
 * the band (one per log-sub-band, so they spread), amplitudes sqrt(2 S df) from
 * the shaping filter, scaled to the requested RMS per axis; one phase per
 * component; each axis gets a random sign so the axes are not all in phase. */
static vpms_status_t add_multisine(vpms_traj_t *tr, rng_t *r, const sim_vib_t *v,
                                   const double rms[3], unsigned n, int rot)
{
    if (n == 0u) {
        return VPMS_OK;
    }
    double f[VPMS_TRAJ_MAX_TERMS], w2[VPMS_TRAJ_MAX_TERMS], ph[VPMS_TRAJ_MAX_TERMS];
    double sign[VPMS_TRAJ_MAX_TERMS][3];
    const double l0 = log(v->band_lo_hz), l1 = log(v->band_hi_hz);
    double sum = 0.0;
    for (unsigned j = 0; j < n; ++j) {
        const double a = l0 + (l1 - l0) * ((double)j + rng_uniform(r)) / (double)n;
        const double b0 = l0 + (l1 - l0) * (double)j / (double)n;
        const double b1 = l0 + (l1 - l0) * (double)(j + 1u) / (double)n;
        f[j] = exp(a);
        /* power of the sub-band it represents: S(f) * width */
        w2[j] = shape_gain2(f[j], v->shape_f0_hz, v->shape_zeta) * (exp(b1) - exp(b0));
        sum += w2[j];
        ph[j] = 2.0 * PI * rng_uniform(r);
        for (int k = 0; k < 3; ++k) {
            sign[j][k] = (rng_uniform(r) < 0.5) ? -1.0 : 1.0;
        }
    }
    for (unsigned j = 0; j < n; ++j) {
        double amp[3];
        for (int k = 0; k < 3; ++k) {
            /* sum_j amp_j^2 / 2 = rms^2 */
            amp[k] = sign[j][k] * rms[k] * sqrt(2.0 * w2[j] / sum);
        }
        vpms_status_t st = rot ? vpms_traj_add_rot(tr, amp, f[j], ph[j])
                               : vpms_traj_add_pos(tr, amp, f[j], ph[j]);
        if (st != VPMS_OK) {
            return st;
        }
    }
    return VPMS_OK;
}

/* Trajectory of an IMU point at r_body (O -> point, fuselage axes). rooted:
 * the fuselage is still, the point is ECS-rooted as before issue 12 (R0 =
 * O + A_base r_body, axes A_base); else it is relative to the fuselage frame
 * at O (offset r_body, axes = fuselage axes). */
static vpms_status_t build_traj(vpms_traj_t *tr, rng_t *r, const double r_o_ecef[3],
                                const double a_base[3][3], const double r_body[3],
                                const sim_vib_t *v, int rooted)
{
    double off[3], r0[3], eye[3][3];
    vpms_status_t st;
    if (rooted) {
        vpms_m3_mul_v(a_base, r_body, off);
        vpms_v3_add(r_o_ecef, off, r0);
        st = vpms_traj_init(tr, r0, a_base);
    } else {
        vpms_m3_identity(eye);
        st = vpms_traj_init(tr, r_body, (const double (*)[3])eye);
    }
    if (st != VPMS_OK) {
        return st;
    }
    if (v->n_modes > 4u) {
        return VPMS_E_RANGE;
    }
    for (unsigned m = 0; m < v->n_modes; ++m) {
        const double ph = 2.0 * PI * rng_uniform(r);
        st = vpms_traj_add_pos(tr, v->modes[m].lin_amp_m, v->modes[m].freq_hz, ph);
        if (st == VPMS_OK) {
            st = vpms_traj_add_rot(tr, v->modes[m].ang_amp_rad, v->modes[m].freq_hz, ph);
        }
        if (st != VPMS_OK) {
            return st;
        }
    }
    /* the rest of the term budget goes to the random motion */
    const unsigned n_rand = SIM_VIB_TERMS - v->n_modes;
    st = add_multisine(tr, r, v, v->rand_lin_rms_m, n_rand, 0);
    if (st == VPMS_OK) {
        st = add_multisine(tr, r, v, v->rand_ang_rms_rad, n_rand, 1);
    }
    return st;
}

/* Flat-spectrum multisine: n components, one per equal sub-band of [lo, hi]
 * (frequency uniform within it), random phase and per-axis sign, amplitude
 * sqrt(2/n) rms so that sum amp^2/2 = rms^2 per axis. */
static vpms_status_t add_broadband(vpms_traj_t *tr, rng_t *r, const double rms[3], double lo,
                                   double hi, unsigned n, int rot)
{
    for (unsigned j = 0; j < n; ++j) {
        const double f = lo + (hi - lo) * ((double)j + rng_uniform(r)) / (double)n;
        const double ph = 2.0 * PI * rng_uniform(r);
        double amp[3];
        for (int k = 0; k < 3; ++k) {
            const double sg = (rng_uniform(r) < 0.5) ? -1.0 : 1.0;
            amp[k] = sg * rms[k] * sqrt(2.0 / (double)n);
        }
        vpms_status_t st = rot ? vpms_traj_add_rot(tr, amp, f, ph) : vpms_traj_add_pos(tr, amp, f, ph);
        if (st != VPMS_OK) {
            return st;
        }
    }
    return VPMS_OK;
}

/* |H(f)|^2 of a damped mode, f in units of f_n */
static double mode_gain2(double r, double zeta)
{
    const double a = 1.0 - r * r, b = 2.0 * zeta * r;
    return 1.0 / (a * a + b * b);
}

/* Turbulence-driven wing modes as stratified multisines (sim_wing_mode_t). */
static vpms_status_t add_wing_modes(vpms_traj_t *tr, rng_t *r, const sim_wing_t *w)
{
    enum { NG = 4000 };
    static double cdf[NG + 1];
    const double l0 = log(0.2), l1 = log(5.0);
    if (w->n_modes > SIM_WING_MODES) {
        return VPMS_E_RANGE;
    }
    for (unsigned m = 0; m < w->n_modes; ++m) {
        const sim_wing_mode_t *md = &w->mode[m];
        if (!(md->freq_hz > 0.0 && md->zeta > 0.0 && md->zeta < 1.0)) {
            return VPMS_E_RANGE;
        }
        /* CDF of |H|^2 df on a log grid (trapezoid in f) */
        cdf[0] = 0.0;
        for (int i = 1; i <= NG; ++i) {
            const double fa = exp(l0 + (l1 - l0) * (double)(i - 1) / NG);
            const double fb = exp(l0 + (l1 - l0) * (double)i / NG);
            cdf[i] = cdf[i - 1] +
                     0.5 * (mode_gain2(fa, md->zeta) + mode_gain2(fb, md->zeta)) * (fb - fa);
        }
        for (unsigned j = 0; j < SIM_WING_COMP; ++j) {
            const double target = cdf[NG] * ((double)j + rng_uniform(r)) / (double)SIM_WING_COMP;
            int i = 1;
            while (i < NG && cdf[i] < target) {
                ++i;
            }
            const double fa = exp(l0 + (l1 - l0) * (double)(i - 1) / NG);
            const double fb = exp(l0 + (l1 - l0) * (double)i / NG);
            const double u = (target - cdf[i - 1]) / (cdf[i] - cdf[i - 1]);
            const double f = md->freq_hz * (fa + u * (fb - fa));
            const double ph = 2.0 * PI * rng_uniform(r);
            const double sg = (rng_uniform(r) < 0.5) ? -1.0 : 1.0;
            double al[3], ar[3];
            for (int k = 0; k < 3; ++k) {
                al[k] = sg * md->lin_rms_m[k] * sqrt(2.0 / (double)SIM_WING_COMP);
                ar[k] = sg * md->rot_rms_rad[k] * sqrt(2.0 / (double)SIM_WING_COMP);
            }
            vpms_status_t st = vpms_traj_add_pos(tr, al, f, ph);
            if (st == VPMS_OK) {
                st = vpms_traj_add_rot(tr, ar, f, ph);
            }
            if (st != VPMS_OK) {
                return st;
            }
        }
    }
    return VPMS_OK;
}

static int fus_has_motion(const sim_fus_vib_t *fv)
{
    double s = 0.0;
    for (int k = 0; k < 3; ++k) {
        s += fabs(fv->bb_lin_rms_m[k]) + fabs(fv->bb_rot_rms_rad[k]);
    }
    return fv->n_sines > 0u || (fv->bb_terms > 0u && s > 0.0);
}

/* The fuselage frame at O: rooted at the site (parked) or relative to the
 * flight frame; rigid vibration terms from the fuselage stream. */
static vpms_status_t build_fus(sim_scenario_t *sc, rng_t *r)
{
    const sim_preset_t *p = sc->preset;
    const sim_fus_vib_t *fv = &p->fus;
    vpms_status_t st;
    if (p->flight != NULL) {
        const double zero[3] = {0.0, 0.0, 0.0};
        double eye[3][3];
        vpms_m3_identity(eye);
        st = vpms_traj_init(&sc->traj_fus, zero, (const double (*)[3])eye);
    } else {
        st = vpms_traj_init(&sc->traj_fus, sc->r_o_ecef, (const double (*)[3])sc->a_base);
    }
    if (st != VPMS_OK) {
        return st;
    }
    if (fv->n_sines > 4u || fv->bb_terms > SIM_FUS_BB_MAX ||
        (fv->bb_terms > 0u && !(fv->bb_lo_hz > 0.0 && fv->bb_hi_hz > fv->bb_lo_hz))) {
        return VPMS_E_RANGE;
    }
    for (unsigned m = 0; m < fv->n_sines; ++m) {
        const double ph = 2.0 * PI * rng_uniform(r);
        st = vpms_traj_add_pos(&sc->traj_fus, fv->sines[m].lin_amp_m, fv->sines[m].freq_hz, ph);
        if (st == VPMS_OK) {
            st = vpms_traj_add_rot(&sc->traj_fus, fv->sines[m].ang_amp_rad, fv->sines[m].freq_hz, ph);
        }
        if (st != VPMS_OK) {
            return st;
        }
    }
    if (fv->bb_terms > 0u) {
        st = add_broadband(&sc->traj_fus, r, fv->bb_lin_rms_m, fv->bb_lo_hz, fv->bb_hi_hz,
                           fv->bb_terms, 0);
        if (st == VPMS_OK) {
            st = add_broadband(&sc->traj_fus, r, fv->bb_rot_rms_rad, fv->bb_lo_hz, fv->bb_hi_hz,
                               fv->bb_terms, 1);
        }
    }
    return st;
}

static void imu_err_init(sim_imu_err_t *e, rng_t *setup, const vpms_imu_spec_t *s,
                         double rate_hz, uint64_t seed, uint64_t stream)
{
    normal3(setup, s->gyro_bias_sigma_rad_s, e->gyro_sys);
    normal3(setup, s->acc_bias_sigma_mps2, e->acc_sys);
    draw_dk(setup, s->gyro_scale_sigma, s->gyro_mis_sigma_rad, 1, e->gyro_dk);
    draw_dk(setup, s->acc_scale_sigma, s->acc_mis_sigma_rad, 0, e->acc_dk);
    /* Markov starts in its stationary distribution */
    normal3(setup, s->gyro_markov_sigma_rad_s, e->gyro_stoc);
    normal3(setup, s->acc_markov_sigma_mps2, e->acc_stoc);
    e->gyro_wn_sigma = s->gyro_arw_rad_s_rthz * sqrt(rate_hz);
    e->acc_wn_sigma = s->acc_vrw_mps2_rthz * sqrt(rate_hz);
    e->t_last_us = INT64_MIN;
    stream_seed(&e->rng, seed, stream);
}

/* Exact discrete first-order Markov step over dt: x <- e^{-dt/tau} x +
 * sigma sqrt(1 - e^{-2 dt/tau}) w. */
static double markov_step(double x, double sigma, double tau, double dt, rng_t *r)
{
    const double phi = exp(-dt / tau);
    return phi * x + sigma * sqrt(1.0 - phi * phi) * rng_normal(r);
}

vpms_status_t sim_scenario_init(sim_scenario_t *sc, const sim_preset_t *p, uint64_t seed,
                                double hp_corner_hz, double hp_rate_hz)
{
    if (sc == NULL || p == NULL) {
        return VPMS_E_NULL;
    }
    memset(sc, 0, sizeof *sc);
    sc->preset = p;
    sc->seed = seed;
    vpms_status_t st = vpms_traj_base_from_geodetic(p->lat_deg * DEG, p->lon_deg * DEG, p->h_m,
                                                    p->heading_deg * DEG, p->pitch_deg * DEG,
                                                    p->roll_deg * DEG, sc->r_o_ecef, sc->a_base);
    if (st != VPMS_OK) {
        return st;
    }
    rng_t setup;
    stream_seed(&setup, seed, STREAM_SETUP);
    for (int i = 0; i < SIM_N_FRAMES; ++i) {
        sc->cache_t_us[i] = INT64_MIN;
    }
    sc->fus_moving = (p->flight != NULL) || fus_has_motion(&p->fus);
    if (p->flight != NULL) {
        st = sim_flight_init(&sc->flight, p->flight);
        if (st != VPMS_OK) {
            return st;
        }
    }
    const int rooted = !sc->fus_moving;
    /* Draw order is fixed: trajectories, IMU errors, DS, NS, IS, alignment. */
    st = build_traj(&sc->traj[VPMS_IMU1], &setup, sc->r_o_ecef, sc->a_base, p->r_o1_body_m,
                    &p->vib_imu1, rooted);
    if (st != VPMS_OK) {
        return st;
    }
    st = build_traj(&sc->traj[VPMS_IMU2], &setup, sc->r_o_ecef, sc->a_base, p->r_o2_body_m,
                    &p->vib_imu2, rooted);
    if (st != VPMS_OK) {
        return st;
    }
    {
        rng_t fr;
        stream_seed(&fr, seed, STREAM_FUS);
        st = build_fus(sc, &fr);
        if (st == VPMS_OK) {
            st = add_wing_modes(&sc->traj[VPMS_IMU2], &fr, &p->wing);
        }
        if (st == VPMS_OK && p->flex.freq_hz > 0.0) {
            /* extra IMU1 flex relative to the NS, fuselage axes (= base axes when rooted) */
            double amp_l[3], amp_r[3];
            const double ph = 2.0 * PI * rng_uniform(&fr);
            vpms_v3_copy(p->flex.lin_amp_m, amp_l);
            vpms_v3_copy(p->flex.ang_amp_rad, amp_r);
            st = vpms_traj_add_pos(&sc->traj[VPMS_IMU1], amp_l, p->flex.freq_hz, ph);
            if (st == VPMS_OK) {
                st = vpms_traj_add_rot(&sc->traj[VPMS_IMU1], amp_r, p->flex.freq_hz, ph);
            }
        }
        if (st != VPMS_OK) {
            return st;
        }
    }
    imu_err_init(&sc->imu_err[VPMS_IMU1], &setup, &p->imu, (double)p->imu_rate_hz, seed,
                 STREAM_IMU1);
    imu_err_init(&sc->imu_err[VPMS_IMU2], &setup, &p->imu, (double)p->imu_rate_hz, seed,
                 STREAM_IMU2);

    normal3(&setup, p->ds.bias_sigma_m, sc->ds_err.sys);
    draw_dk(&setup, p->ds.scale_sigma, p->ds.mis_sigma_rad, 1, sc->ds_err.dk);
    normal3(&setup, p->ds.markov_sigma_m, sc->ds_err.stoc);
    sc->ds_err.t_last_us = INT64_MIN;
    stream_seed(&sc->ds_err.rng, seed, STREAM_DS);

    normal3(&setup, p->ns_pos_sys_sigma_m, sc->ns_err.pos_sys_ecef);
    normal3(&setup, p->ns_vel_sys_sigma_mps, sc->ns_err.vel_sys_ecef);
    double d[3];
    normal3(&setup, p->ns_att_sys_sigma_rad, d);
    vpms_m3_exp(d, sc->ns_err.att_err);
    sc->ns_err.t_last_us = INT64_MIN;
    stream_seed(&sc->ns_err.rng, seed, STREAM_NS);

    double is_err[3];
    normal3(&setup, p->ns.lever_sigma_m, is_err);
    vpms_v3_add(p->r_o1_body_m, is_err, sc->r_k1_stored_ns_m);

    sc->ns_fix_t_us = INT64_MIN;
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        const vpms_traj_sample_t *mp;
        st = sim_motion(sc, i, 0, &mp);
        if (st != VPMS_OK) {
            return st;
        }
        const vpms_traj_sample_t m0 = *mp;
        double dr[3], du[3], th[3], rot[3][3];
        normal3(&setup, p->init.dr_sigma_m, dr);
        normal3(&setup, p->init.du_sigma_mps, du);
        normal3(&setup, p->init.theta_sigma_rad, th);
        vpms_v3_add(m0.r_ecef, dr, sc->nav_init[i].r_ecef_m);
        vpms_v3_add(m0.u_ecef, du, sc->nav_init[i].u_ecef_mps);
        /* computed attitude = exp(K_theta) * true, theta a small ECS rotation */
        vpms_m3_exp(th, rot);
        vpms_m3_mul(rot, m0.a_body_to_ecef, sc->nav_init[i].a_body_to_ecef);
    }
    sc->hp_rate_hz = hp_rate_hz;
    return vpms_hp2_init(&sc->hp, hp_corner_hz, hp_rate_hz);
}

void sim_scenario_config(const sim_scenario_t *sc, vpms_correction_t correction,
                         vpms_config_t *cfg)
{
    if (sc == NULL || cfg == NULL) {
        return;
    }
    const sim_preset_t *p = sc->preset;
    vpms_config_default(cfg);
    cfg->t0_us = 0;
    cfg->imu_rate_hz = p->imu_rate_hz;
    cfg->filter_divisor = p->filter_divisor;
    cfg->ds_rate_hz = p->ds_rate_hz;
    cfg->ns_rate_hz = p->ns_rate_hz;
    cfg->correction = correction;
    cfg->use_imu1 = 1;
    vpms_v3_copy(sc->r_k1_stored_ns_m, cfg->r_k1_ns_m);
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        cfg->imu[i] = p->imu;
        cfg->init[i] = p->init;
    }
    cfg->ds = p->ds;
    cfg->ns = p->ns;
}

/* Tip frame -> deflected tip: offset (0, k (n-1), 0) in tip axes, rotation
 * about the tip's X by s (n-1), with the flight's load-factor model. */
static vpms_status_t qs_deflect(const sim_scenario_t *sc, const vpms_traj_sample_t *tip,
                                double t, vpms_traj_sample_t *out)
{
    const sim_wing_t *w = &sc->preset->wing;
    double n1, dn1, ddn1;
    sim_flight_load(sc->preset->flight, t, &n1, &dn1, &ddn1);
    vpms_traj_rel_t rel;
    memset(&rel, 0, sizeof rel);
    rel.c[1] = w->qs_m_per_g * n1;
    rel.dc[1] = w->qs_m_per_g * dn1;
    rel.ddc[1] = w->qs_m_per_g * ddn1;
    rel.eps[0] = w->qs_rad_per_g * n1;
    vpms_m3_exp(rel.eps, rel.e);
    rel.v[0] = w->qs_rad_per_g * dn1;
    rel.dv[0] = w->qs_rad_per_g * ddn1;
    return vpms_traj_compose(tip, &rel, t, out);
}

vpms_status_t sim_motion(sim_scenario_t *sc, int which, int64_t t_us,
                         const vpms_traj_sample_t **m)
{
    if (sc == NULL || m == NULL) {
        return VPMS_E_NULL;
    }
    if (which < 0 || which >= SIM_N_FRAMES) {
        return VPMS_E_RANGE;
    }
    if (sc->cache_t_us[which] != t_us) {
        const double t = (double)t_us * 1e-6;
        vpms_status_t st;
        if (which == SIM_FUS) {
            if (sc->preset->flight != NULL) {
                vpms_traj_sample_t ac;
                st = sim_flight_eval(&sc->flight, t, &ac);
                if (st == VPMS_OK) {
                    st = vpms_traj_eval_child(&ac, &sc->traj_fus, t, &sc->cache[which]);
                }
            } else {
                st = vpms_traj_eval(&sc->traj_fus, t, &sc->cache[which]);
            }
        } else if (sc->fus_moving) {
            const vpms_traj_sample_t *f;
            st = sim_motion(sc, SIM_FUS, t_us, &f);
            if (st == VPMS_OK && which == VPMS_IMU2 && sc->preset->flight != NULL &&
                (sc->preset->wing.qs_m_per_g != 0.0 || sc->preset->wing.qs_rad_per_g != 0.0)) {
                /* quasi-static deflection with the load factor, at the tip */
                vpms_traj_sample_t tip;
                st = vpms_traj_eval_child(f, &sc->traj[which], t, &tip);
                if (st == VPMS_OK) {
                    st = qs_deflect(sc, &tip, t, &sc->cache[which]);
                }
            } else if (st == VPMS_OK) {
                st = vpms_traj_eval_child(f, &sc->traj[which], t, &sc->cache[which]);
            }
        } else {
            st = vpms_traj_eval(&sc->traj[which], t, &sc->cache[which]);
        }
        if (st != VPMS_OK) {
            sc->cache_t_us[which] = INT64_MIN;
            return st;
        }
        sc->cache_t_us[which] = t_us;
    }
    *m = &sc->cache[which];
    return VPMS_OK;
}

/* y_meas = y + sys + stoc + wn + dK y */
static void corrupt(const double y[3], const double sys[3], const double stoc[3],
                    double wn_sigma, const double dk[3][3], rng_t *r, double out[3])
{
    double dky[3];
    vpms_m3_mul_v(dk, y, dky);
    for (int i = 0; i < 3; ++i) {
        out[i] = y[i] + sys[i] + stoc[i] + wn_sigma * rng_normal(r) + dky[i];
    }
}

vpms_status_t sim_imu_sample(sim_scenario_t *sc, int which, int64_t t_us, vpms_imu_sample_t *s)
{
    if (sc == NULL || s == NULL) {
        return VPMS_E_NULL;
    }
    if (which < 0 || which >= VPMS_N_IMU) {
        return VPMS_E_RANGE;
    }
    sim_imu_err_t *e = &sc->imu_err[which];
    if (e->t_last_us != INT64_MIN && t_us <= e->t_last_us) {
        return VPMS_E_TIME;
    }
    const vpms_traj_sample_t *m;
    vpms_status_t st = sim_motion(sc, which, t_us, &m);
    if (st != VPMS_OK) {
        return st;
    }
    const vpms_imu_spec_t *sp = &sc->preset->imu;
    if (e->t_last_us != INT64_MIN) {
        const double dt = (double)(t_us - e->t_last_us) * 1e-6;
        for (int i = 0; i < 3; ++i) {
            e->gyro_stoc[i] = markov_step(e->gyro_stoc[i], sp->gyro_markov_sigma_rad_s,
                                          sp->gyro_markov_tau_s, dt, &e->rng);
            e->acc_stoc[i] = markov_step(e->acc_stoc[i], sp->acc_markov_sigma_mps2,
                                         sp->acc_markov_tau_s, dt, &e->rng);
        }
    }
    e->t_last_us = t_us;
    s->t_us = t_us;
    corrupt(m->omega_body, e->gyro_sys, e->gyro_stoc, e->gyro_wn_sigma, e->gyro_dk, &e->rng,
            s->w_body_rad_s);
    corrupt(m->n_body, e->acc_sys, e->acc_stoc, e->acc_wn_sigma, e->acc_dk, &e->rng,
            s->f_body_mps2);
    return VPMS_OK;
}

vpms_status_t sim_truth_eval(sim_scenario_t *sc, int64_t t_us, sim_truth_t *tr)
{
    if (sc == NULL || tr == NULL) {
        return VPMS_E_NULL;
    }
    const vpms_traj_sample_t *m1, *m2, *mo;
    vpms_status_t st = sim_motion(sc, VPMS_IMU1, t_us, &m1);
    if (st == VPMS_OK) {
        st = sim_motion(sc, VPMS_IMU2, t_us, &m2);
    }
    if (st == VPMS_OK) {
        st = sim_motion(sc, SIM_FUS, t_us, &mo);
    }
    if (st != VPMS_OK) {
        return st;
    }
    double d[3];
    tr->t_us = t_us;
    /* eq. 8.2 with the true IMU1 attitude */
    vpms_v3_sub(m2->r_ecef, m1->r_ecef, d);
    vpms_m3_tmul_v(m1->a_body_to_ecef, d, tr->disp_body1_m);
    vpms_m3_tmul_v(mo->a_body_to_ecef, d, tr->r_k2_ns_m);
    vpms_v3_sub(m2->u_ecef, m1->u_ecef, d);
    vpms_m3_tmul_v(m1->a_body_to_ecef, d, tr->vel_body1_mps);
    vpms_v3_sub(m2->du_ecef, m1->du_ecef, d);
    vpms_m3_tmul_v(m1->a_body_to_ecef, d, tr->acc_body1_mps2);
    vpms_v3_sub(m1->r_ecef, mo->r_ecef, d);
    vpms_m3_tmul_v(mo->a_body_to_ecef, d, tr->r_k1_ns_m);
    vpms_v3_zero(tr->dyn_disp_body1_m);
    /* airframe-relative rate and acceleration (sim_truth_t) */
    const double *w = m1->omega_rel_body, *dw = m1->domega_rel_body;
    double wr[3], wv[3], dwr[3], wwr[3];
    vpms_v3_cross(w, tr->disp_body1_m, wr);
    vpms_v3_cross(w, tr->vel_body1_mps, wv);
    vpms_v3_cross(dw, tr->disp_body1_m, dwr);
    vpms_v3_cross(w, wr, wwr);
    for (int i = 0; i < 3; ++i) {
        tr->vel_rel_body1_mps[i] = tr->vel_body1_mps[i] - wr[i];
        tr->acc_rel_body1_mps2[i] = tr->acc_body1_mps2[i] - dwr[i] - 2.0 * wv[i] + wwr[i];
    }
    return VPMS_OK;
}

vpms_status_t sim_truth_tick(sim_scenario_t *sc, int64_t t_us, sim_truth_t *tr)
{
    vpms_status_t st = sim_truth_eval(sc, t_us, tr);
    if (st != VPMS_OK) {
        return st;
    }
    return vpms_hp2_step(&sc->hp, tr->disp_body1_m, tr->dyn_disp_body1_m);
}

vpms_status_t sim_ds_sample(sim_scenario_t *sc, int64_t t_us, vpms_ds_sample_t *s)
{
    if (sc == NULL || s == NULL) {
        return VPMS_E_NULL;
    }
    sim_ds_err_t *e = &sc->ds_err;
    if (e->t_last_us != INT64_MIN && t_us <= e->t_last_us) {
        return VPMS_E_TIME;
    }
    sim_truth_t tr;
    vpms_status_t st = sim_truth_eval(sc, t_us, &tr);
    if (st != VPMS_OK) {
        return st;
    }
    const vpms_ds_spec_t *sp = &sc->preset->ds;
    if (e->t_last_us != INT64_MIN) {
        const double dt = (double)(t_us - e->t_last_us) * 1e-6;
        for (int i = 0; i < 3; ++i) {
            e->stoc[i] = markov_step(e->stoc[i], sp->markov_sigma_m, sp->markov_tau_s, dt, &e->rng);
        }
    }
    e->t_last_us = t_us;
    s->t_us = t_us;
    corrupt(tr.r_k2_ns_m, e->sys, e->stoc, sp->white_sigma_m, e->dk, &e->rng, s->r_k2_ns_m);
    return VPMS_OK;
}

vpms_status_t sim_ns_sample(sim_scenario_t *sc, int64_t t_us, vpms_ns_sample_t *s)
{
    if (sc == NULL || s == NULL) {
        return VPMS_E_NULL;
    }
    sim_ns_err_t *e = &sc->ns_err;
    if (e->t_last_us != INT64_MIN && t_us <= e->t_last_us) {
        return VPMS_E_TIME;
    }
    const vpms_traj_sample_t *mo;
    vpms_status_t st = sim_motion(sc, SIM_FUS, t_us, &mo);
    if (st != VPMS_OK) {
        return st;
    }
    const sim_preset_t *p = sc->preset;
    e->t_last_us = t_us;
    const double sig = p->ns.position_sigma_m;
    const int64_t fix_us = (p->ns_pos_rate_hz > 0u) ? (int64_t)(1000000u / p->ns_pos_rate_hz) : 0;
    if (fix_us == 0 || sc->ns_fix_t_us == INT64_MIN || t_us - sc->ns_fix_t_us >= fix_us) {
        /* a new position fix (parked, the still fuselage gives U = 0 as before) */
        for (int i = 0; i < 3; ++i) {
            sc->ns_fix_r_ecef[i] = mo->r_ecef[i] + e->pos_sys_ecef[i] + sig * rng_normal(&e->rng);
            sc->ns_fix_u_ecef[i] = mo->u_ecef[i] + e->vel_sys_ecef[i];
        }
        sc->ns_fix_t_us = t_us;
    }
    const double dt = (double)(t_us - sc->ns_fix_t_us) * 1e-6;
    for (int i = 0; i < 3; ++i) {
        s->r_ecef_m[i] = sc->ns_fix_r_ecef[i] + dt * sc->ns_fix_u_ecef[i];
        s->u_ecef_mps[i] = sc->ns_fix_u_ecef[i];
    }
    vpms_m3_mul(e->att_err, mo->a_body_to_ecef, s->a_ns_to_ecef);
    /* time-stamp error: Gaussian, clipped at 3 sigma (drawn only if enabled,
     * so the NS stream of a run without jitter is unchanged) */
    s->t_us = t_us;
    if (p->ns_jitter_us > 0.0) {
        double j = p->ns_jitter_us * rng_normal(&e->rng);
        const double lim = 3.0 * p->ns_jitter_us;
        j = (j > lim) ? lim : ((j < -lim) ? -lim : j);
        s->t_us = t_us + (int64_t)llround(j);
    }
    return VPMS_OK;
}
