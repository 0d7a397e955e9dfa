/**
 * @file errmodel.h
 * @brief Error models of the two Kalman filters (paper eqs. 5.1, 6.1, 7.1-7.8):
 *        state permutation, linearisation point, continuous F and G, the
 *        structured discrete model of eq. 7.4, Q, P0, measurement rows and the
 *        closed-loop sensor-error estimates of eq. 8.1.
 *
 * ## Conventions (shared with states.h, vmath.h, mech.h)
 * - A = A_O/E maps body (ACS) vectors to ECS. theta is defined by
 *   A_C = (E - K_theta) A_true, K_a = [a x]; dU = U_C - U_true,
 *   dR = R_C - R_true; every sensor reads measured = true + error.
 * - Sensor error of a 3-vector y (eqs. 5.1, 6.1): d = sys + stoc + wn + dK y,
 *   dK as states.h (scale on the diagonal, misalignment T_ij off it).
 * - Continuous model in paper order (eq. 7.3), u = Earth rate (ECS):
 *     theta' = -u x theta - A (dw_sys + dw_stoc + dK_w w + dw_wn)
 *     dU'    = -2 u x dU + A (dn_sys + dn_stoc + dK_n n + dn_wn)
 *              + [(A n) x] theta + Gg dR
 *     dR'    = dU,   stoc' = -mu stoc + sigma sqrt(2 mu) u_f,   constants' = 0.
 *   Gg is the paper's gravity gradient -w0^2 (E - 3 I_R I_R^T), w0^2 = GM/|R|^3.
 *   It ignores J2 and the centrifugal gradient (u0^2 = 5.3e-9 s^-2 against
 *   w0^2 = 1.5e-6 s^-2): about 0.3-0.7 % of that block, which over a 10 ms
 *   filter step changes dU by ~1e-13 m/s per metre of dR. The DS errors enter
 *   only the measurement (eq. 6.1); the lever-arm error IS is a constant.
 *
 * ## Internal state order (the structured UD model of ud.h)
 * ud.h partitions the state as [a (dynamic), m (first-order Markov), b
 * (constants)] with the Markov and constant states that couple into a placed
 * LAST in their blocks. The internal order follows that:
 *   IMU2 (n = 51): a = [theta 0-2, dU 3-5, dR 6-8]
 *                  m = [DS Markov 9-11, gyro Markov 12-14, accel Markov 15-17]
 *                  b = [DS sys 18-20, DS scale 21-23, DS mis 24-29,
 *                       gyro sys 30-32, accel sys 33-35, gyro scale 36-38,
 *                       accel scale 39-41, gyro mis 42-47, accel mis 48-50]
 *   IMU1 (n = 39): a = [theta, dU, dR] 0-8
 *                  m = [gyro Markov 9-11, accel Markov 12-14]
 *                  b = [IS 15-17, gyro sys 18-20, accel sys 21-23, gyro scale
 *                       24-26, accel scale 27-29, gyro mis 30-35, accel mis 36-38]
 * so nx = 9, nm = 9 / 6 with nmc = 6 coupling (gyro, accel Markov), nb = 33 / 24
 * with nbc = 21 coupling (the IMU constants). The DS errors and the lever-arm
 * error enter only the measurement. Misalignments keep the paper's order:
 * gyro and DS T_xy, T_xz, T_yx, T_yz, T_zx, T_zy; accelerometer T_xy, T_zx, T_zy.
 *
 * ## Process-noise inputs
 * Dense G (vpms_em_continuous, paper order): columns
 *   w = [gyro white(3), accel white(3), gyro Markov drive(3), accel Markov
 *        drive(3), (IMU2: DS Markov drive(3))],  q = 15 / 12  (eqs. 7.5, 7.6).
 * White noise enters with gain -A (gyro) and +A (accel) and Q = density^2
 * (vpms.h units); each Markov drive has unit intensity (Q = 1) and gain
 * sigma sqrt(2 mu), so the stationary variance is sigma^2. Q1 = Q / T (eq. 7.4).
 * In the UD model the 6 white noises are the q = 6 columns of gamma_a; each
 * Markov drive is the diagonal pair (markov_gamma, markov_q1).
 *
 * ## Discrete model (eq. 7.4), order N in 1..6
 * With x = [a, m] (the dynamic block of eq. 7.4's structure) and
 * F = [[Fxx, Fxy], [0, 0]], G = [[Gx], [0]]:
 *   Psi   = sum_{i=0}^{N} (Fxx T)^i / (i+1)!     (Horner, structured products)
 *   Phixx = E + Fxx T Psi,  Phixy = T Psi Fxy,  Gammax = T Psi Gx,  Phiyy = E.
 * These are exactly the blocks of sum_{k=0}^{N+1} X^k / k! for the augmented
 * X = [[F, G], [0, 0]] T: Gamma is the paper's Gamma series of order N, and Phi
 * is the paper's Phi series of order N+1 (one order more, at no extra cost:
 * both share Psi). Truncation: the first omitted term is X^{N+2}/(N+2)!.
 * Zeros used: the Markov block of Psi is diagonal and no Markov row depends
 * on a; DS Markov states do not couple into a at all.
 * What the UD model cannot hold: the response of a to a Markov drive within
 * the step (Gamma's a rows of the drive columns, ~ -/+ A g T^2 / 2, kept in
 * vpms_em_disc_t.gamma_a_markov for reference). ud.h's model treats the
 * drive as entering the Markov state only; the neglected cross-covariance per
 * step is ~ g^2 T^2 / 2 against the g^2 T it accompanies.
 * Cost (multiply-adds, both filters; divisions, copies and E not counted):
 *   one Horner step (Fxx T) B, 15 columns (22 per column + 24) : 354
 *   Psi: N such steps                                  : 354 N
 *   Phi_aa, Phi_am = rows a of E + (Fxx T) Psi         : 354
 *   Phi_ab = T Psi_a,{theta,dU} Fxy (3x12 gyro, 3x9 acc) : 567
 *   Gamma_a (white 162), gamma_a_markov (54)           : 216
 *   scaling F by T, the DS Markov diagonal             : ~60
 *   total, N = 3: ~2260 (host: ~19 k instructions per call with the argument
 *   checks, bench_errmodel; N = 6: ~27 k). A dense 66x66 series is ~300 000 per term.
 *
 * ## Linearisation point
 * The system layer feeds vpms_em_accum_add() once per mechanisation step with
 * the corrected attitude, rate, specific force and position; vpms_em_accum_mean()
 * yields the interval means F needs (wing vibration at 2-8 Hz makes A n vary
 * a lot within a 10 ms filter step; the mean is the zero-order-hold value).
 *
 * Memory: every struct here is caller-allocated, fixed size; no heap.
 * Functions check every argument first and return the first failure with all
 * outputs untouched (status.h convention).
 */
#ifndef VPMS_ERRMODEL_H
#define VPMS_ERRMODEL_H

#include <stdint.h>

#include "vpms/opt.h"
#include "vpms/states.h"
#include "vpms/status.h"
#include "vpms/ud.h"
#include "vpms/vpms.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Which filter. */
typedef enum {
    VPMS_EM_IMU1 = 0, /**< 39 states, eq. 7.2 (wing root, lever-arm error IS) */
    VPMS_EM_IMU2 = 1  /**< 51 states, eq. 7.1 (wing tip, DS errors) */
} vpms_em_kind_t;

/* ---- dimensions ------------------------------------------------------------ */

#define VPMS_EM_N_MAX 51   /**< largest n (IMU2) */
#define VPMS_EM_NM_MAX 9   /**< largest Markov block (IMU2) */
#define VPMS_EM_Q_MAX 15   /**< largest number of noise inputs of the dense G (IMU2) */
#define VPMS_EM_ORDER_MIN 1 /**< smallest series order N (eq. 7.4) */
#define VPMS_EM_ORDER_MAX 6 /**< largest series order N */
/** Largest filter step accepted by vpms_em_discretize (s): the truncated
 *  series is meant for |Fxx T| << 1. */
#define VPMS_EM_T_MAX_S 1.0
/** Largest number of samples one accumulator interval may hold. */
#define VPMS_EM_ACCUM_MAX 100000u

#if VPMS_UD_MAX_N < VPMS_EM_N_MAX
#error "VPMS_UD_MAX_N must hold the 51 states of the IMU2 filter"
#endif
#if VPMS_UD_MAX_Q < 6
#error "VPMS_UD_MAX_Q must hold the 6 white noises of the IMU filters"
#endif

/** Internal indices (see the file comment). */
enum {
    VPMS_EM_THETA = 0,        /**< 0-2, both filters */
    VPMS_EM_DU = 3,           /**< 3-5 */
    VPMS_EM_DR = 6,           /**< 6-8 */
    VPMS_EM_NA = 9,           /**< the dynamic (navigation) block a */
    VPMS_EM_NMC = 6,          /**< coupling Markov states (gyro, accel), last in m */
    VPMS_EM_NBC = 21,         /**< coupling constants (IMU errors), last in b */
    VPMS_EM_QW = 6,           /**< white noises into a (gyro, accel) */

    VPMS_EM2_DS_STOC = 9,     /**< IMU2: 9-11 */
    VPMS_EM2_GYRO_STOC = 12,  /**< IMU2: 12-14 */
    VPMS_EM2_ACC_STOC = 15,   /**< IMU2: 15-17 */
    VPMS_EM2_DS_SYS = 18,     /**< IMU2: 18-20 */
    VPMS_EM2_DS_SCALE = 21,   /**< IMU2: 21-23 */
    VPMS_EM2_DS_MIS = 24,     /**< IMU2: 24-29 */
    VPMS_EM2_GYRO_SYS = 30,   /**< IMU2: 30-32 */
    VPMS_EM2_ACC_SYS = 33,    /**< IMU2: 33-35 */
    VPMS_EM2_GYRO_SCALE = 36, /**< IMU2: 36-38 */
    VPMS_EM2_ACC_SCALE = 39,  /**< IMU2: 39-41 */
    VPMS_EM2_GYRO_MIS = 42,   /**< IMU2: 42-47 */
    VPMS_EM2_ACC_MIS = 48,    /**< IMU2: 48-50 */
    VPMS_EM2_NM = 9,
    VPMS_EM2_NB = 33,

    VPMS_EM1_GYRO_STOC = 9,   /**< IMU1: 9-11 */
    VPMS_EM1_ACC_STOC = 12,   /**< IMU1: 12-14 */
    VPMS_EM1_IS = 15,         /**< IMU1: 15-17 */
    VPMS_EM1_GYRO_SYS = 18,   /**< IMU1: 18-20 */
    VPMS_EM1_ACC_SYS = 21,    /**< IMU1: 21-23 */
    VPMS_EM1_GYRO_SCALE = 24, /**< IMU1: 24-26 */
    VPMS_EM1_ACC_SCALE = 27,  /**< IMU1: 27-29 */
    VPMS_EM1_GYRO_MIS = 30,   /**< IMU1: 30-35 */
    VPMS_EM1_ACC_MIS = 36,    /**< IMU1: 36-38 */
    VPMS_EM1_NM = 6,
    VPMS_EM1_NB = 24
};

/** Columns of the dense G (paper order, vpms_em_continuous). */
enum {
    VPMS_EM_W_GYRO = 0,        /**< gyro white noise, rad/s */
    VPMS_EM_W_ACC = 3,         /**< accelerometer white noise, m/s^2 */
    VPMS_EM_W_GYRO_MARKOV = 6, /**< unit drives of the gyro Markov states */
    VPMS_EM_W_ACC_MARKOV = 9,
    VPMS_EM_W_DS_MARKOV = 12,  /**< IMU2 only */
    VPMS_EM1_Q = 12,
    VPMS_EM2_Q = 15
};

/* ---- permutation ---------------------------------------------------------- */

/**
 * @brief Internal index of a paper-order state (states.h, eqs. 7.1, 7.2).
 * @return the internal index in [0, n), or -1 if kind is unknown or
 *         paper_index is outside [0, n).
 */
int vpms_em_internal_index(vpms_em_kind_t kind, int paper_index);

/** @brief Inverse of vpms_em_internal_index; -1 on a bad kind or index. */
int vpms_em_paper_index(vpms_em_kind_t kind, int internal_index);

/* ---- model parameters ------------------------------------------------------ */

/** Constant parameters of one filter's model, built once from the specs. */
typedef struct {
    vpms_em_kind_t kind;
    int n;   /**< 51 / 39 */
    int nm;  /**< Markov states, 9 / 6 */
    int nb;  /**< constants, 33 / 24 */
    int q;   /**< columns of the dense G, 15 / 12 */
    /** Markov damping mu = 1/tau (1/s): gyro 0-2, accel 3-5, DS 6-8 (IMU2). */
    double mu[9];
    /** Markov drive gains sigma sqrt(2 mu): gyro (rad/s/sqrt(s)), accel, DS. */
    double markov_gain[9];
    /** Q, the continuous noise intensities (eqs. 7.5, 7.6), dense-G column
     *  order: density^2 for the white noises (rad^2/s, m^2/s^3), 1 for the
     *  unit Markov drives. */
    double q_cont[VPMS_EM_Q_MAX];
    /** P0 diagonal (eqs. 7.7, 7.8) in internal order, squared SI units. */
    double p0[VPMS_EM_N_MAX];
    /** Per-sample white variance of the position measurement source (m^2):
     *  DS white (IMU2) or the virtual noise (IMU1, eq. 7.6). */
    double meas_var_m2;
    /** Per-sample variance of the NS position (m^2), added to L1 of both filters. */
    double ns_var_m2;
} vpms_em_model_t;

/**
 * @brief Build the model of one filter from the specs (vpms.h units).
 *
 * P0 (internal order): theta, dU, dR from init; gyro/accel systematic, Markov
 * (stationary sigma), scale, misalignment from imu; for IMU2 the DS figures
 * from ds; for IMU1 the lever-arm sigma from ns. Every entry is a square.
 * @param ds  required for IMU2, ignored (may be NULL) for IMU1.
 * @return VPMS_OK; VPMS_E_NULL (m, imu, ns, init, or ds for IMU2);
 *         VPMS_E_CONFIG (unknown kind); VPMS_E_NONFINITE (a used figure is
 *         NaN/Inf); VPMS_E_RANGE (a sigma < 0, or a used Markov tau <= 0).
 */
vpms_status_t vpms_em_model_init(vpms_em_model_t *m, vpms_em_kind_t kind,
                                 const vpms_imu_spec_t *imu, const vpms_ds_spec_t *ds,
                                 const vpms_ns_spec_t *ns, const vpms_init_sigma_t *init);

/* ---- linearisation point -------------------------------------------------- */

/** Interval means at which F is evaluated. */
typedef struct {
    double a_body_to_ecef[3][3]; /**< mean A_O/E */
    double f_ecef_mps2[3];       /**< mean A n (specific force, ECS) */
    /** a_w[i][j] = mean of A[:,i] w_j (ECS vector, rad/s): the F column of the
     *  gyro dK entry (i, j) in the theta rows is -a_w[i][j]. */
    double a_w[3][3][3];
    /** a_f[i][j] = mean of A[:,i] n_j (ECS vector, m/s^2): the F column of the
     *  accel dK entry (i, j) in the dU rows is +a_f[i][j]. */
    double a_f[3][3][3];
    double r_ecef_m[3];          /**< position at the end of the interval */
} vpms_em_lin_t;

/** Running sums over one filter interval (reset after each mean). */
typedef struct {
    uint32_t count;
    double sum_a[3][3];
    double sum_aw[3][3][3];
    double sum_af[3][3][3];
    double r_ecef_m[3];
} vpms_em_accum_t;

/** @brief Empty the accumulator (never fails; a NULL acc is ignored). */
void vpms_em_accum_reset(vpms_em_accum_t *acc);

/**
 * @brief Add one mechanisation step: corrected A_O/E (body -> ECS), body rate
 *        (rad/s, ACS), specific force (m/s^2, ACS), position (m, ECS).
 * Cost: 54 multiply-adds and 9 additions.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE (any input NaN/Inf);
 *         VPMS_E_FULL (VPMS_EM_ACCUM_MAX samples already held).
 */
vpms_status_t vpms_em_accum_add(vpms_em_accum_t *acc, const double a_body_to_ecef[3][3],
                                const double w_body_rad_s[3], const double f_body_mps2[3],
                                const double r_ecef_m[3]);

/**
 * @brief The interval means (equal weights) and the last position.
 *        Does not reset the accumulator.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_EMPTY (no sample added).
 */
vpms_status_t vpms_em_accum_mean(const vpms_em_accum_t *acc, vpms_em_lin_t *lin);

/* ---- continuous model, dense (tests, telemetry) ----------------------------- */

/**
 * @brief F (n x n) and G (n x q) of eq. 7.3 in PAPER order (states.h), at lin.
 * Entries outside n x n / n x q are set to zero.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (m not initialised: bad kind or
 *         sizes); VPMS_E_NONFINITE (lin has NaN/Inf); VPMS_E_RANGE (|R| outside
 *         [VPMS_GEO_MIN_RADIUS_M, VPMS_GEO_MAX_RADIUS_M], or the mean A is
 *         not near a rotation: orthonormality defect > 0.05).
 */
vpms_status_t vpms_em_continuous(const vpms_em_model_t *m, const vpms_em_lin_t *lin,
                                 double f[VPMS_EM_N_MAX][VPMS_EM_N_MAX],
                                 double g[VPMS_EM_N_MAX][VPMS_EM_Q_MAX]);

/* ---- discrete structured model (eq. 7.4) ---------------------------------- */

/**
 * Structured discrete model of one filter step in the layout of
 * vpms_ud_model_t (row-major arrays; vpms_em_ud_model() points a
 * vpms_ud_model_t at them). Rows of a: a' = phi_aa a + phi_am m_c + phi_ab b_c
 * + gamma_a w; Markov state k: m_k' = markov_phi[k] m_k + markov_gamma[k] v_k.
 */
typedef struct {
    int n, nm, nb;                          /**< as the model */
    double phi_aa[VPMS_EM_NA][VPMS_EM_NA];  /**< d a' / d a */
    double phi_am[VPMS_EM_NA][VPMS_EM_NMC]; /**< d a' / d (gyro, accel Markov) */
    double phi_ab[VPMS_EM_NA][VPMS_EM_NBC]; /**< d a' / d (IMU constants) */
    double gamma_a[VPMS_EM_NA][VPMS_EM_QW]; /**< a rows, white-noise columns */
    double q1[VPMS_EM_QW];                  /**< Q1 = Q / T of the white noises */
    double markov_phi[VPMS_EM_NM_MAX];      /**< series value of exp(-mu T), m order */
    double markov_gamma[VPMS_EM_NM_MAX];    /**< Gamma entry of each drive, m order */
    double markov_q1[VPMS_EM_NM_MAX];       /**< 1 / T (unit drives) */
    /** a rows of Gamma for the coupling Markov drives (not in the UD model;
     *  see the file comment). Column c = drive of Markov state nm - 6 + c. */
    double gamma_a_markov[VPMS_EM_NA][VPMS_EM_NMC];
} vpms_em_disc_t;

/**
 * @brief Phi, Gamma, Q1 over one filter step T (s) at lin, internal order,
 *        series order N (see the file comment for the formulas and cost).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (m not initialised);
 *         VPMS_E_NONFINITE (lin or T NaN/Inf); VPMS_E_RANGE (T <= 0 or
 *         T > VPMS_EM_T_MAX_S, order outside [VPMS_EM_ORDER_MIN,
 *         VPMS_EM_ORDER_MAX], |R| or A as vpms_em_continuous).
 */
vpms_status_t vpms_em_discretize(const vpms_em_model_t *m, const vpms_em_lin_t *lin,
                                 double t_s, int order, vpms_em_disc_t *out);

/** The series' blocks of the discretisation: rows of a over (a, coupling Markov). */
typedef struct {
    double a[VPMS_EM_NA][VPMS_EM_NA + VPMS_EM_NMC];
    double m[VPMS_EM_NMC];
} vpms_em_psi_t;

/** Scratch of vpms_em_discretize_ws (2.3 kB: off the stack of a small target). */
typedef struct {
    vpms_em_psi_t psi, tmp;
} vpms_em_disc_work_t;

/**
 * @brief vpms_em_discretize with the caller's scratch work (nothing lives in
 *        it between calls); bit-identical results.
 * @return as vpms_em_discretize; VPMS_E_NULL also for work.
 */
vpms_status_t vpms_em_discretize_ws(const vpms_em_model_t *m, const vpms_em_lin_t *lin,
                                    double t_s, int order, vpms_em_disc_t *out,
                                    vpms_em_disc_work_t *work);

/**
 * @brief Point a UD model at the arrays of d (no copy: d must outlive um).
 *        nx = 9, nm, nb, q = 6, nmc = 6, nbc = 21.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (d not filled by vpms_em_discretize).
 */
vpms_status_t vpms_em_ud_model(const vpms_em_disc_t *d, vpms_ud_model_t *um);

/* ---- closed-loop sensor-error estimates (eq. 8.1) --------------------------- */

/**
 * Accumulated estimates of the sensor errors, physical units, sensor axes.
 * dk matrices follow states.h (accel: only the diagonal and (0,1), (2,0),
 * (2,1) are ever nonzero). IMU1 keeps the DS fields zero, IMU2 keeps is_sys_m
 * zero (the lever-arm estimate lives in the IMU1 filter's estimates).
 */
typedef struct {
    vpms_em_kind_t kind;
    double gyro_sys_rad_s[3], gyro_stoc_rad_s[3], gyro_dk[3][3];
    double acc_sys_mps2[3], acc_stoc_mps2[3], acc_dk[3][3];
    double ds_sys_m[3], ds_stoc_m[3], ds_dk[3][3];
    double is_sys_m[3];          /**< stored R_K1 error (IMU1), NS axes, m */
    double mu[9];                /**< copy of the model's Markov damping, 1/s */
} vpms_em_estimates_t;

/**
 * @brief Zero the estimates and take the kind and Markov damping from m.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (m not initialised).
 */
vpms_status_t vpms_em_estimates_init(vpms_em_estimates_t *est, const vpms_em_model_t *m);

/**
 * @brief Correct raw IMU data: out = raw - (sys + stoc + dK raw), gyro and
 *        accel (ACS). Outputs may alias the inputs.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE (a raw value NaN/Inf).
 */
vpms_status_t vpms_em_correct_imu(const vpms_em_estimates_t *est,
                                  const double w_raw_rad_s[3], const double f_raw_mps2[3],
                                  double w_out_rad_s[3], double f_out_mps2[3]);

/**
 * @brief Correct a raw DS vector (NS axes, m): out = raw - (sys + stoc + dK raw).
 *        Zero correction for an IMU1 estimate. out may alias raw.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE.
 */
vpms_status_t vpms_em_correct_ds(const vpms_em_estimates_t *est, const double r_raw_ns_m[3],
                                 double r_out_ns_m[3]);

/**
 * @brief Correct the stored lever arm R_K1 (NS axes, m): out = stored - is_sys
 *        (R_K1Oe of eq. 8.1). Zero correction for an IMU2 estimate.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE.
 */
vpms_status_t vpms_em_correct_lever(const vpms_em_estimates_t *est,
                                    const double r_k1_stored_ns_m[3], double r_out_ns_m[3]);

/**
 * @brief Add the sensor-error part of a Kalman correction (dx = K z, internal
 *        order, entries [0, n) used) to the estimates. The navigation part
 *        (theta, dU, dR) is the caller's: it corrects the mechanisation.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (est not initialised: bad kind);
 *         VPMS_E_NONFINITE (a used entry NaN/Inf).
 */
vpms_status_t vpms_em_apply_correction(vpms_em_estimates_t *est,
                                       const double dx_internal[VPMS_EM_N_MAX]);

/**
 * @brief Propagate the estimates over t_s (s): Markov parts times exp(-mu t_s)
 *        (eq. 8.1 without K z), the constants unchanged.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE; VPMS_E_RANGE (t_s < 0).
 */
vpms_status_t vpms_em_propagate_estimates(vpms_em_estimates_t *est, double t_s);

/* ---- measurement ---------------------------------------------------------- */

/**
 * @brief IMU2 measurement (closed loop, section 8):
 *   z = R_M2 - (R_N + A_NS (R_K2c + R_K1c)),  R_K2c = vpms_em_correct_ds(raw),
 *   R_K1c = the corrected lever arm (vpms_em_correct_lever of the IMU1 estimates).
 * Model: z = dR - A_NS dR_DS - dR_NS, dR_DS = sys + stoc + dK_DS R_K2 + white.
 * @param r_k2_corr_ns_m  if not NULL, receives R_K2c (the input of H).
 * @return VPMS_OK; VPMS_E_NULL (est, a position, a_ns, a DS or lever vector, z);
 *         VPMS_E_STATE (est is not an IMU2 estimate); VPMS_E_NONFINITE.
 */
vpms_status_t vpms_em_innovation_imu2(const vpms_em_estimates_t *est,
                                      const double r_m2_ecef_m[3], const double r_n_ecef_m[3],
                                      const double a_ns_to_ecef[3][3],
                                      const double r_k2_raw_ns_m[3],
                                      const double r_k1_corr_ns_m[3], double z_ecef_m[3],
                                      double r_k2_corr_ns_m[3]);

/**
 * @brief IMU1 measurement: z = R_M1 - (R_N + A_NS (R_K1stored - is_sys)).
 * Model: z = dR - A_NS dR_IS - dR_NS.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_STATE (est is not an IMU1 estimate);
 *         VPMS_E_NONFINITE.
 */
vpms_status_t vpms_em_innovation_imu1(const vpms_em_estimates_t *est,
                                      const double r_m1_ecef_m[3], const double r_n_ecef_m[3],
                                      const double a_ns_to_ecef[3][3],
                                      const double r_k1_stored_ns_m[3], double z_ecef_m[3]);

/**
 * @brief H (3 x n, internal order; columns >= n zeroed) and L1 (3x3, full, m^2)
 *        of the position measurement of filter m.
 * IMU2: H = E on dR, -A_NS on DS sys and DS Markov, -A_NS[:,i] R_K2_j on the
 *       DS dK entry (i, j); L1 = A_NS diag(sigma_DS^2) A_NS^T + sigma_NS^2 E.
 * IMU1: H = E on dR, -A_NS on IS; L1 = (sigma_V^2 + sigma_NS^2) E.
 * @param r_k2_corr_ns_m  the corrected DS vector (IMU2); ignored, may be NULL,
 *        for IMU1.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG (m not initialised);
 *         VPMS_E_NONFINITE.
 */
vpms_status_t vpms_em_measurement(const vpms_em_model_t *m, const double a_ns_to_ecef[3][3],
                                  const double r_k2_corr_ns_m[3],
                                  double h[3][VPMS_EM_N_MAX], double l1[3][3]);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_ERRMODEL_H */
