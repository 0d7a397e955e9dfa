/*
 * The system layer's private state and its internal calls (not public API: the
 * application sees vpms_t only). One file per stage of the data flow
 *
 *   sys_intake.c   samples in: checks, queues, the sample of each tick
 *   sys_step.c     the 1 kHz tick: mechanisation, epoch scheduling, HAL
 *   sys_filter.c   the Kalman epoch: time update (prediction), scalar updates
 *   aid_ns.c       NS aiding: NS extrapolation, IMU1 attitude and position
 *   aid_ds.c       DS aiding: IMU2 position through DS + NS
 *   sys_correct.c  correction: closed-loop feedback (eq. 8.1), open loop (eq. 7.9)
 *   sys_output.c   outputs: eq. 8.2, their covariance, the filter reports
 *   sys_init.c     set-up
 *   sys_integrity.c  fault handling: coasting model, covariance inflation and
 *                  reset, lock-out recovery, NS steps, the validity rule
 */
#ifndef VPMS_SRC_SYS_H
#define VPMS_SRC_SYS_H

#include <stddef.h>
#include <stdint.h>

#include "vpms/errmodel.h"
#include "vpms/hpf.h"
#include "vpms/mech.h"
#include "vpms/ud.h"
#include "vpms/vmath.h"
#include "vpms/vpms.h"

#define SYS_MAGIC 0x56504d53u /* "VPMS" */
/* C99 does not convert double (*)[3] to const double (*)[3] implicitly. */
#define CM3(m) ((const double (*)[3])(m))
#define CH3(m) ((const double (*)[N_MAX])(m))
#define N_MAX VPMS_EM_N_MAX
#define WORK_LEN (VPMS_UD_WORK_LEN(VPMS_EM_N_MAX, VPMS_EM_NA, VPMS_EM_QW) + 3u * VPMS_EM_N_MAX)

/* Fixed-capacity ring (one index helper, typed storage in the owner). */
typedef struct {
    uint32_t head;  /* index of the oldest element */
    uint32_t count;
} ring_t;

/* One filter. */
typedef struct {
    vpms_em_kind_t kind;
    size_t n;
    vpms_em_model_t model;
    vpms_em_estimates_t est;   /* closed loop: accumulated sensor-error estimates */
    vpms_em_accum_t acc;       /* linearisation point of the current interval */
    vpms_ud_t ud;              /* its U-D factors live in struct vpms_sys (ud1, ud2) */
    double dx[N_MAX];          /* open loop: the state estimate (internal order) */
    double nav_dx[VPMS_EM_NA]; /* open loop: theta, dU, dR of dx carried tick by tick */
    vpms_em_estimates_t open_est; /* open loop: the sensor-error part of dx, in physical form */
    double last_dr[3];         /* closed loop: the last position correction fed back */
    double innov[3], nis[3];
    int bad;                   /* covariance failed its check: updates stopped */
} filt_t;

/* Epoch hand-off states (sys_epoch_t.state). The 1 kHz context moves
 * IDLE -> PENDING (capture) and DONE -> IDLE (apply); the filter context
 * PENDING -> DONE. Each side touches the hand-off only in its own states. */
enum { EPOCH_IDLE = 0, EPOCH_PENDING = 1, EPOCH_DONE = 2 };

/*
 * One Kalman epoch's hand-off. In: the 1 kHz context's state at the epoch
 * tick (captured). The filter context works on these copies (and on the
 * filters, which it owns between capture and apply), so the mechanisation can
 * run on meanwhile. Out: the corrections and the outputs' covariance, applied
 * by the 1 kHz context at a tick boundary.
 */
typedef struct {
    volatile int state;
    /* in */
    int64_t t_us;                        /* time of the epoch tick */
    uint64_t tick;                       /* the epoch tick */
    double dt_s;                         /* interval of the time update, s */
    uint64_t periods;                    /* ... in filter periods (> 1: epochs skipped) */
    int tu_due[VPMS_N_IMU];              /* time update of this filter due */
    vpms_status_t lin_st[VPMS_N_IMU];    /* status of the interval's mean */
    vpms_em_lin_t lin[VPMS_N_IMU];       /* linearisation point of the interval */
    vpms_mech_t mech[VPMS_N_IMU];        /* the mechanisations at the epoch tick */
    vpms_ns_sample_t ns;                 /* NS sample held at the epoch tick */
    double ns_rate_ecef[3];
    double a_m1_at_ns[3][3];
    int have_ns;
    int ns_fresh;
    vpms_ds_sample_t ds;                 /* DS sample of the epoch */
    int have_ds;
    int ns_ok;                           /* an NS sample young enough at t_us */
    double r_n[3];                       /* then: NS position at t_us, ECS (m) */
    double a_ns[3][3];                   /* ... and attitude, carried (sys_ns_carried) */
    double a_ns_jac[3][3];               /* ... and the attitude the Jacobians take
                                            (sys_jac_track), see sys_aid_ds */
    double carry_var;                    /* ... its carry variance (rad^2) */
    double q_add[VPMS_N_IMU][6];         /* coast variance booked for this time update */
    int64_t shift_us;                    /* clock steps since the last capture, us */
    /* out */
    vpms_status_t status;                /* last failure of the epoch, else OK */
    vpms_sensor_health_t health[VPMS_N_SENSORS]; /* the epoch's counts, added at apply */
    int corrected[VPMS_N_IMU];           /* closed loop: corrections fed back */
    double rot[VPMS_N_IMU][3][3];        /* their attitude part, composed (ECS) */
    double du[VPMS_N_IMU][3];            /* their velocity part, summed, m/s (ECS) */
    double dr[VPMS_N_IMU][3];            /* their position part, summed, m (ECS) */
    int have_cov;                        /* the outputs below were refreshed */
    double dispvel_cov[6][6];
    double acc_var[3];
    vpms_filter_report_t report[VPMS_N_IMU];
} sys_epoch_t;

/* Output covariance: the 15-state block of each filter it reads (theta, dU,
 * dR, accelerometer systematic and Markov). */
#define SYS_COV_BLK 15

/*
 * Filter-context scratch: the working arrays of one stage at a time (a union:
 * nothing lives in it from one stage to the next), kept off the stack so the
 * worst chain stays within a small target's budget (README, the M7 section).
 * The 1 kHz context never touches it (split mode: it preempts the epoch).
 */
typedef union {
    struct { /* a vector measurement (aid_*.c -> sys_measure) */
        double h[3][N_MAX];        /* the caller's H (ECS rows, internal order) */
        double dx[N_MAX];          /* the caller's dx */
        double hc[3 * N_MAX];      /* sys_measure: whitened rows, length n each */
        double k[N_MAX];           /* ... the gain of one scalar */
        double dx_try[N_MAX];      /* ... dx under the accepted scalars */
        double hz[N_MAX][3];       /* ... the gate's work (vpms_ud_seq_innov) */
    } meas;
    struct { /* the outputs' covariance (sys_output.c) */
        double p[VPMS_N_IMU][SYS_COV_BLK][SYS_COV_BLK];
        double j1[6][9], j2[6][9], jp1[6][9], jp2[6][9];
        double cov_e[6][6];
        double jj[3][SYS_COV_BLK], jb[3][SYS_COV_BLK];
    } ocov;
    vpms_em_disc_work_t disc;      /* the time update's discretisation */
} sys_scratch_t;

/* Fault handling of one IMU (sys_intake.c, sys_integrity.c). */
typedef struct {
    double mean[6], var[6];    /* running mean / variance of (w, f) samples, body */
    double dev[6], dev_var[6]; /* leaky integral of (sample - mean) and its running variance:
                                  the vibration angle / velocity about the mean */
    double prev[6], d1[6];     /* the last sample and its first difference (per tick) */
    double d2_var[6];          /* running mean square of the second difference */
    double sw_sig[6];          /* sigma of the extrapolated part of a coast, once on the mean */
    uint32_t on_mean;          /* axes (bit k) of this coast mechanised with the mean */
    uint32_t n;                /* samples in the statistics (saturates) */
    double last[6];            /* values of the last sample that passed the value checks */
    int have_last;
    uint32_t repeats;          /* consecutive bit-identical repeats of it */
    uint32_t coast_ticks;      /* consecutive coasted ticks (0: not coasting) */
    double q_add[6];           /* coast variance for the next time update, body axes */
} imu_guard_t;

/* Lock-out watch of one filter's position aiding. */
typedef struct {
    int64_t last_ok_us;        /* tick time of the last accepted position update */
    uint32_t gated_run;        /* epochs in a row with the position update gated */
    int64_t gated_since_us;
    int gated_now;             /* gated at this epoch */
    int suspect;               /* the last update gated or a scalar NIS > suspect_nis */
    double z_ecef[3];          /* raw innovation of that gated update, ECS */
} aid_guard_t;

/* The system. */
struct vpms_sys {
    uint32_t magic;
    vpms_config_t cfg;
    int64_t period_us;
    uint64_t tick;                       /* next tick to process */
    vpms_imu_sample_t imu_q[VPMS_N_IMU][VPMS_QUEUE_LEN];
    vpms_ds_sample_t ds_q[VPMS_QUEUE_LEN];
    vpms_ns_sample_t ns_q[VPMS_QUEUE_LEN];
    ring_t ring[VPMS_N_SENSORS];
    int64_t last_push_us[VPMS_N_SENSORS];
    int pushed_any[VPMS_N_SENSORS];
    vpms_imu_sample_t held[VPMS_N_IMU];  /* last accepted sample: held when one is missing */
    int have_held[VPMS_N_IMU];
    vpms_mech_t mech[VPMS_N_IMU];
    filt_t filt[VPMS_N_IMU];
    double ud1[VPMS_UD_PACKED_LEN(VPMS_X1_N)]; /* U-D of filt[VPMS_IMU1], sized for it */
    double ud2[VPMS_UD_PACKED_LEN(VPMS_X2_N)]; /* U-D of filt[VPMS_IMU2] */
    /* shared scratch: the filters run one after another */
    double work[WORK_LEN];
    vpms_em_disc_t disc;                 /* Phi, Gamma, Q1 of the time update running */
    sys_scratch_t scr;                   /* filter-context scratch (one stage at a time) */
    vpms_hp2_t hp;
    vpms_ns_sample_t ns;                 /* latest accepted NS sample */
    double ns_rate_ecef[3];              /* NS attitude rate from its last two samples, rad/s */
    double a_m1_at_ns[3][3];             /* IMU1 attitude at the NS sample's stamp */
    double m1_hist[VPMS_ATT_HIST][3][3]; /* IMU1 attitude of tick k at k % VPMS_ATT_HIST */
    uint64_t m1_hist_n;                  /* ticks recorded (the last one is tick - 1) */
    double carry_ms[2];                  /* running mean squares of the NS attitude
                                            prediction residuals: own rate, IMU1 (rad^2) */
    uint32_t carry_n;                    /* residuals taken (saturates) */
    double carry_w;                      /* blend weight of the IMU1 carry (mode 2) */
    double carry_var;                    /* residual variance of the blend (rad^2) */
    double d_mount[3][3];                /* mode 3: smoothed IMU1 -> NS mounting, A_M1^T A_NS */
    int have_mount;
    double a_jac[3][3];                  /* sys_jac_track: the carried attitude through a
                                            second-order tracking low-pass on SO(3) */
    double w_jac[3];                     /* ... its rate, ECS (rad/s) */
    int have_jac;
    double w1_prev[2][3];                /* IMU1 rate relative to ECS at the last two ticks, body1 */
    int have_w1_prev;                    /* how many of them are held (0..2) */
    int have_ns;
    int ns_fresh;                        /* an NS sample arrived since the last epoch */
    vpms_sensor_health_t health[VPMS_N_SENSORS];
    /* covariances of the outputs, refreshed at each filter update */
    double dispvel_cov[6][6];
    double acc_var[3];
    vpms_filter_report_t report[VPMS_N_IMU];
    /* the 1 kHz context's view of the filters, updated at apply */
    vpms_em_estimates_t est_rt[VPMS_N_IMU]; /* closed loop: corrects the IMU samples */
    int bad_rt[VPMS_N_IMU];
    sys_epoch_t ep;
    uint64_t last_capture_tick;          /* epoch tick of the last capture */
    uint64_t epochs_run;                 /* filter context: epochs run (output covariance cadence) */
    uint64_t apply_tick;                 /* split mode: the hand-off tick of ep */
    vpms_sched_health_t sched;

    /* fault handling (sys_integrity.c) */
    imu_guard_t ig[VPMS_N_IMU];
    aid_guard_t ag[VPMS_N_IMU];
    int t_streak[VPMS_N_SENSORS];        /* only time-rejected samples since t_since_us */
    int64_t t_since_us[VPMS_N_SENSORS];  /* tick time when that streak began */
    int64_t t_off_us[VPMS_N_SENSORS];    /* offset of its last sample to the tick grid */
    int64_t last_ds_ok_us;               /* last accepted DS update */
    int64_t last_event_us;               /* last reset, NS step or clock step */
    int have_event;
    int64_t last_degraded_us;            /* last tick with an integrity flag */
    int have_degraded;
    int64_t ns_step_since_us;            /* both filters gated alike since */
    uint32_t ns_step_run;
    double ns_step_sum[3];               /* sum of the mean innovation over the run */
    vpms_integrity_counters_t icnt;
    /* the 1 kHz context's view of the filter context's fault state, taken at
     * the hand-off (the integrity flags read it): */
    aid_guard_t ag_rt[VPMS_N_IMU];
    int64_t last_ds_ok_rt_us;
    int64_t reset_event_rt_us;
    int have_reset_event_rt;
    uint32_t resets_rt[VPMS_N_IMU], ns_steps_rt;
    int64_t clock_event_us;              /* last clock step (1 kHz context) */
    int have_clock_event;
    int64_t pending_shift_us;            /* clock steps not yet seen by the filter context */

    /* modal tracker (sys_modal.c): caller-owned, vpms_attach_modal */
    vpms_modal_t *modal;
    uint32_t modal_skipped;              /* ticks not fed (output not valid) */
    uint32_t modal_seen;                 /* n_solves at the last output copy */
};

/* Navigation solution of one IMU as corrected: closed loop it is the
 * mechanisation; open loop eq. 7.9 applies the estimate. */
typedef struct {
    double a[3][3];
    double r[3], u[3], du[3];
} nav_t;

static inline struct vpms_sys *sys_priv(vpms_t *s)
{
    return (struct vpms_sys *)(void *)s->opaque.bytes;
}
static inline const struct vpms_sys *sys_cpriv(const vpms_t *s)
{
    return (const struct vpms_sys *)(const void *)s->opaque.bytes;
}

/* Time stamp of tick k. */
static inline int64_t sys_tick_time_us(const struct vpms_sys *s, uint64_t k)
{
    return s->cfg.t0_us + (int64_t)k * s->period_us;
}

/* Whether filter `which` exists in this configuration. */
static inline int sys_has_imu(const struct vpms_sys *s, int which)
{
    return which == VPMS_IMU2 || s->cfg.use_imu1;
}

/* ---- sys_intake.c: samples of the tick ---- */
/* The IMU sample of tick time t: the due one, else the held one (counted
 * missing), else a stationary-Earth sample at the current attitude. */
void sys_imu_sample_for_tick(struct vpms_sys *s, int which, int64_t t_us, double w[3], double f[3]);
/* Take every NS sample due by tick time t (the latest is kept in s->ns). */
void sys_ns_for_tick(struct vpms_sys *s, int64_t t_us);
/* The DS sample of the epoch at t into s->ep.ds / s->ep.have_ds (a missing
 * expected one is counted). */
void sys_ds_for_epoch(struct vpms_sys *s, int64_t t_us);

/* Record IMU1's attitude of tick k (after its mechanisation step). */
void sys_m1_hist_record(struct vpms_sys *s, uint64_t k);
/* Apply a feedback rotation rot to the recorded IMU1 attitudes. */
void sys_m1_hist_rotate(struct vpms_sys *s, const double rot[3][3]);

/* ---- sys_filter.c: the Kalman epoch ---- */
/* 1 kHz context: capture the epoch at tick k (time t) into s->ep. */
void sys_epoch_capture(struct vpms_sys *s, uint64_t k, int64_t t_us);
/* Filter context: run the captured epoch: time update (when due), the NS and
 * DS aiding with their corrections (on the epoch's copies), the covariance
 * check, the outputs' covariance. */
void sys_epoch_run(struct vpms_sys *s);
/* Vector measurement (z, h, l1) through decorrelated, gated scalar updates;
 * dx in/out (internal order). *gated: rejected by the gate (U-D untouched).
 * h and dx may be s->scr.meas.h and .dx (the callers keep them there). */
vpms_status_t sys_measure(struct vpms_sys *s, filt_t *f, double z[3], double h[3][N_MAX],
                          double l1[3][3], double dx[N_MAX], int *gated);
/* The filter's dx before an update: zero (closed loop) or its open-loop estimate. */
void sys_dx_prior(const struct vpms_sys *s, const filt_t *f, double dx[N_MAX]);

/* ---- aid_ns.c, aid_ds.c: aiding sources ---- */
/* Whether NS sample ns (have: one was taken) is young enough at t for a measurement. */
int sys_ns_usable(const struct vpms_sys *s, const vpms_ns_sample_t *ns, int have, int64_t t_us);
/* NS position and attitude extrapolated to t, from the NS sample ns and its
 * attitude rate (ECS, rad/s) only. */
void sys_ns_at(const vpms_ns_sample_t *ns, const double rate_ecef[3], int64_t t_us, double r_n[3],
               double a_ns[3][3]);
/* 1 kHz context, at the capture: the NS position and attitude at t carried
 * by ns.attitude_carry (IMU1's attitude history, the measured blend weight,
 * the mounting) from the live state. */
void sys_ns_carried(const struct vpms_sys *s, int64_t t_us, double r_n[3], double a_ns[3][3]);
void sys_jac_track(struct vpms_sys *s, const double a_ns[3][3], double dt_s, double a_jac[3][3]);
/* Add the carried NS attitude's uncertainty (the epoch's carry_var) times the
 * lever arm rho (ECS, m) to a position measurement's L1: sigma^2 [rho x][rho x]^T. */
void sys_lever_noise(const struct vpms_sys *s, const double rho_ecef[3], double l1[3][3]);
/* IMU1 attitude from the NS attitude (when an NS sample is fresh). */
void sys_aid_ns_attitude(struct vpms_sys *s, vpms_status_t *worst);
/* IMU1 position from the NS; r_k1c receives the corrected lever arm R_K1 used
 * by the DS aiding. */
void sys_aid_ns_position(struct vpms_sys *s, const double r_n[3], const double a_ns[3][3],
                         double r_k1c[3], vpms_status_t *worst);
/* IMU2 position from DS + NS (when this epoch has a DS sample). */
void sys_aid_ds(struct vpms_sys *s, const double r_n[3], const double a_ns[3][3],
                const double r_k1c[3], vpms_status_t *worst);
/* Apply an accepted update dx of filter `which`: closed loop feed it back,
 * open loop keep it as the estimate. */
vpms_status_t sys_apply_update(struct vpms_sys *s, int which, double dx[N_MAX]);

/* ---- sys_correct.c: correction ---- */
/* Closed loop: feed dx back into the epoch's mechanisation and the estimates
 * (eq. 8.1); the correction is kept for the hand-off. */
vpms_status_t sys_feedback(struct vpms_sys *s, int which, double dx[N_MAX]);
/* 1 kHz context: apply the epoch's hand-off. exact: at the epoch tick itself
 * (vpms_step), the epoch's corrected mechanisations replace the live ones;
 * else (split mode, D ticks later) the composed corrections are applied to the
 * live ones, the position part carried over the D ticks. */
void sys_epoch_apply(struct vpms_sys *s, uint64_t k, int exact, vpms_status_t *worst);
/* Open loop: after an epoch, the estimate's navigation and sensor parts. */
void sys_open_loop_after_epoch(struct vpms_sys *s);
/* Open loop: carry the navigation estimate one tick. */
void sys_propagate_nav_dx(struct vpms_sys *s, int which);
/* The corrected navigation solution of IMU `which` from its mechanisation m. */
void sys_nav_of(const struct vpms_sys *s, const vpms_mech_t *m, int which, nav_t *nv);

/* ---- sys_integrity.c: fault handling ---- */
/* A sample accepted at its tick: into the running statistics. */
void sys_coast_observe(struct vpms_sys *s, int which, const double w[3], const double f[3]);
/* A tick without a valid sample: the coasting sample (running mean, else the
 * held one) into w, f; the coast variance is booked for the next time update. */
void sys_coast_sample(struct vpms_sys *s, int which, double w[3], double f[3]);
/* Add the booked coast variance of filter `which` to the white-noise Q1 of
 * the model um (q1 is the caller's array that um->q1 then points to). */
void sys_coast_inflate(struct vpms_sys *s, int which, const vpms_em_disc_t *d, vpms_ud_model_t *um,
                       double q1[VPMS_EM_QW]);
/* The innovation z - H dx of a measurement (ECS, before whitening): what the
 * corrected solution is off by (closed loop dx = 0: z). */
void sys_prior_innovation(const filt_t *f, const double z[3], const double h[3][N_MAX],
                          const double dx[N_MAX], double out[3]);
/* A position update of filter `which` at this epoch: accepted, or gated with
 * raw innovation z_raw (ECS). */
void sys_guard_note(struct vpms_sys *s, int which, int gated, const double z_raw[3]);
/* After the aiding of an epoch at t: NS steps and lock-out recoveries. */
void sys_integrity_epoch(struct vpms_sys *s, int64_t t_us, vpms_status_t *worst);
/* 1 kHz context: move every time stamp it holds by shift_us (clock step);
 * the filter context's follow at its next epoch (sys_integrity_shift). */
void sys_clock_resync(struct vpms_sys *s, int64_t shift_us);
/* Filter context: move its own time stamps by shift_us. */
void sys_integrity_shift(struct vpms_sys *s, int64_t shift_us);
/* 1 kHz context, at the hand-off: take the filter context's fault state. */
void sys_integrity_handoff(struct vpms_sys *s);
/* Filter context: correct the epoch's mechanisation `which` (and IMU1's
 * attitude at the NS stamp) and keep the correction for the hand-off. */
vpms_status_t sys_epoch_correct(struct vpms_sys *s, int which, const double theta[3], const double du[3],
                                const double dr[3]);
/* Integrity flags of the tick at t (VPMS_INV_*); also tracks settling. */
uint32_t sys_integrity_flags(struct vpms_sys *s, int64_t t_us, int have_base);

/* ---- sys_output.c: outputs ---- */
/* Filter context: the outputs' covariance and the filter reports from the
 * epoch's state into s->ep. */
void sys_epoch_outputs(struct vpms_sys *s);
/* The outputs of tick k at t (eq. 8.2, the high-pass); out may be NULL (the
 * high-pass still runs). */
/* ... also this tick's dynamic displacement (body1, m) and whether it is valid,
 * for the modal tracker (fed by the caller, tick: the tracker's solve must not
 * stack on sys_outputs' frame). */
void sys_outputs(struct vpms_sys *s, uint64_t k, int64_t t_us, int updated, vpms_output_t *out,
                 double dyn_out[3], int *valid_out);

/* ---- sys_modal.c: the attached modal tracker ---- */
/* 1 kHz context, after sys_outputs: this tick's dynamic displacement (body1, m),
 * fed to the tracker when valid. */
void sys_modal_feed(struct vpms_sys *s, const double dyn[3], int valid);
/* 1 kHz context, after the outputs: the solve when inline (vpms_step), the
 * modal block of out (may be NULL). */
void sys_modal_tick(struct vpms_sys *s, vpms_output_t *out, int inline_solve);
/* Filter context (vpms_epoch): the due solve. */
void sys_modal_epoch(struct vpms_sys *s);

#endif /* VPMS_SRC_SYS_H */
