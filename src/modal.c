/* Output-only modal tracker (modal.h): NExT correlations + LSCE poles, Bartlett
 * sigma, slot tracking, damping trend and flutter warnings. */
#include "vpms/modal.h"

#include <complex.h>
#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846
#define L VPMS_MODAL_LAGS
#define P VPMS_MODAL_P
/* Rows of the LS fit are k = P + k0 .. L: at most L - P + 1. */
#define NK_MAX (L - P + 1)
#define ABERTH_ITERS 80

typedef double complex cplx;
#define JI ((cplx)I)
#define DNAN ((double)NAN)
#define MODAL_MAGIC 0x4d4f4441u /* "MODA" */

/* Keeps the compiler from moving memory accesses across the busy / pub_idx
 * hand-off (volatile orders only the volatile accesses themselves). One core:
 * no hardware barrier needed. */
#if defined(__GNUC__)
#define COMPILER_BARRIER() __asm__ __volatile__("" ::: "memory")
#else
#define COMPILER_BARRIER() ((void)0)
#endif

static int finite3(const double x[3])
{
    return isfinite(x[0]) && isfinite(x[1]) && isfinite(x[2]);
}

vpms_status_t vpms_modal_default_config(vpms_modal_config_t *cfg)
{
    if (cfg == NULL) {
        return VPMS_E_NULL;
    }
    memset(cfg, 0, sizeof *cfg);
    cfg->rate_hz = 1000.0;
    cfg->decim = 20u;
    cfg->fir_taps = 121u;
    cfg->fir_cut_rel = 0.36;
    cfg->diff_order = 1u;
    cfg->band_lo_hz = 1.5;
    cfg->band_hi_hz = 15.0;
    cfg->zeta_max = 0.2;
    cfg->sig_f_rel_max = 0.025;
    cfg->sig_z_rel_max = 1.0;
    cfg->memory_s = 0.0;
    cfg->solve_every = 25u;
    cfg->solve_in_push = 1u;
    cfg->block_s = 2.0;
    cfg->warmup_s = 10.0;
    cfg->match_rel = 0.1;
    cfg->max_miss = 4u;
    cfg->trend_memory_s = 30.0;
    cfg->warn_damping = 0.01;
    cfg->horizon_s = 20.0;
    cfg->k_sigma = 2.0;
    cfg->trend_min_s = 20.0;
    return VPMS_OK;
}

static int config_ok(const vpms_modal_config_t *c)
{
    if (!(c->rate_hz >= 10.0 && c->rate_hz <= 20000.0) || c->decim < 1u || c->decim > 1000u) {
        return 0;
    }
    const double fs_d = c->rate_hz / (double)c->decim;
    const uint32_t k0 = (c->fir_taps - 1u + c->decim - 1u) / c->decim + 1u + c->diff_order;
    return c->fir_taps >= 1u && c->fir_taps <= VPMS_MODAL_FIR_MAX && (c->fir_taps % 2u) == 1u
        && (c->fir_taps > 1u || c->decim == 1u)
        && c->fir_cut_rel > 0.0 && c->fir_cut_rel <= 0.5 && c->diff_order <= 2u
        && c->band_lo_hz > 0.0 && c->band_hi_hz > c->band_lo_hz && c->band_hi_hz < 0.5 * fs_d
        && c->zeta_max > 0.0 && c->zeta_max < 1.0
        && c->sig_f_rel_max > 0.0 && c->sig_f_rel_max <= 1.0
        && c->sig_z_rel_max > 0.0 && c->sig_z_rel_max <= 10.0
        && c->memory_s >= 0.0 && isfinite(c->memory_s)
        && c->solve_every >= 1u && c->solve_every <= 1000000u && c->solve_in_push <= 1u
        && c->block_s * fs_d >= 10.0 && c->block_s * fs_d <= 1.0e6
        && c->warmup_s >= 0.0 && isfinite(c->warmup_s)
        && c->match_rel > 0.0 && c->match_rel < 1.0
        && c->max_miss >= 1u
        && c->trend_memory_s > 0.0 && isfinite(c->trend_memory_s)
        && c->warn_damping >= 0.0 && c->warn_damping < 1.0
        && c->horizon_s >= 0.0 && isfinite(c->horizon_s)
        && c->k_sigma >= 0.0 && isfinite(c->k_sigma)
        && c->trend_min_s >= 0.0 && isfinite(c->trend_min_s)
        && c->skip_s >= 0.0 && c->skip_s <= 1.0e6
        /* enough LS rows for the P unknowns, with margin */
        && P + k0 + P + 4u <= (uint32_t)L;
}

vpms_status_t vpms_modal_init(vpms_modal_t *m, const vpms_modal_config_t *cfg)
{
    if (m == NULL || cfg == NULL) {
        return VPMS_E_NULL;
    }
    if (!config_ok(cfg)) {
        return VPMS_E_CONFIG;
    }
    memset(m, 0, sizeof *m);
    m->cfg = *cfg;
    m->fs_d = cfg->rate_hz / (double)cfg->decim;
    /* Windowed-sinc low-pass (Hamming), unit DC gain. */
    const uint32_t n = cfg->fir_taps;
    const double fc = cfg->fir_cut_rel * m->fs_d / cfg->rate_hz; /* cycles/sample */
    double sum = 0.0;
    for (uint32_t i = 0; i < n; ++i) {
        const double t = (double)i - 0.5 * (double)(n - 1u);
        const double s = t == 0.0 ? 2.0 * fc : sin(2.0 * PI * fc * t) / (PI * t);
        const double w = n > 1u ? 0.54 - 0.46 * cos(2.0 * PI * (double)i / (double)(n - 1u)) : 1.0;
        m->fir[i] = s * w;
        sum += m->fir[i];
    }
    for (uint32_t i = 0; i < n; ++i) {
        m->fir[i] /= sum;
    }
    m->k0 = (n - 1u + cfg->decim - 1u) / cfg->decim + 1u + cfg->diff_order;
    m->n_skip = (uint64_t)(cfg->skip_s * cfg->rate_hz + 0.5);
    m->blk_len = (uint32_t)(cfg->block_s * m->fs_d + 0.5);
    m->lam = cfg->memory_s > 0.0 ? exp(-1.0 / (m->fs_d * cfg->memory_s)) : 1.0;
    for (int i = 0; i < VPMS_MODES; ++i) {
        m->rep.mode[i].freq_hz = DNAN;
        m->rep.mode[i].damping = DNAN;
    }
    m->pub[0] = m->rep;
    m->pub[1] = m->rep;
    m->magic = MODAL_MAGIC;
    return VPMS_OK;
}

/* ---- small dense helpers -------------------------------------------------- */

/* Cholesky solve of the n x n SPD system A x = b (A row-major, destroyed),
 * nrhs right-hand sides in b (n x nrhs, row-major), overwritten by x.
 * Returns 0, or -1 if A is not positive definite. */
static int chol_solve(double *A, size_t n, double *b, size_t nrhs)
{
    for (size_t j = 0; j < n; ++j) {
        double d = A[j * n + j];
        for (size_t k = 0; k < j; ++k) {
            d -= A[j * n + k] * A[j * n + k];
        }
        if (!(d > 0.0)) {
            return -1;
        }
        d = sqrt(d);
        A[j * n + j] = d;
        for (size_t i = j + 1; i < n; ++i) {
            double s = A[i * n + j];
            for (size_t k = 0; k < j; ++k) {
                s -= A[i * n + k] * A[j * n + k];
            }
            A[i * n + j] = s / d;
        }
    }
    for (size_t r = 0; r < nrhs; ++r) {
        for (size_t i = 0; i < n; ++i) {
            double s = b[i * nrhs + r];
            for (size_t k = 0; k < i; ++k) {
                s -= A[i * n + k] * b[k * nrhs + r];
            }
            b[i * nrhs + r] = s / A[i * n + i];
        }
        for (size_t ii = n; ii-- > 0;) {
            double s = b[ii * nrhs + r];
            for (size_t k = ii + 1; k < n; ++k) {
                s -= A[k * n + ii] * b[k * nrhs + r];
            }
            b[ii * nrhs + r] = s / A[ii * n + ii];
        }
    }
    return 0;
}

/* Mirror the lower triangle of the n x n normal matrix A into the upper and
 * add a ridge of 1e-12 of its mean diagonal (guards a rank-deficient fit:
 * the AR order exceeds twice the number of modes present). */
static void sym_ridge(double *A, size_t n)
{
    double tr = 0.0;
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < i; ++j) {
            A[j * n + i] = A[i * n + j];
        }
        tr += A[i * n + i];
    }
    for (size_t i = 0; i < n; ++i) {
        A[i * n + i] += 1e-12 * tr / (double)n;
    }
}

/* Roots of z^n + c[0] z^(n-1) + ... + c[n-1] by the Aberth-Ehrlich iteration
 * (fixed iteration bound, stops early when every correction is tiny). */
static void poly_roots(const double *c, size_t n, cplx *z)
{
    double rad = 0.0;
    for (size_t i = 0; i < n; ++i) {
        const double a = fabs(c[i]);
        rad = a > rad ? a : rad;
    }
    rad = rad < 1.0 ? rad : 1.0;  /* poles of a stable fit lie inside the unit circle */
    rad = rad > 0.5 ? rad : 0.5;
    for (size_t i = 0; i < n; ++i) {
        const double ang = 2.0 * PI * ((double)i + 0.25) / (double)n + 0.3;
        z[i] = rad * (cos(ang) + sin(ang) * JI);
    }
    for (int it = 0; it < ABERTH_ITERS; ++it) {
        double worst = 0.0;
        for (size_t i = 0; i < n; ++i) {
            cplx p = 1.0, dp = 0.0;
            for (size_t k = 0; k < n; ++k) {
                dp = dp * z[i] + p;
                p = p * z[i] + c[k];
            }
            if (cabs(dp) == 0.0) {
                continue;
            }
            const cplx w = p / dp;
            cplx s = 0.0;
            for (size_t j = 0; j < n; ++j) {
                if (j != i) {
                    const cplx d = z[i] - z[j];
                    if (cabs(d) > 0.0) {
                        s += 1.0 / d;
                    }
                }
            }
            const cplx den = 1.0 - w * s;
            const cplx step = cabs(den) > 0.0 ? w / den : w;
            z[i] -= step;
            const double rel = cabs(step) / (cabs(z[i]) + 1e-300);
            worst = rel > worst ? rel : worst;
        }
        if (worst < 1e-14) {
            break;
        }
    }
}

/* ---- the solve -------------------------------------------------------------- */

typedef struct {
    double f, z, sf, sz, dir[3];
    int sigma_ok;
    int weak;               /* not significant: may only update a slot that exists */
} cand_t;

/* Weighted batch-means variance of the linear functional w^T e over the
 * completed blocks (NaN with fewer than 4 effective blocks). */
static double batch_var(const vpms_modal_t *m, const double *w, size_t nk,
                        double wsum, double b_eff)
{
    if (!(b_eff >= 4.0)) {
        return DNAN;
    }
    double d[VPMS_MODAL_BLOCKS], mu = 0.0;
    for (uint32_t b = 0; b < m->n_blk; ++b) {
        double s = 0.0;
        for (size_t k = 0; k < nk; ++k) {
            s += w[k] * m->scr_e[b][k];
        }
        d[b] = s;
        mu += m->blk_W[b] * s;
    }
    mu /= wsum;
    double v = 0.0;
    for (uint32_t b = 0; b < m->n_blk; ++b) {
        const double e = m->blk_W[b] * (d[b] - mu);
        v += e * e;
    }
    return v / (wsum * wsum) * b_eff / (b_eff - 1.0);
}

static void add_weak(vpms_modal_t *m, double f, double zeta)
{
    if (m->n_weak < VPMS_MODES) {
        m->weak_f[m->n_weak] = f;
        m->weak_z[m->n_weak] = zeta;
        m->n_weak++;
    }
}

static size_t solve(vpms_modal_t *m, cand_t *cand)
{
    const size_t k0 = m->k0;
    const size_t kfirst = P + k0;
    const size_t nk = (size_t)L - kfirst + 1u;
    const double inv_s1 = 1.0 / m->s1;
    double *const rt = m->scr_rt;
    for (size_t k = 0; k <= L; ++k) {
        rt[k] = (m->R[0][0][k] + m->R[1][1][k] + m->R[2][2][k]) * inv_s1;
    }
    if (!(rt[0] > 0.0)) {
        return 0;
    }
    const double sc = 1.0 / rt[0];
    /* Normal equations of r(k) + sum a_i r(k-i) = 0. */
    double *const Mn = m->scr_mn, *const Mf = m->scr_mf;
    double g[P];
    memset(Mn, 0, sizeof m->scr_mn);
    memset(g, 0, sizeof g);
    for (size_t k = kfirst; k <= L; ++k) {
        for (size_t i = 0; i < P; ++i) {
            const double ai = rt[k - i - 1u] * sc;
            g[i] -= ai * rt[k] * sc;
            for (size_t j = 0; j <= i; ++j) {
                Mn[i * P + j] += ai * rt[k - j - 1u] * sc;
            }
        }
    }
    sym_ridge(Mn, P);
    memcpy(Mf, Mn, sizeof m->scr_mf);
    double a[P];
    memcpy(a, g, sizeof a);
    if (chol_solve(Mf, P, a, 1u) != 0) {
        return 0;
    }
    for (size_t i = 0; i < P; ++i) {
        if (!isfinite(a[i])) {
            return 0;
        }
    }
    cplx z[P];
    poly_roots(a, P, z);
    m->n_weak = 0;

    /* Batch means: each completed block's equation errors with this fit,
     * e_b(k) = sum_i a_i r_b(k - i) (a_0 = 1), r_b the block's mean trace
     * correlation. Their weighted scatter is the sampling scatter of the
     * full-record errors (sigma below). */
    const uint32_t nblk = m->n_blk;
    for (uint32_t b = 0; b < nblk; ++b) {
        const double ib = sc / m->blk_W[b];
        for (size_t k = kfirst; k <= L; ++k) {
            double s = m->blk_S[b][k] * ib;
            for (size_t i = 0; i < P; ++i) {
                s += a[i] * m->blk_S[b][k - i - 1u] * ib;
            }
            m->scr_e[b][k - kfirst] = s;
        }
    }
    double wsum = 0.0, w2sum = 0.0;
    for (uint32_t b = 0; b < nblk; ++b) {
        wsum += m->blk_W[b];
        w2sum += m->blk_W[b] * m->blk_W[b];
    }
    const double b_eff = w2sum > 0.0 ? wsum * wsum / w2sum : 0.0;

    /* Residue fit of every R_ab on the poles (directions). */
    size_t nb = 0;
    int bidx[P];            /* root index per basis pair/real */
    int bkind[P];           /* 0: Re part, 1: Im part, 2: real root */
    for (size_t i = 0; i < P && nb < P; ++i) {
        const double im = cimag(z[i]);
        if (fabs(im) <= 1e-9 * cabs(z[i])) {
            bidx[nb] = (int)i;
            bkind[nb++] = 2;
        } else if (im > 0.0 && nb + 1u < P + 1u) {
            bidx[nb] = (int)i;
            bkind[nb++] = 0;
            if (nb < P) {
                bidx[nb] = (int)i;
                bkind[nb++] = 1;
            }
        }
    }
    double *const G = m->scr_g, *const rhs = m->scr_rhs;
    memset(G, 0, sizeof m->scr_g);
    memset(rhs, 0, sizeof m->scr_rhs);
    cplx zpow[P];                       /* z^k per basis, by repeated products */
    for (size_t b = 0; b < nb; ++b) {
        zpow[b] = 1.0;
        for (size_t k = 0; k < k0; ++k) {
            zpow[b] *= z[bidx[b]];
        }
    }
    for (size_t k = k0; k <= L; ++k) {
        double row[P];
        for (size_t b = 0; b < nb; ++b) {
            row[b] = bkind[b] == 1 ? cimag(zpow[b]) : creal(zpow[b]);
            zpow[b] *= z[bidx[b]];
        }
        for (size_t i = 0; i < nb; ++i) {
            for (size_t j = 0; j <= i; ++j) {
                G[i * nb + j] += row[i] * row[j];
            }
            for (int ab = 0; ab < 9; ++ab) {
                rhs[i * 9 + (size_t)ab] += row[i] * m->R[ab / 3][ab % 3][k] * inv_s1 * sc;
            }
        }
    }
    int res_ok = 0;
    if (nb > 0) {
        sym_ridge(G, nb);
        res_ok = chol_solve(G, nb, rhs, 9u) == 0;
    }

    size_t nc = 0;
    for (size_t b = 0; b < nb; ++b) {
        if (bkind[b] != 0) {
            continue;
        }
        const cplx zi = z[bidx[b]];
        const double r = cabs(zi);
        if (!(r > 0.0) || !(r < 1.0)) {
            continue;
        }
        const cplx s = (log(r) + carg(zi) * JI) * m->fs_d;
        const double as = cabs(s);
        const double f = as / (2.0 * PI), zeta = -creal(s) / as;
        if (!(f >= m->cfg.band_lo_hz && f <= m->cfg.band_hi_hz && zeta > 0.0
              && zeta < m->cfg.zeta_max)) {
            continue;
        }
        cand_t *c = &cand[nc++];
        c->f = f;
        c->z = zeta;
        /* gradients of f and zeta with respect to a_1..a_P */
        cplx dpz = 0.0, pz = 1.0;
        for (size_t k = 0; k < P; ++k) {
            dpz = dpz * zi + pz;
            pz = pz * zi + a[k];
        }
        double gf[P], gz[P];
        cplx zp = 1.0 / zi;                 /* z^(P-1-j) for j = P-1 .. 0 */
        for (size_t jj = P; jj-- > 0;) {
            const size_t j = jj;
            zp *= zi;
            const cplx dz = -zp / dpz;      /* dz/da_(j+1) = -z^(P-1-j) / A'(z) */
            const cplx ds = dz / zi * m->fs_d;
            const double re_sds = creal(conj(s) * ds);
            gf[j] = re_sds / (as * 2.0 * PI);
            gz[j] = -creal(ds) / as + creal(s) * re_sds / (as * as * as);
        }
        /* w = A Mn^-1 g for each quantity; variance = w^T C w / N */
        double hv[P * 2];
        for (size_t j = 0; j < P; ++j) {
            hv[j * 2] = gf[j];
            hv[j * 2 + 1] = gz[j];
        }
        memcpy(Mf, Mn, sizeof m->scr_mf);
        double var[2] = {DNAN, DNAN};
        if (chol_solve(Mf, P, hv, 2u) == 0) {
            for (int q = 0; q < 2; ++q) {
                double *const w = m->scr_w;
                for (size_t k = kfirst; k <= L; ++k) {
                    double s2 = 0.0;
                    for (size_t i = 0; i < P; ++i) {
                        s2 += rt[k - i - 1u] * sc * hv[i * 2 + (size_t)q];
                    }
                    w[k - kfirst] = s2;
                }
                var[q] = batch_var(m, w, nk, wsum, b_eff);
            }
        }
        c->sigma_ok = var[0] >= 0.0 && var[1] >= 0.0 && isfinite(var[0]) && isfinite(var[1]);
        c->sf = c->sigma_ok ? sqrt(var[0]) : DNAN;
        c->sz = c->sigma_ok ? sqrt(var[1]) : DNAN;
        c->weak = !(c->sf < m->cfg.sig_f_rel_max * f) || !(c->sz < m->cfg.sig_z_rel_max * zeta);
        if (!c->sigma_ok) {
            --nc;      /* no sigma (yet): kept aside for CLOSE */
            add_weak(m, f, zeta);
            continue;
        }
        /* direction from the residues of the pair at basis b (Re) and b+1 (Im) */
        c->dir[0] = c->dir[1] = c->dir[2] = DNAN;
        if (res_ok && b + 1u < nb) {
            cplx cr[9];
            for (int ab = 0; ab < 9; ++ab) {
                cr[ab] = rhs[b * 9 + (size_t)ab] - rhs[(b + 1u) * 9 + (size_t)ab] * JI;
            }
            int ref = 0;
            for (int q = 1; q < 3; ++q) {
                if (cabs(cr[q * 4]) > cabs(cr[ref * 4])) {
                    ref = q;
                }
            }
            const cplx crr = cr[ref * 4];
            double d[3], n2 = 0.0;
            for (int q = 0; q < 3; ++q) {
                d[q] = cabs(crr) > 0.0 ? creal(cr[q * 3 + ref] * conj(crr)) / cabs(crr) : 0.0;
                n2 += d[q] * d[q];
            }
            if (n2 > 0.0) {
                int big = 0;
                for (int q = 1; q < 3; ++q) {
                    if (fabs(d[q]) > fabs(d[big])) {
                        big = q;
                    }
                }
                const double sgn = d[big] < 0.0 ? -1.0 : 1.0;
                for (int q = 0; q < 3; ++q) {
                    c->dir[q] = sgn * d[q] / sqrt(n2);
                }
            }
        }
    }
    return nc;
}

/* ---- slots, trend, warnings ---------------------------------------------- */

static void slot_clear(vpms_modal_t *m, int s)
{
    memset(&m->rep.mode[s], 0, sizeof m->rep.mode[s]);
    m->rep.mode[s].freq_hz = DNAN;
    m->rep.mode[s].damping = DNAN;
    m->miss[s] = 0;
    m->tr_w[s] = m->tr_t[s] = m->tr_z[s] = m->tr_tt[s] = m->tr_tz[s] = 0.0;
}

static void slot_update(vpms_modal_t *m, int s, const cand_t *c, double t, double dt_solve)
{
    vpms_modal_mode_t *o = &m->rep.mode[s];
    const vpms_modal_config_t *cfg = &m->cfg;
    if (!(o->flags & VPMS_MODAL_F_VALID)) {
        slot_clear(m, s);
        m->t_start[s] = t;
    }
    o->flags = VPMS_MODAL_F_VALID | (c->sigma_ok ? 0u : VPMS_MODAL_F_SIGMA_BAD)
             | (c->weak ? VPMS_MODAL_F_WEAK : 0u);
    o->freq_hz = c->f;
    o->damping = c->z;
    o->freq_sigma_hz = c->sf;
    o->damping_sigma = c->sz;
    for (int q = 0; q < 3; ++q) {
        o->dir[q] = c->dir[q];
    }
    m->miss[s] = 0;
    o->age_s = t - m->t_start[s];
    /* Exponentially forgotten weighted regression of zeta on (t - t_start),
     * each estimate weighted by 1 / sigma^2 (early, noisy estimates count
     * little). Successive estimates share data over ~memory_s, so the
     * white-error slope variance 1 / Sxx is scaled by the number of solves
     * in that span. */
    const double mu = exp(-dt_solve / cfg->trend_memory_s);
    const double tt = o->age_s;
    const double wt = c->sigma_ok && c->sz > 0.0 ? 1.0 / (c->sz * c->sz) : 0.0;
    m->tr_w[s] = mu * m->tr_w[s] + wt;
    m->tr_t[s] = mu * m->tr_t[s] + wt * tt;
    m->tr_z[s] = mu * m->tr_z[s] + wt * c->z;
    m->tr_tt[s] = mu * m->tr_tt[s] + wt * tt * tt;
    m->tr_tz[s] = mu * m->tr_tz[s] + wt * tt * c->z;
    const double w = m->tr_w[s];
    const double ahead = cfg->horizon_s + cfg->memory_s;
    o->trend_per_s = 0.0;
    o->trend_sigma_per_s = DNAN;
    o->projected_damping = c->z;
    if (w > 0.0) {
        const double tm = m->tr_t[s] / w, zm = m->tr_z[s] / w;
        const double sxx = m->tr_tt[s] - w * tm * tm;
        const double sxz = m->tr_tz[s] - w * tm * zm;
        if (sxx > 0.0 && o->age_s > 2.0 * dt_solve) {
            const double slope = sxz / sxx;
            const double corr_t = cfg->memory_s > 0.0 ? cfg->memory_s : o->age_s;
            const double nc = corr_t / dt_solve > 1.0 ? corr_t / dt_solve : 1.0;
            const double vslope = nc / sxx;
            const double sz = c->sigma_ok ? c->sz : 0.0;
            o->trend_per_s = slope;
            o->trend_sigma_per_s = sqrt(vslope);
            o->projected_damping = zm + slope * (tt - tm) + slope * ahead;
            const double sp = sqrt(sz * sz + ahead * ahead * vslope);
            if (c->sigma_ok && o->age_s >= cfg->trend_min_s
                && slope + cfg->k_sigma * o->trend_sigma_per_s < 0.0
                && o->projected_damping + cfg->k_sigma * sp < cfg->warn_damping) {
                o->flags |= VPMS_MODAL_F_WARN_TREND;
            }
        }
    }
    if (c->sigma_ok && c->z + cfg->k_sigma * c->sz < cfg->warn_damping) {
        o->flags |= VPMS_MODAL_F_WARN_LOW;
    }
}

static void track(vpms_modal_t *m, cand_t *cand, size_t nc)
{
    const double t = (double)m->n_in_corr / m->cfg.rate_hz;
    const double dt_solve = (double)m->cfg.solve_every / m->fs_d;
    int used[VPMS_MODES], matched[VPMS_MODES];
    for (int i = 0; i < VPMS_MODES; ++i) {
        used[i] = matched[i] = 0;
    }
    /* greedy nearest matching of valid slots to candidates */
    for (int round = 0; round < VPMS_MODES; ++round) {
        double best = m->cfg.match_rel;
        int bs = -1, bc = -1;
        for (int s = 0; s < VPMS_MODES; ++s) {
            if (matched[s] || !(m->rep.mode[s].flags & VPMS_MODAL_F_VALID)) {
                continue;
            }
            for (size_t c = 0; c < nc; ++c) {
                if (used[c]) {
                    continue;
                }
                const double d = fabs(cand[c].f - m->rep.mode[s].freq_hz) / m->rep.mode[s].freq_hz;
                if (d < best) {
                    best = d;
                    bs = s;
                    bc = (int)c;
                }
            }
        }
        if (bs < 0) {
            break;
        }
        matched[bs] = 1;
        used[bc] = 1;
        slot_update(m, bs, &cand[bc], t, dt_solve);
    }
    for (int s = 0; s < VPMS_MODES; ++s) {
        if (!matched[s] && (m->rep.mode[s].flags & VPMS_MODAL_F_VALID)) {
            if (++m->miss[s] >= m->cfg.max_miss) {
                slot_clear(m, s);
            }
        }
    }
    for (size_t c = 0; c < nc; ++c) {
        if (used[c]) {
            continue;
        }
        if (cand[c].weak) {           /* never opens a slot; kept aside for CLOSE */
            add_weak(m, cand[c].f, cand[c].z);
            continue;
        }
        for (int s = 0; s < VPMS_MODES; ++s) {
            if (!(m->rep.mode[s].flags & VPMS_MODAL_F_VALID)) {
                slot_update(m, s, &cand[c], t, dt_solve);
                break;
            }
        }
    }
    /* close-mode flags and the summary */
    uint32_t nv = 0, warn = 0;
    for (int s = 0; s < VPMS_MODES; ++s) {
        vpms_modal_mode_t *o = &m->rep.mode[s];
        if (!(o->flags & VPMS_MODAL_F_VALID)) {
            continue;
        }
        ++nv;
        o->flags &= ~VPMS_MODAL_F_CLOSE;
        for (int r = 0; r < VPMS_MODES; ++r) {
            const vpms_modal_mode_t *q = &m->rep.mode[r];
            if (r == s || !(q->flags & VPMS_MODAL_F_VALID)) {
                continue;
            }
            const double df = fabs(o->freq_hz - q->freq_hz);
            const double sg = sqrt(o->freq_sigma_hz * o->freq_sigma_hz
                                   + q->freq_sigma_hz * q->freq_sigma_hz);
            if (df < o->damping * o->freq_hz + q->damping * q->freq_hz || !(df >= 3.0 * sg)) {
                o->flags |= VPMS_MODAL_F_CLOSE;
            }
        }
        /* an in-band pole too uncertain to be reported, near this mode: the
         * two may be one unresolved pair */
        for (uint32_t r = 0; r < m->n_weak; ++r) {
            const double df = fabs(o->freq_hz - m->weak_f[r]);
            if (df < m->cfg.match_rel * o->freq_hz) {
                o->flags |= VPMS_MODAL_F_CLOSE;
            }
        }
        warn |= o->flags & (VPMS_MODAL_F_WARN_LOW | VPMS_MODAL_F_WARN_TREND);
    }
    m->rep.n_valid = nv;
    m->rep.warn = warn;
    m->rep.time_s = t;
}

/* Close the current batch-means block: decay the stored ones (forgetting),
 * merge neighbours when full (block length doubles), store it. */
static void block_done(vpms_modal_t *m)
{
    const double dec = m->lam < 1.0 ? pow(m->lam, (double)m->cur_n) : 1.0;
    for (uint32_t b = 0; b < m->n_blk; ++b) {
        m->blk_W[b] *= dec;
        for (size_t k = 0; k <= L; ++k) {
            m->blk_S[b][k] *= dec;
        }
    }
    if (m->n_blk == VPMS_MODAL_BLOCKS) {
        for (uint32_t b = 0; b < VPMS_MODAL_BLOCKS / 2; ++b) {
            m->blk_W[b] = m->blk_W[2u * b] + m->blk_W[2u * b + 1u];
            for (size_t k = 0; k <= L; ++k) {
                m->blk_S[b][k] = m->blk_S[2u * b][k] + m->blk_S[2u * b + 1u][k];
            }
        }
        m->n_blk = VPMS_MODAL_BLOCKS / 2;
        m->blk_len *= 2u;
    }
    m->blk_W[m->n_blk] = (double)m->cur_n;
    memcpy(m->blk_S[m->n_blk], m->cur_S, sizeof m->cur_S);
    m->n_blk++;
    memset(m->cur_S, 0, sizeof m->cur_S);
    m->cur_n = 0;
}

static void run_solve(vpms_modal_t *m);

/* One differenced decimated sample into the correlations (never while busy). */
static void corr_update(vpms_modal_t *m, const double y[3], uint64_t n_in)
{
    m->n_in_corr = n_in;
    m->y_pos = (m->y_pos + 1u) % (L + 1u);
    for (int a = 0; a < 3; ++a) {
        m->y_ring[m->y_pos][a] = y[a];
    }
    m->n_dec++;
    const double lam = m->lam;
    m->s1 = lam * m->s1 + 1.0;
    m->s2 = lam * lam * m->s2 + 1.0;
    const uint64_t kmax = m->n_dec - 1u < (uint64_t)L ? m->n_dec - 1u : (uint64_t)L;
    for (size_t k = 0; k <= L; ++k) {
        const double *yo = m->y_ring[(m->y_pos + (L + 1u) - k) % (L + 1u)];
        const double use = k <= kmax ? 1.0 : 0.0;
        for (int a = 0; a < 3; ++a) {
            const double ya = y[a] * use;
            for (int b = 0; b < 3; ++b) {
                m->R[a][b][k] = lam * m->R[a][b][k] + ya * yo[b];
            }
        }
        m->cur_S[k] += use * (y[0] * yo[0] + y[1] * yo[1] + y[2] * yo[2]);
    }
    if (++m->cur_n >= m->blk_len) {
        block_done(m);
    }
    if (++m->since_solve >= m->cfg.solve_every) {
        m->since_solve = 0;
        if ((double)m->n_dec / m->fs_d >= m->cfg.warmup_s && m->n_dec > (uint64_t)L) {
            if (m->solve_due) {
                m->n_solve_late++;
            }
            m->solve_due = 1u;
            if (m->cfg.solve_in_push) {
                run_solve(m);
            }
        }
    }
}

/* Differencing, then the correlations, or the hold while a solve runs (or
 * older samples still wait there: order is kept). */
static void decimated(vpms_modal_t *m, const double yin[3])
{
    double y[3];
    for (int a = 0; a < 3; ++a) {
        const double d1 = yin[a] - m->dprev[0][a];
        const double d2 = d1 - (m->dprev[0][a] - m->dprev[1][a]);
        y[a] = m->cfg.diff_order == 0u ? yin[a] : (m->cfg.diff_order == 1u ? d1 : d2);
        m->dprev[1][a] = m->dprev[0][a];
        m->dprev[0][a] = yin[a];
    }
    if (m->n_pre < m->cfg.diff_order) {
        m->n_pre++;
        return;
    }
    if (m->busy || m->hold_n > 0u) {
        if (m->hold_n == VPMS_MODAL_HOLD) {
            m->n_hold_lost++;
            return;
        }
        const uint32_t j = (m->hold_head + m->hold_n) % VPMS_MODAL_HOLD;
        for (int a = 0; a < 3; ++a) {
            m->hold[j][a] = y[a];
        }
        m->hold_in[j] = m->n_in;
        m->hold_n++;
        return;
    }
    corr_update(m, y, m->n_in);
}

/* Publish the working report, valid slots first by frequency (insertion
 * sort, VPMS_MODES elements), into the buffer readers do not look at. */
static void publish(vpms_modal_t *m)
{
    const uint32_t nx = 1u - m->pub_idx;
    vpms_modal_report_t *out = &m->pub[nx];
    *out = m->rep;
    for (int i = 1; i < VPMS_MODES; ++i) {
        const vpms_modal_mode_t key = out->mode[i];
        int j = i - 1;
        while (j >= 0) {
            const vpms_modal_mode_t *q = &out->mode[j];
            const int kv = (key.flags & VPMS_MODAL_F_VALID) != 0;
            const int qv = (q->flags & VPMS_MODAL_F_VALID) != 0;
            if (!(kv && (!qv || key.freq_hz < q->freq_hz))) {
                break;
            }
            out->mode[j + 1] = out->mode[j];
            --j;
        }
        out->mode[j + 1] = key;
    }
    COMPILER_BARRIER();
    m->pub_idx = nx;
}

static void run_solve(vpms_modal_t *m)
{
    m->busy = 1u;
    COMPILER_BARRIER();
    cand_t cand[VPMS_MODES];
    const size_t nc = solve(m, cand);
    m->rep.n_solves++;
    if (nc == 0) {
        m->rep.n_solve_fail++;
    }
    track(m, cand, nc);
    m->solve_due = 0u;
    publish(m);
    COMPILER_BARRIER();
    m->busy = 0u;
}

vpms_status_t vpms_modal_solve(vpms_modal_t *m)
{
    if (m == NULL) {
        return VPMS_E_NULL;
    }
    if (!m->solve_due) {
        return VPMS_E_EMPTY;
    }
    run_solve(m);
    return VPMS_OK;
}

int vpms_modal_solve_due(const vpms_modal_t *m)
{
    return m != NULL && m->solve_due != 0u;
}

int vpms_modal_ready(const vpms_modal_t *m)
{
    return m != NULL && m->magic == MODAL_MAGIC;
}

vpms_status_t vpms_modal_push(vpms_modal_t *m, const double x[3])
{
    if (m == NULL || x == NULL) {
        return VPMS_E_NULL;
    }
    if (!finite3(x)) {
        m->n_rejected++;
        return VPMS_E_NONFINITE;
    }
    if (m->n_skip > 0u) {
        m->n_skip--;
        return VPMS_OK;
    }
    /* a solve in another context has ended: one held sample per push catches up */
    if (!m->busy && m->hold_n > 0u) {
        corr_update(m, m->hold[m->hold_head], m->hold_in[m->hold_head]);
        m->hold_head = (m->hold_head + 1u) % VPMS_MODAL_HOLD;
        m->hold_n--;
    }
    const uint32_t n = m->cfg.fir_taps;
    m->in_pos = (m->in_pos + 1u) % n;
    for (int a = 0; a < 3; ++a) {
        m->in_ring[m->in_pos][a] = x[a];
    }
    m->n_in++;
    if (m->in_count < n) {
        m->in_count++;
    }
    if (++m->phase < m->cfg.decim) {
        return VPMS_OK;
    }
    m->phase = 0;
    if (m->in_count < n) {
        return VPMS_OK;
    }
    double y[3] = {0.0, 0.0, 0.0};
    uint32_t idx = m->in_pos;
    for (uint32_t j = 0; j < n; ++j) {
        const double h = m->fir[j];
        y[0] += h * m->in_ring[idx][0];
        y[1] += h * m->in_ring[idx][1];
        y[2] += h * m->in_ring[idx][2];
        idx = idx == 0u ? n - 1u : idx - 1u;
    }
    decimated(m, y);
    return VPMS_OK;
}

vpms_status_t vpms_modal_get(const vpms_modal_t *m, vpms_modal_report_t *out)
{
    if (m == NULL || out == NULL) {
        return VPMS_E_NULL;
    }
    *out = m->pub[m->pub_idx];
    out->n_rejected = m->n_rejected;
    out->n_solve_late = m->n_solve_late;
    out->n_hold_lost = m->n_hold_lost;
    return VPMS_OK;
}

vpms_status_t vpms_modal_get_output(const vpms_modal_t *m, vpms_modal_output_t *out)
{
    if (m == NULL || out == NULL) {
        return VPMS_E_NULL;
    }
    const vpms_modal_report_t *r = &m->pub[m->pub_idx];
    out->attached = 1u;
    out->n_valid = r->n_valid;
    out->warn = r->warn;
    out->n_solves = r->n_solves;
    out->time_s = r->time_s;
    for (int i = 0; i < VPMS_MODES; ++i) {
        const vpms_modal_mode_t *o = &r->mode[i];
        vpms_modal_brief_t *b = &out->mode[i];
        const int v = (o->flags & VPMS_MODAL_F_VALID) != 0;
        b->flags = o->flags;
        b->freq_hz = v ? o->freq_hz : DNAN;
        b->freq_sigma_hz = v ? o->freq_sigma_hz : DNAN;
        b->damping = v ? o->damping : DNAN;
        b->damping_sigma = v ? o->damping_sigma : DNAN;
        b->trend_per_s = v ? o->trend_per_s : DNAN;
        b->projected_damping = v ? o->projected_damping : DNAN;
    }
    return VPMS_OK;
}
