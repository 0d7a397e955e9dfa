/**
 * @file modal.h
 * @brief Output-only modal tracker for flutter monitoring (issue 14): online
 *        natural frequency, damping ratio and mode-shape direction of the wing
 *        modes, with their sigma, a damping trend and a flutter warning.
 *
 * Input: a three-axis dynamic displacement (or relative acceleration; any
 * signal that is a sum of the modal responses) at a fixed rate, one sample per
 * vpms_modal_push() (the system outputs run at 1 kHz). Units: m (or m/s^2);
 * frame: any fixed frame (e.g. base ACS); the directions come out in it.
 *
 * Method (natural excitation technique + least-squares complex exponential,
 * the operational-modal-analysis pair used in flight flutter testing):
 *  1. Anti-alias FIR (windowed sinc, Hamming) evaluated only at the
 *     decimated instants (polyphase: taps x 3 multiply-adds per output),
 *     decimation by `decim` to fs_d = rate_hz / decim.
 *  2. The 3x3 correlation functions R_ab(k) = E[y_a(t+k) y_b(t)],
 *     k = 0..VPMS_MODAL_LAGS, by an exponentially weighted mean (memory
 *     `memory_s`; 0: plain mean since init). Under broadband (unknown,
 *     turbulence) excitation R(k) for k past the FIR length is a sum of the
 *     modes' damped cosines, whatever the excitation's colour at high
 *     frequency or a white measurement noise (which only enters R(0)).
 *  3. Every `solve_every` decimated samples: the trace correlation
 *     r(k) = sum_a R_aa(k) (every mode with weight |shape|^2, none cancels)
 *     is fitted by least squares with the AR recursion
 *     r(k) + sum_i a_i r(k - i) = 0, i = 1..p, p = 2 VPMS_MODES,
 *     k = p + k0 .. VPMS_MODAL_LAGS (k0 past the FIR: R(0) never used).
 *     Poles z: roots of z^p + a_1 z^(p-1) + ... + a_p (Aberth iteration,
 *     fixed iteration count); per pole with Im z > 0:
 *       f = |ln z| fs_d / (2 pi),  zeta = -Re(ln z) / |ln z|.
 *     Poles in [band_lo_hz, band_hi_hz] with 0 < zeta < zeta_max and
 *     significant (sigma of f and zeta small against f and zeta, see 4.)
 *     are modes; the others model the spectrum's shape (p exceeds twice
 *     the number of true modes). An insignificant pole may update a slot
 *     it matches (flag WEAK) but never opens one.
 *  4. Sigma by first-order propagation with batch means: the record is
 *     cut into blocks (initially block_s long; when VPMS_MODAL_BLOCKS are
 *     full, neighbours merge and the length doubles; with forgetting, old
 *     blocks decay with the same weights). For block b the LS equation
 *     errors of the current fit, e_b(k) = r_b(k) + sum_i a_i r_b(k - i),
 *     scatter like the full record's sampling error; a quantity q (f or
 *     zeta) moves to first order by dq = -g_q^T M^-1 A^T e (M = A^T A,
 *     g_q through the root map dz/da_j = -z^(p-j) / A'(z)), so var(q) is
 *     the weighted scatter of dq_b over the blocks divided by their
 *     effective number (Student-t with B - 1 degrees of freedom; blocks
 *     much longer than the modes' decay time are nearly independent).
 *  5. Mode-shape direction: the residues of R_ab(k) at each pole (linear LS
 *     with the poles fixed); the direction is the column of the largest
 *     diagonal residue, phase-aligned, real part, normalised.
 *  6. Slots: modes are kept in VPMS_MODES slots, matched to the previous
 *     solve by nearest frequency (within `match_rel`); a slot that finds no
 *     mode for `max_miss` solves is freed (its trend restarts).
 *  7. Flutter margin per slot: a recursive exponentially weighted linear
 *     regression of zeta over time (memory `trend_memory_s`), its slope and
 *     sigma, and two warnings:
 *       LOW:   zeta + k_sigma sigma_zeta < warn_damping,
 *       TREND: slope < 0 and the damping projected `horizon_s` + memory_s
 *              ahead (memory_s: the lag of the weighted estimate on a ramp)
 *              plus k_sigma of its sigma is below warn_damping.
 *     CLOSE flag: another mode within 3 combined frequency sigmas or with
 *     overlapping half-power bands, or an in-band pole too uncertain to be
 *     reported within match_rel of it (the two may be one unresolved pair).
 *
 * Cost: per push, a ring-buffer store; per decimated sample the FIR (3 x taps)
 * and the correlation update (10 (VPMS_MODAL_LAGS + 1) multiply-adds); the
 * solve is O(VPMS_MODAL_LAGS (p^2 + VPMS_MODAL_BLOCKS)) plus the roots and
 * runs once every solve_every decimated samples, inside the push that makes
 * it due or (solve_in_push 0) in vpms_modal_solve().
 * Static memory only (the object holds everything), no heap, no recursion,
 * bounded loops.
 */
#ifndef VPMS_MODAL_H
#define VPMS_MODAL_H

#include <stdint.h>

#include "vpms/opt.h"
#include "vpms/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Number of mode slots (AR order 2 VPMS_MODES). */
#ifndef VPMS_MODES
#define VPMS_MODES 4
#endif

/** Largest correlation lag (decimated samples) kept and fitted. */
#ifndef VPMS_MODAL_LAGS
#define VPMS_MODAL_LAGS 64
#endif

/** Longest anti-alias FIR (taps at the input rate). */
#ifndef VPMS_MODAL_FIR_MAX
#define VPMS_MODAL_FIR_MAX 161
#endif

/** Most batch-means blocks kept for the sigma (pairs merge when full). */
#ifndef VPMS_MODAL_BLOCKS
#define VPMS_MODAL_BLOCKS 16
#endif

#if VPMS_MODES < 1 || VPMS_MODES > 8
#error "VPMS_MODES must be in 1..8"
#endif
#if VPMS_MODAL_LAGS < 4 * VPMS_MODES + 8 || VPMS_MODAL_LAGS > 256
#error "VPMS_MODAL_LAGS must be in 4 VPMS_MODES + 8 .. 256"
#endif
#if VPMS_MODAL_FIR_MAX < 3 || VPMS_MODAL_FIR_MAX > 1023
#error "VPMS_MODAL_FIR_MAX must be in 3..1023"
#endif

/** Decimated samples held while a solve runs in another context (split
 *  scheduling; one is drained per push after it ends). */
#ifndef VPMS_MODAL_HOLD
#define VPMS_MODAL_HOLD 16
#endif

#if VPMS_MODAL_HOLD < 2 || VPMS_MODAL_HOLD > 1024
#error "VPMS_MODAL_HOLD must be in 2..1024"
#endif

#if VPMS_MODAL_BLOCKS < 8 || VPMS_MODAL_BLOCKS > 64 || (VPMS_MODAL_BLOCKS % 2) != 0
#error "VPMS_MODAL_BLOCKS must be even, in 8..64"
#endif

#define VPMS_MODAL_P (2 * VPMS_MODES)

/** Per-mode flags (bit set). */
#define VPMS_MODAL_F_VALID     0x01u  /**< the slot holds an identified mode */
#define VPMS_MODAL_F_CLOSE     0x02u  /**< another mode too close: may not be separable */
#define VPMS_MODAL_F_WARN_LOW  0x04u  /**< damping significantly below warn_damping */
#define VPMS_MODAL_F_WARN_TREND 0x08u /**< damping trend crosses warn_damping within the horizon */
#define VPMS_MODAL_F_SIGMA_BAD 0x10u  /**< sigma could not be computed (reported as NaN) */
#define VPMS_MODAL_F_WEAK      0x20u  /**< this solve's pole for the slot is not significant
                                           (sigma large against f or zeta): kept, uncertain */

/** Configuration (all fields checked by vpms_modal_init()). */
typedef struct {
    double rate_hz;        /**< input sample rate (Hz), 10..20000 */
    uint32_t decim;        /**< decimation factor, 1..1000; fs_d = rate_hz / decim >= 4 band_hi_hz / 1.6 */
    uint32_t fir_taps;     /**< anti-alias FIR length, odd, 3..VPMS_MODAL_FIR_MAX (1: none, decim must be 1) */
    double fir_cut_rel;    /**< FIR cutoff as a fraction of fs_d, in (0, 0.5] */
    uint32_t diff_order;   /**< differences taken at fs_d before the correlations, 0..2
                                (1: displacement -> velocity-like, flattens the spectrum so
                                that weaker high modes are not swamped by the first) */
    double band_lo_hz;     /**< modes reported from here (Hz), > 0 */
    double band_hi_hz;     /**< ... up to here (Hz), > band_lo_hz, < 0.5 fs_d */
    double zeta_max;       /**< poles with higher damping are not modes, (0, 1) */
    double sig_f_rel_max;  /**< significance: a pole is a mode only if freq_sigma / freq is
                                below this, (0, 1] (over-order poles that model the spectrum's
                                shape are broad and uncertain) */
    double sig_z_rel_max;  /**< ... and damping_sigma / damping below this, (0, 10] */
    double memory_s;       /**< correlation memory (s): exponential time constant; 0: no forgetting */
    uint32_t solve_every;  /**< decimated samples between solves, >= 1 */
    uint32_t solve_in_push;/**< 1: the push that makes a solve due runs it (one long tick);
                                0: it only marks it due, the caller runs vpms_modal_solve()
                                from a lower-priority context that never runs concurrently
                                with a push (real time: keeps the 1 kHz tick short) */
    double block_s;        /**< initial batch-means block length (s), >= 10 / fs_d; doubles when
                                VPMS_MODAL_BLOCKS blocks are full */
    double warmup_s;       /**< no modes reported before this much data (s), >= 0 */
    double match_rel;      /**< slot matching gate, relative frequency, (0, 1) */
    uint32_t max_miss;     /**< solves a slot survives without a match, >= 1 */
    double trend_memory_s; /**< damping-trend regression memory (s), > 0 */
    double warn_damping;   /**< warning threshold on the damping ratio, [0, 1) */
    double horizon_s;      /**< trend-warning horizon (s), >= 0 */
    double k_sigma;        /**< sigmas of margin in both warnings, >= 0 */
    double trend_min_s;    /**< the trend warning needs this much slot history (s), >= 0 */
    double skip_s;         /**< the first skip_s of input (s) are discarded (counted in none):
                                the source's start-up transient, e.g. ~20 s of filter
                                convergence behind vpms's outputs; >= 0, default 0 */
} vpms_modal_config_t;

/** One mode as reported. */
typedef struct {
    uint32_t flags;        /**< VPMS_MODAL_F_* */
    double freq_hz;        /**< undamped natural frequency (Hz) */
    double freq_sigma_hz;  /**< its 1-sigma (Hz) */
    double damping;        /**< damping ratio (-) */
    double damping_sigma;  /**< its 1-sigma (-) */
    double dir[3];         /**< unit mode-shape direction in the input frame (largest component > 0) */
    double trend_per_s;    /**< damping trend (1/s) */
    double trend_sigma_per_s; /**< its 1-sigma (approximate: the estimates' correlation time is memory_s) */
    double projected_damping; /**< damping projected horizon_s + memory_s ahead on the trend */
    double age_s;          /**< time since the slot was (re)assigned (s) */
} vpms_modal_mode_t;

/** The tracker's report. */
typedef struct {
    double time_s;         /**< input time of the last solve (s since init) */
    uint32_t n_valid;      /**< slots holding a mode */
    uint32_t n_solves;     /**< solves so far */
    uint32_t n_rejected;   /**< input samples rejected (non-finite), never used */
    uint32_t n_solve_fail; /**< solves that found no mode (singular fit, no significant pole) */
    uint32_t n_solve_late; /**< solves that fell due while the previous one was still pending
                                (solve_in_push 0: vpms_modal_solve() not called in time;
                                the pending one then uses the newer data) */
    uint32_t warn;         /**< OR of the modes' WARN flags */
    uint32_t n_hold_lost;  /**< decimated samples lost because a solve in another context
                                kept the hold (VPMS_MODAL_HOLD) full; 0 in a sound schedule */
    vpms_modal_mode_t mode[VPMS_MODES]; /**< slots, valid ones first, by frequency */
} vpms_modal_report_t;

/** One mode as the system output carries it (vpms_output_t.modal). */
typedef struct {
    uint32_t flags;           /**< VPMS_MODAL_F_* (0: empty slot, the numbers NaN) */
    double freq_hz;           /**< undamped natural frequency (Hz) */
    double freq_sigma_hz;     /**< its 1-sigma (Hz) */
    double damping;           /**< damping ratio (-) */
    double damping_sigma;     /**< its 1-sigma (-) */
    double trend_per_s;       /**< damping trend (1/s) */
    double projected_damping; /**< damping projected on the trend (vpms_modal_mode_t) */
} vpms_modal_brief_t;

/** The modal figures of an attached tracker in the system output
 *  (vpms_attach_modal in vpms.h). */
typedef struct {
    uint32_t attached;     /**< 1: a tracker is attached (else everything below is 0 / NaN) */
    uint32_t fresh;        /**< 1 at the tick a new solve appears (the block is copied from
                                the tracker's last solve at every tick) */
    uint32_t n_valid;      /**< modes held (valid slots come first, by frequency) */
    uint32_t warn;         /**< OR of the modes' WARN flags (flutter warning) */
    uint32_t n_solves;     /**< solves so far */
    uint32_t n_skipped;    /**< system ticks not fed to the tracker (output not valid) */
    double time_s;         /**< tracker time of the last solve (s of fed samples) */
    vpms_modal_brief_t mode[VPMS_MODES];
} vpms_modal_output_t;

/** Tracker state; members private. */
typedef struct {
    vpms_modal_config_t cfg;
    double fs_d;
    double fir[VPMS_MODAL_FIR_MAX];
    double in_ring[VPMS_MODAL_FIR_MAX][3];
    uint32_t in_pos, in_count, phase;
    double dprev[2][3];             /**< previous decimated samples (differencing) */
    uint32_t n_pre;                 /**< decimated samples before the first differenced one */
    double y_ring[VPMS_MODAL_LAGS + 1][3];
    uint32_t y_pos;
    uint64_t n_dec;                 /**< decimated samples so far */
    double lam;                     /**< forgetting factor per decimated sample */
    double s1, s2;                  /**< sums of weights and squared weights */
    double R[3][3][VPMS_MODAL_LAGS + 1];
    uint32_t k0;                    /**< first lag clear of the FIR (decimated samples) */
    uint32_t since_solve;
    uint32_t solve_due;             /**< a solve is pending (solve_in_push 0) */
    /* batch means of the trace correlation (sigma) */
    double blk_S[VPMS_MODAL_BLOCKS][VPMS_MODAL_LAGS + 1]; /**< weighted sums per completed block */
    double blk_W[VPMS_MODAL_BLOCKS];                       /**< weighted sample counts */
    uint32_t n_blk;
    double cur_S[VPMS_MODAL_LAGS + 1];
    uint32_t cur_n, blk_len;
    /* solve scratch (static, keeps the stack small) */
    double scr_e[VPMS_MODAL_BLOCKS][VPMS_MODAL_LAGS + 1];
    double scr_rt[VPMS_MODAL_LAGS + 1];
    double scr_mn[VPMS_MODAL_P * VPMS_MODAL_P], scr_mf[VPMS_MODAL_P * VPMS_MODAL_P];
    double scr_g[VPMS_MODAL_P * VPMS_MODAL_P], scr_rhs[VPMS_MODAL_P * 9];
    double scr_w[VPMS_MODAL_LAGS + 1];
    uint64_t n_in;                  /**< accepted input samples (after skip_s) */
    uint64_t n_skip;                /**< input samples still to discard (skip_s) */
    /* slots */
    uint32_t miss[VPMS_MODES];
    double t_start[VPMS_MODES];
    double tr_w[VPMS_MODES], tr_t[VPMS_MODES], tr_z[VPMS_MODES];
    double tr_tt[VPMS_MODES], tr_tz[VPMS_MODES];
    double weak_f[VPMS_MODES], weak_z[VPMS_MODES]; /**< last solve's insignificant in-band poles */
    uint32_t n_weak;
    vpms_modal_report_t rep;        /**< the solve's working report */
    /* Hand-off to the pushing context (split scheduling, one core: the push
     * preempts the solve, never the reverse): while `busy`, decimated samples
     * wait in the hold instead of touching the correlations the solve reads;
     * the solve publishes into pub[1 - pub_idx] (sorted) and then flips
     * pub_idx, so a reader in the push's context never sees a half-written
     * report. */
    volatile uint32_t busy;
    double hold[VPMS_MODAL_HOLD][3];
    uint64_t hold_in[VPMS_MODAL_HOLD];  /**< n_in when each held sample was made */
    uint32_t hold_head, hold_n;
    uint64_t n_in_corr;             /**< n_in of the last sample in the correlations (solve time) */
    vpms_modal_report_t pub[2];
    volatile uint32_t pub_idx;
    uint32_t n_rejected, n_solve_late, n_hold_lost; /**< the push's counters */
    uint32_t magic;                 /**< set by vpms_modal_init */
} vpms_modal_t;

/**
 * @brief Defaults for a 1 kHz input: decimation 20 (50 Hz), 121-tap FIR at
 *        0.36 fs_d, first difference, band 1.5..15 Hz, zeta_max 0.2,
 *        significance 2.5 % (f) and 0.6 (zeta), no forgetting, a solve every
 *        25 decimated samples (2 Hz), blocks of 2 s, warmup 10 s, slot gate
 *        10 %, 4 misses, trend memory 30 s after 20 s, warning at 1 %
 *        damping, horizon 20 s, 2 sigma, no input skipped.
 * @param[out] cfg filled (VPMS_E_NULL if NULL).
 */
vpms_status_t vpms_modal_default_config(vpms_modal_config_t *cfg);

/**
 * @brief Check cfg and start the tracker (all state cleared).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_CONFIG if a field is out of its range
 *         (m untouched).
 */
vpms_status_t vpms_modal_init(vpms_modal_t *m, const vpms_modal_config_t *cfg);

/**
 * @brief Feed one three-axis sample (m or m/s^2, the configured rate).
 *        Runs the decimation, the correlation update and, when due, a solve.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE (sample rejected, counted in
 *         n_rejected, nothing else changes).
 */
vpms_status_t vpms_modal_push(vpms_modal_t *m, const double x[3]);

/**
 * @brief Run the pending solve (solve_in_push 0; with 1 there is never one
 *        pending). Cost: see modal_solve_instr in make bench.
 *        May run in a lower-priority context than vpms_modal_push on the same
 *        core (the push preempting it): the pushes meanwhile hold their
 *        decimated samples (VPMS_MODAL_HOLD of them, then they are lost and
 *        counted) and vpms_modal_get / vpms_modal_get_output stay consistent.
 *        Never call it concurrently with itself, nor from a context that
 *        preempts a push.
 * @return VPMS_OK (solved, report updated); VPMS_E_NULL; VPMS_E_EMPTY (none due).
 */
vpms_status_t vpms_modal_solve(vpms_modal_t *m);

/**
 * @brief Copy the report of the last solve (valid slots first, by frequency)
 *        and the push's counters.
 * @return VPMS_OK; VPMS_E_NULL.
 */
vpms_status_t vpms_modal_get(const vpms_modal_t *m, vpms_modal_report_t *out);

/** 1 if a solve is due and not yet run (solve_in_push 0), else 0 (also for NULL). */
int vpms_modal_solve_due(const vpms_modal_t *m);

/** 1 if m went through a successful vpms_modal_init, else 0 (also for NULL). */
int vpms_modal_ready(const vpms_modal_t *m);

/**
 * @brief The compact figures of the last solve for the system output: fills
 *        out->attached = 1, n_valid, warn, n_solves, time_s and mode[]
 *        (fresh and n_skipped are the caller's, left as they are).
 * @return VPMS_OK; VPMS_E_NULL.
 */
vpms_status_t vpms_modal_get_output(const vpms_modal_t *m, vpms_modal_output_t *out);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_MODAL_H */
