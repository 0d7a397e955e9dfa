/* UD-factorised Kalman filter (see include/vpms/ud.h for algorithms, layout, cost). */
#include "vpms/ud.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

/* ---- argument checks ------------------------------------------------------ */

/*
 * 1 when x[0..len) are all finite. Branch-free: x - x is +0 for finite x and
 * NaN for an infinity or NaN, so the sums stay exactly 0 unless one is not
 * finite (no fast-math: the compiler may not fold x - x).
 */
static int all_finite(const double *x, size_t len)
{
    double acc0 = 0.0, acc1 = 0.0, acc2 = 0.0, acc3 = 0.0;
    size_t i = 0;
    for (; i + 4u <= len; i += 4u) {
        acc0 += x[i] - x[i];
        acc1 += x[i + 1u] - x[i + 1u];
        acc2 += x[i + 2u] - x[i + 2u];
        acc3 += x[i + 3u] - x[i + 3u];
    }
    for (; i < len; ++i) {
        acc0 += x[i] - x[i];
    }
    return ((acc0 + acc1) + (acc2 + acc3)) == 0.0;
}

/* 1 when the sum of x[0..len) is finite: 0 whenever an element is not
 * (NaN and infinities absorb), rarely also for huge finite ones (overflow). */
static int finite_sum(const double *x, size_t len)
{
    double acc0 = 0.0, acc1 = 0.0, acc2 = 0.0, acc3 = 0.0;
    size_t i = 0;
    for (; i + 4u <= len; i += 4u) {
        acc0 += x[i];
        acc1 += x[i + 1u];
        acc2 += x[i + 2u];
        acc3 += x[i + 3u];
    }
    for (; i < len; ++i) {
        acc0 += x[i];
    }
    return isfinite((acc0 + acc1) + (acc2 + acc3));
}

/* sum_{i < len} a[i] b[i], four partial sums (fixed order: host and target agree). */
static inline double dot(const double *restrict a, const double *restrict b, size_t len)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    size_t i = 0;
    for (; i + 4u <= len; i += 4u) {
        s0 += a[i] * b[i];
        s1 += a[i + 1u] * b[i + 1u];
        s2 += a[i + 2u] * b[i + 2u];
        s3 += a[i + 3u] * b[i + 3u];
    }
    for (; i < len; ++i) {
        s0 += a[i] * b[i];
    }
    return (s0 + s1) + (s2 + s3);
}

/* s[r] += sum_{t < len} a_r[t] z[t] for three rows a_0, a_1, a_2 sharing z. */
static void dot3_acc(const double *restrict a0, const double *restrict a1,
                     const double *restrict a2, const double *restrict z, size_t len,
                     double *restrict s)
{
    double s0 = s[0], s1 = s[1], s2 = s[2];
    for (size_t t = 0; t < len; ++t) {
        const double zt = z[t];
        s0 += a0[t] * zt;
        s1 += a1[t] * zt;
        s2 += a2[t] * zt;
    }
    s[0] = s0;
    s[1] = s1;
    s[2] = s2;
}

/* y[i] -= s x[i], i < len (pairs: packed on the host). */
static void axpy_neg(double *restrict y, double s, const double *restrict x, size_t len)
{
    size_t i = 0;
    for (; i + 2u <= len; i += 2u) {
        y[i] -= s * x[i];
        y[i + 1u] -= s * x[i + 1u];
    }
    if (i < len) {
        y[i] -= s * x[i];
    }
}

static int any_negative(const double *x, size_t len)
{
    for (size_t i = 0; i < len; ++i) {
        if (x[i] < 0.0) {
            return 1;
        }
    }
    return 0;
}

static vpms_status_t check_filter(const vpms_ud_t *f)
{
    if (f == NULL || f->ud == NULL) {
        return VPMS_E_NULL;
    }
    if (f->n == 0u || f->n > (size_t)VPMS_UD_MAX_N) {
        return VPMS_E_SIZE;
    }
    return VPMS_OK;
}

/* Checks a noise/variance vector: finite, >= 0. */
static vpms_status_t check_variances(const double *v, size_t len)
{
    if (len > 0u && v == NULL) {
        return VPMS_E_NULL;
    }
    if (!all_finite(v, len)) {
        return VPMS_E_NONFINITE;
    }
    if (any_negative(v, len)) {
        return VPMS_E_RANGE;
    }
    return VPMS_OK;
}

/* ---- set-up and read-out -------------------------------------------------- */

static void write_diag(vpms_ud_t *f, const double *p_diag)
{
    double *ud = f->ud;
    for (size_t j = 0; j < f->n; ++j) {
        double *col = &ud[VPMS_UD_IDX(0u, j)];
        for (size_t i = 0; i < j; ++i) {
            col[i] = 0.0;
        }
        col[j] = p_diag[j];
    }
}

vpms_status_t vpms_ud_init(vpms_ud_t *f, double *storage, size_t storage_len, size_t n,
                           const double *p0_diag)
{
    if (f == NULL || storage == NULL || p0_diag == NULL) {
        return VPMS_E_NULL;
    }
    if (n == 0u || n > (size_t)VPMS_UD_MAX_N || storage_len < VPMS_UD_PACKED_LEN(n)) {
        return VPMS_E_SIZE;
    }
    vpms_status_t st = check_variances(p0_diag, n);
    if (st != VPMS_OK) {
        return st;
    }
    f->n = n;
    f->ud = storage;
    write_diag(f, p0_diag);
    return VPMS_OK;
}

vpms_status_t vpms_ud_set_diag(vpms_ud_t *f, const double *p_diag)
{
    vpms_status_t st = check_filter(f);
    if (st != VPMS_OK) {
        return st;
    }
    if (p_diag == NULL) {
        return VPMS_E_NULL;
    }
    st = check_variances(p_diag, f->n);
    if (st != VPMS_OK) {
        return st;
    }
    write_diag(f, p_diag);
    return VPMS_OK;
}

vpms_status_t vpms_ud_set_cov(vpms_ud_t *f, const double *p, double *work, size_t work_len)
{
    vpms_status_t st = check_filter(f);
    if (st != VPMS_OK) {
        return st;
    }
    if (p == NULL || work == NULL) {
        return VPMS_E_NULL;
    }
    const size_t n = f->n;
    if (work_len < VPMS_UD_PACKED_LEN(n)) {
        return VPMS_E_SIZE;
    }
    for (size_t i = 0; i < n; ++i) {
        if (!all_finite(&p[i * n + i], n - i)) {
            return VPMS_E_NONFINITE;
        }
    }
    /* Bierman's UD factorisation, last column first, into work so that a
     * failure leaves the filter untouched. */
    double *w = work;
    for (size_t jj = n; jj-- > 0u;) {
        double d = p[jj * n + jj];
        for (size_t k = jj + 1u; k < n; ++k) {
            const double u = w[VPMS_UD_IDX(jj, k)];
            d -= w[VPMS_UD_IDX(k, k)] * u * u;
        }
        if (!(d >= 0.0)) {
            return VPMS_E_NOT_POSDEF;
        }
        w[VPMS_UD_IDX(jj, jj)] = d;
        for (size_t i = 0; i < jj; ++i) {
            double s = p[i * n + jj];
            for (size_t k = jj + 1u; k < n; ++k) {
                s -= w[VPMS_UD_IDX(k, k)] * w[VPMS_UD_IDX(i, k)] * w[VPMS_UD_IDX(jj, k)];
            }
            w[VPMS_UD_IDX(i, jj)] = (d > 0.0) ? s / d : 0.0;
        }
    }
    memcpy(f->ud, w, VPMS_UD_PACKED_LEN(n) * sizeof(double));
    return VPMS_OK;
}

vpms_status_t vpms_ud_cov_diag(const vpms_ud_t *f, double *diag_out)
{
    vpms_status_t st = check_filter(f);
    if (st != VPMS_OK) {
        return st;
    }
    if (diag_out == NULL) {
        return VPMS_E_NULL;
    }
    /* P(i,i) = D(i) + sum_{j>i} U(i,j)^2 D(j); accumulate column by column. */
    const double *ud = f->ud;
    for (size_t j = 0; j < f->n; ++j) {
        const double *col = &ud[VPMS_UD_IDX(0u, j)];
        const double d = col[j];
        size_t i = 0;
        for (; i + 2u <= j; i += 2u) { /* pairs: packed on the host */
            diag_out[i] += col[i] * col[i] * d;
            diag_out[i + 1u] += col[i + 1u] * col[i + 1u] * d;
        }
        if (i < j) {
            diag_out[i] += col[i] * col[i] * d;
        }
        diag_out[j] = d;
    }
    return VPMS_OK;
}

vpms_status_t vpms_ud_cov(const vpms_ud_t *f, double *p_out)
{
    vpms_status_t st = check_filter(f);
    if (st != VPMS_OK) {
        return st;
    }
    if (p_out == NULL) {
        return VPMS_E_NULL;
    }
    const size_t n = f->n;
    const double *ud = f->ud;
    /* P(i,k) = sum_{j >= max(i,k)} U(i,j) D(j) U(k,j); upper triangle, then mirror. */
    for (size_t i = 0; i < n; ++i) {
        for (size_t k = i; k < n; ++k) {
            double s = 0.0;
            for (size_t j = k; j < n; ++j) {
                const double *col = &ud[VPMS_UD_IDX(0u, j)];
                const double uij = (i == j) ? 1.0 : col[i];
                const double ukj = (k == j) ? 1.0 : col[k];
                s += uij * col[j] * ukj;
            }
            p_out[i * n + k] = s;
            p_out[k * n + i] = s;
        }
    }
    return VPMS_OK;
}

vpms_status_t vpms_ud_check(const vpms_ud_t *f, size_t *bad_index)
{
    vpms_status_t st = check_filter(f);
    if (st != VPMS_OK) {
        return st;
    }
    const size_t n = f->n;
    const double *ud = f->ud;
    /* Fast path: one branch-free sweep of the whole packed array (U and D are
     * contiguous) and an O(n) sign test of D; one add per element: a NaN or
     * infinity makes the sum non-finite for good (an overflowing sum of
     * finite elements only sends the check down the exact path). Only when
     * it fails does the column-by-column search below find the first bad
     * column (same result and order as checking every column in turn). */
    int ok = finite_sum(ud, VPMS_UD_PACKED_LEN(n));
    for (size_t j = 0; j < n && ok; ++j) {
        ok = ud[VPMS_UD_IDX(j, j)] >= 0.0;
    }
    for (size_t j = 0; j < n && !ok; ++j) {
        const double *col = &ud[VPMS_UD_IDX(0u, j)];
        if (!(col[j] >= 0.0) || !isfinite(col[j])) {
            if (bad_index != NULL) {
                *bad_index = j;
            }
            return VPMS_E_NOT_POSDEF;
        }
        if (!all_finite(col, j)) {
            if (bad_index != NULL) {
                *bad_index = j;
            }
            return VPMS_E_NONFINITE;
        }
    }
    if (bad_index != NULL) {
        *bad_index = n;
    }
    return VPMS_OK;
}

/* ---- time update ---------------------------------------------------------- */

static vpms_status_t check_block(const double *a, size_t len)
{
    if (len == 0u) {
        return VPMS_OK;
    }
    if (a == NULL) {
        return VPMS_E_NULL;
    }
    return all_finite(a, len) ? VPMS_OK : VPMS_E_NONFINITE;
}

static vpms_status_t check_model(const vpms_ud_t *f, const vpms_ud_model_t *m,
                                 const double *work, size_t work_len)
{
    vpms_status_t st = check_filter(f);
    if (st != VPMS_OK) {
        return st;
    }
    if (m == NULL || work == NULL) {
        return VPMS_E_NULL;
    }
    const size_t nx = m->nx;
    if (nx == 0u || nx > f->n || m->nm > f->n || m->nb > f->n
        || nx + m->nm + m->nb != f->n || m->nmc > m->nm || m->nbc > m->nb
        || m->q > (size_t)VPMS_UD_MAX_Q || work_len < VPMS_UD_WORK_LEN(f->n, nx, m->q)) {
        return VPMS_E_SIZE;
    }
    /* Report NULL before non-finite across all blocks (first failure by kind). */
    const double *const blocks[] = { m->phi_aa, m->phi_am, m->phi_ab, m->gamma_a,
                                     m->markov_phi, m->markov_gamma };
    const size_t lens[] = { nx * nx, nx * m->nmc, nx * m->nbc, nx * m->q, m->nm, m->nm };
    for (size_t b = 0; b < sizeof lens / sizeof lens[0]; ++b) {
        if (lens[b] > 0u && blocks[b] == NULL) {
            return VPMS_E_NULL;
        }
    }
    if ((m->q > 0u && m->q1 == NULL) || (m->nm > 0u && m->markov_q1 == NULL)) {
        return VPMS_E_NULL;
    }
    for (size_t b = 0; b < sizeof lens / sizeof lens[0]; ++b) {
        st = check_block(blocks[b], lens[b]);
        if (st != VPMS_OK) {
            return st;
        }
    }
    st = check_variances(m->q1, m->q);
    if (st != VPMS_OK) {
        return st;
    }
    return check_variances(m->markov_q1, m->nm);
}

/*
 * Modified weighted Gram-Schmidt (Thornton): rows w_0..w_{nx-1} (length len,
 * row-major in w) with weights wt. Produces U(0..nx-1, 0..nx-1) and D(0..nx-1)
 * with U D U^T = W diag(wt) W^T. Destroys w. c: len doubles of scratch.
 */
static void mwgs(double *restrict ud, size_t nx, double *restrict w, size_t len,
                 const double *restrict wt, double *restrict c)
{
    for (size_t j = nx; j-- > 0u;) {
        const double *wj = &w[j * len];
        for (size_t k = 0; k < len; ++k) {
            c[k] = wt[k] * wj[k];
        }
        const double dj = dot(c, wj, len);
        double *colj = &ud[VPMS_UD_IDX(0u, j)];
        colj[j] = dj;
        if (dj > 0.0) {
            const double inv = 1.0 / dj;
            for (size_t i = 0; i < j; ++i) {
                double *wi = &w[i * len];
                const double s = dot(wi, c, len) * inv;
                colj[i] = s;
                axpy_neg(wi, s, wj, len);
            }
        } else {
            /* w_j has zero weighted norm: it carries no covariance. */
            for (size_t i = 0; i < j; ++i) {
                colj[i] = 0.0;
            }
        }
    }
}

/*
 * Agee-Turner rank-one update of the leading k x k factor:
 * U D U^T <- U D U^T + c a a^T, c >= 0. Destroys a. A zero a_j leaves
 * column j and c as they are (skipped); one division per column.
 */
static void rank_one(double *restrict ud, size_t k, double *restrict a, double c)
{
    for (size_t j = k; j-- > 0u && c > 0.0;) {
        const double s = a[j];
        if (s == 0.0) {
            continue;
        }
        double *colj = &ud[VPMS_UD_IDX(0u, j)];
        const double dj = colj[j];
        const double cs = c * s;
        const double dn = dj + cs * s;
        if (dn > 0.0) {
            const double inv = 1.0 / dn;
            const double b = cs * inv;
            c = c * dj * inv;
            colj[j] = dn;
            size_t i = 0;
            for (; i + 2u <= j; i += 2u) {
                const double a0 = a[i] - s * colj[i];
                const double a1 = a[i + 1u] - s * colj[i + 1u];
                a[i] = a0;
                a[i + 1u] = a1;
                colj[i] += b * a0;
                colj[i + 1u] += b * a1;
            }
            if (i < j) {
                const double ai = a[i] - s * colj[i];
                a[i] = ai;
                colj[i] += b * ai;
            }
        }
        /* dn == 0: D(j) = 0 and a_j = 0, column j is untouched. */
    }
}

/* Row i of [A Uay + B Uy](:, j) in the order A, Bm, unit, Bb, unit (sequential). */
typedef struct {
    const double *col; /* column j of the packed array */
    size_t nx, cm, cb; /* A terms, coupling Markov and constant entries above the diagonal */
    size_t m_first, b_first;
    int unit_m, unit_b; /* column j is itself a coupling Markov state / constant */
} tcol_t;

static void tstep_rows3(const tcol_t *t, const double *A, const double *Bm, size_t nmc,
                        const double *Bb, size_t nbc, size_t i, double *restrict out)
{
    double s[3] = { 0.0, 0.0, 0.0 };
    const size_t nx = t->nx;
    dot3_acc(&A[i * nx], &A[(i + 1u) * nx], &A[(i + 2u) * nx], t->col, nx, s);
    if (t->cm > 0u || t->unit_m) {
        const double *b0 = &Bm[i * nmc], *b1 = b0 + nmc, *b2 = b1 + nmc;
        dot3_acc(b0, b1, b2, &t->col[t->m_first], t->cm, s);
        if (t->unit_m) {
            s[0] += b0[t->cm];
            s[1] += b1[t->cm];
            s[2] += b2[t->cm];
        }
    }
    if (t->unit_b) {
        const double *b0 = &Bb[i * nbc], *b1 = b0 + nbc, *b2 = b1 + nbc;
        dot3_acc(b0, b1, b2, &t->col[t->b_first], t->cb, s);
        s[0] += b0[t->cb];
        s[1] += b1[t->cb];
        s[2] += b2[t->cb];
    }
    out[0] = s[0];
    out[1] = s[1];
    out[2] = s[2];
}

/* s_r += M[r ld + t] zt for the nine rows r (local to tstep_col9). */
#define ACC9(M, ld, zt)                                                            \
    do {                                                                           \
        s0 += (M)[0] * (zt);                                                       \
        s1 += (M)[(ld)] * (zt);                                                    \
        s2 += (M)[2u * (ld)] * (zt);                                               \
        s3 += (M)[3u * (ld)] * (zt);                                               \
        s4 += (M)[4u * (ld)] * (zt);                                               \
        s5 += (M)[5u * (ld)] * (zt);                                               \
        s6 += (M)[6u * (ld)] * (zt);                                               \
        s7 += (M)[7u * (ld)] * (zt);                                               \
        s8 += (M)[8u * (ld)] * (zt);                                               \
    } while (0)

/*
 * Column j of A Uay + B Uy for nx = 9 (the navigation block), written over the
 * column's nine top entries: nine accumulators in registers through the A,
 * Bm and Bb sums (one load of the column per nine multiply-adds; x86-64 and
 * the M7's 16 double registers hold them). Same sums, same order as
 * tstep_rows3 / tstep_row1.
 */
static void tstep_col9(const tcol_t *t, const double *restrict A, const double *restrict Bm,
                       size_t nmc, const double *restrict Bb, size_t nbc, double *restrict col)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0;
    double s5 = 0.0, s6 = 0.0, s7 = 0.0, s8 = 0.0;
    for (size_t l = 0; l < 9u; ++l) {
        const double z = col[l];
        ACC9(&A[l], 9u, z);
    }
    if (t->cm > 0u || t->unit_m) {
        const double *zm = &col[t->m_first];
        for (size_t l = 0; l < t->cm; ++l) {
            const double z = zm[l];
            ACC9(&Bm[l], nmc, z);
        }
        if (t->unit_m) {
            ACC9(&Bm[t->cm], nmc, 1.0);
        }
    }
    if (t->unit_b) {
        const double *zb = &col[t->b_first];
        for (size_t l = 0; l < t->cb; ++l) {
            const double z = zb[l];
            ACC9(&Bb[l], nbc, z);
        }
        ACC9(&Bb[t->cb], nbc, 1.0);
    }
    col[0] = s0;
    col[1] = s1;
    col[2] = s2;
    col[3] = s3;
    col[4] = s4;
    col[5] = s5;
    col[6] = s6;
    col[7] = s7;
    col[8] = s8;
}

/* W(:, k) = A(:, k) + A(:, 0..k-1) Ua(0..k-1, k) for nx = 9: the nine rows at once. */
static void wcol9(const double *restrict A, const double *restrict colk, size_t k,
                  double *restrict w, size_t len)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0;
    double s5 = 0.0, s6 = 0.0, s7 = 0.0, s8 = 0.0;
    for (size_t l = 0; l < k; ++l) {
        const double z = colk[l];
        ACC9(&A[l], 9u, z);
    }
    const double *ak = &A[k];
    w[k] = ak[0] + s0;
    w[len + k] = ak[9] + s1;
    w[2u * len + k] = ak[18] + s2;
    w[3u * len + k] = ak[27] + s3;
    w[4u * len + k] = ak[36] + s4;
    w[5u * len + k] = ak[45] + s5;
    w[6u * len + k] = ak[54] + s6;
    w[7u * len + k] = ak[63] + s7;
    w[8u * len + k] = ak[72] + s8;
}
#undef ACC9

static double tstep_row1(const tcol_t *t, const double *A, const double *Bm, size_t nmc,
                         const double *Bb, size_t nbc, size_t i)
{
    const double *ai = &A[i * t->nx];
    double s = 0.0;
    for (size_t l = 0; l < t->nx; ++l) {
        s += ai[l] * t->col[l];
    }
    if (t->cm > 0u || t->unit_m) {
        const double *bi = &Bm[i * nmc];
        for (size_t l = 0; l < t->cm; ++l) {
            s += bi[l] * t->col[t->m_first + l];
        }
        if (t->unit_m) {
            s += bi[t->cm];
        }
    }
    if (t->unit_b) {
        const double *bi = &Bb[i * nbc];
        for (size_t l = 0; l < t->cb; ++l) {
            s += bi[l] * t->col[t->b_first + l];
        }
        s += bi[t->cb];
    }
    return s;
}

static void time_update(vpms_ud_t *f, const vpms_ud_model_t *m, double *work)
{
    const size_t n = f->n;
    const size_t nx = m->nx;
    const size_t q = m->q;
    const size_t len = nx + q;
    double *ud = f->ud;
    double *w = work;               /* nx x len rows [A Ua | G] */
    double *wt = w + nx * len;      /* len weights diag(Da, Q1) */
    double *c = wt + len;           /* len */
    double *tmp = c + len;          /* n */
    const double *A = m->phi_aa;

    /* T-step, 1: W = [A Ua | G] and weights from the old Ua, Da. */
    for (size_t i = 0; i < nx; ++i) {
        const double *ai = &A[i * nx];
        double *wi = &w[i * len];
        if (nx != 9u) {
            for (size_t k = 0; k < nx; ++k) {
                const double *colk = &ud[VPMS_UD_IDX(0u, k)];
                wi[k] = ai[k] + dot(ai, colk, k);
            }
        }
        for (size_t p = 0; p < q; ++p) {
            wi[nx + p] = m->gamma_a[i * q + p];
        }
    }
    if (nx == 9u) {
        for (size_t k = 0; k < nx; ++k) {
            wcol9(A, &ud[VPMS_UD_IDX(0u, k)], k, w, len);
        }
    }
    for (size_t k = 0; k < nx; ++k) {
        wt[k] = ud[VPMS_UD_IDX(k, k)];
    }
    for (size_t p = 0; p < q; ++p) {
        wt[nx + p] = m->q1[p];
    }

    /* T-step, 2: U'ay = A Uay + [Bm Bb] Uy, column by column (Uy unit upper),
     * three rows at a time sharing the column's loads. */
    const size_t m_first = nx + m->nm - m->nmc; /* first coupling Markov state */
    const size_t m_end = nx + m->nm;
    const size_t b_first = n - m->nbc;          /* first coupling constant */
    tcol_t tc;
    tc.nx = nx;
    tc.m_first = m_first;
    tc.b_first = b_first;
    for (size_t j = nx; j < n; ++j) {
        double *colj = &ud[VPMS_UD_IDX(0u, j)];
        tc.col = colj;
        tc.cm = (j >= m_first) ? ((j < m_end) ? j : m_end) - m_first : 0u;
        tc.unit_m = (j >= m_first && j < m_end);
        tc.cb = (j >= b_first) ? j - b_first : 0u;
        tc.unit_b = (j >= b_first);
        if (nx == 9u) {
            tstep_col9(&tc, A, m->phi_am, m->nmc, m->phi_ab, m->nbc, colj);
            continue;
        }
        size_t i = 0;
        for (; i + 3u <= nx; i += 3u) {
            tstep_rows3(&tc, A, m->phi_am, m->nmc, m->phi_ab, m->nbc, i, &tmp[i]);
        }
        for (; i < nx; ++i) {
            tmp[i] = tstep_row1(&tc, A, m->phi_am, m->nmc, m->phi_ab, m->nbc, i);
        }
        for (i = 0; i < nx; ++i) {
            colj[i] = tmp[i];
        }
    }

    /* T-step, 3: MWGS of the dynamic rows gives U'a, D'a. */
    mwgs(ud, nx, w, len, wt, c);

    /* S-step, rows: U(k, j) *= e_k for every Markov state k and j > k. Nothing
     * before state k's step touches row k right of the diagonal, so all the
     * row scalings can go first, column by column (contiguous). */
    for (size_t j = nx + 1u; j < n; ++j) {
        double *colj = &ud[VPMS_UD_IDX(nx, j)];
        const size_t cnt = ((j < m_end) ? j : m_end) - nx;
        for (size_t t = 0; t < cnt; ++t) {
            colj[t] *= m->markov_phi[t];
        }
    }

    /* S-step: Markov states one at a time. */
    for (size_t k = nx; k < m_end; ++k) {
        const size_t mk = k - nx;
        const double e = m->markov_phi[mk];
        const double g = m->markov_gamma[mk];
        const double qd = g * g * m->markov_q1[mk];
        double *colk = &ud[VPMS_UD_IDX(0u, k)];
        const double d = colk[k];
        const double dn = e * e * d + qd;
        double scale;
        double weight;
        if (dn > 0.0) {
            const double inv = 1.0 / dn;
            scale = d * e * inv;
            weight = d * qd * inv;
        } else {
            scale = 0.0;
            weight = d;
        }
        for (size_t i = 0; i < k; ++i) {
            tmp[i] = colk[i];
            colk[i] *= scale;
        }
        colk[k] = dn;
        rank_one(ud, k, tmp, weight);
    }
}

/* Caller guarantees these "const double *" are actually pointers the filter
 * may read; rows of the model are never modified. */
vpms_status_t vpms_ud_time_update(vpms_ud_t *f, const vpms_ud_model_t *m,
                                  double *work, size_t work_len)
{
    vpms_status_t st = check_model(f, m, work, work_len);
    if (st != VPMS_OK) {
        return st;
    }
    time_update(f, m, work);
    return VPMS_OK;
}

vpms_status_t vpms_ud_time_update_dense(vpms_ud_t *f, const double *phi, const double *gamma,
                                        const double *q1, size_t q,
                                        double *work, size_t work_len)
{
    vpms_status_t st = check_filter(f);
    if (st != VPMS_OK) {
        return st;
    }
    vpms_ud_model_t m;
    memset(&m, 0, sizeof m);
    m.nx = f->n;
    m.q = q;
    m.phi_aa = phi;
    m.gamma_a = gamma;
    m.q1 = q1;
    return vpms_ud_time_update(f, &m, work, work_len);
}

/* ---- measurement update --------------------------------------------------- */

static vpms_status_t check_meas(const vpms_ud_t *f, const double *h, double r,
                                const double *work, size_t work_len, size_t need)
{
    vpms_status_t st = check_filter(f);
    if (st != VPMS_OK) {
        return st;
    }
    if (h == NULL || work == NULL) {
        return VPMS_E_NULL;
    }
    if (work_len < need) {
        return VPMS_E_SIZE;
    }
    if (!all_finite(h, f->n) || !isfinite(r)) {
        return VPMS_E_NONFINITE;
    }
    if (!(r > 0.0)) {
        return VPMS_E_RANGE;
    }
    return VPMS_OK;
}

/* f = U^T h, returns alpha = r + sum f_j^2 D_j. */
static double innov_var(const vpms_ud_t *flt, const double *h, double r, double *restrict fv)
{
    const double *ud = flt->ud;
    double alpha = r;
    for (size_t j = 0; j < flt->n; ++j) {
        const double *colj = &ud[VPMS_UD_IDX(0u, j)];
        const double s = h[j] + dot(h, colj, j);
        fv[j] = s;
        alpha += colj[j] * s * s;
    }
    return alpha;
}

vpms_status_t vpms_ud_innov_var(const vpms_ud_t *f, const double *h, double r, double *alpha,
                                double *work, size_t work_len)
{
    vpms_status_t st = check_meas(f, h, r, work, work_len, f != NULL ? f->n : 0u);
    if (st != VPMS_OK) {
        return st;
    }
    if (alpha == NULL) {
        return VPMS_E_NULL;
    }
    *alpha = innov_var(f, h, r, work);
    return VPMS_OK;
}

vpms_status_t vpms_ud_nis(double innov, double alpha, double *nis)
{
    if (nis == NULL) {
        return VPMS_E_NULL;
    }
    if (!isfinite(innov) || !isfinite(alpha)) {
        return VPMS_E_NONFINITE;
    }
    if (!(alpha > 0.0)) {
        return VPMS_E_RANGE;
    }
    *nis = innov * innov / alpha;
    return VPMS_OK;
}

/* The scalars of one Bierman column j: lambda_j and v_j = D_j f_j. */
typedef struct {
    double lambda, v;
} bcol_t;

/*
 * Column j's diagonal and the running alpha (and 1 / alpha) from f_j: one
 * division. f_j = 0 leaves D_j and alpha as they are (lambda = v = 0, the
 * column's update then changes nothing).
 */
static bcol_t bierman_col(double *restrict dj, double fj, double *restrict alpha,
                          double *restrict inv_alpha)
{
    bcol_t c;
    if (fj == 0.0) {
        c.lambda = 0.0;
        c.v = 0.0;
        return c;
    }
    c.v = *dj * fj;
    const double inv_prev = *inv_alpha, alpha_prev = *alpha;
    *alpha = alpha_prev + c.v * fj;
    *inv_alpha = 1.0 / *alpha;
    *dj *= alpha_prev * *inv_alpha;
    c.lambda = -fj * inv_prev;
    return c;
}

/*
 * Bierman update with checked arguments; returns alpha. k: n. One pass over
 * the columns, two at a time (j, j + 1): f_j, f_{j+1} = (U^T h) from the old
 * columns in one sweep, then both columns' updates and the running gain
 * k_i <- k_i + U(i, j) v_j in one sweep (k loaded and stored once per pair).
 * The same operations in the same order as column after column.
 */
static double bierman(vpms_ud_t *flt, const double *restrict h, double r, double *restrict k)
{
    const size_t n = flt->n;
    double *ud = flt->ud;
    double alpha = r;
    double inv_alpha = 1.0 / r;
    /* f = U^T h over h's nonzeros only (a measurement row touches a few
     * states): a zero term adds +-0 to a sum that starts at +0, which changes
     * nothing, so the sums below are those of the dense loop, bit for bit
     * (each partial sum takes its indices in the same ascending order). */
    uint8_t nz[VPMS_UD_MAX_N];
    size_t nnz = 0, nq = 0; /* nz[0 .. nq): below the current column */
    for (size_t i = 0; i < n && 2u * nnz <= n; ++i) { /* stops once too dense */
        if (h[i] != 0.0) {
            nz[nnz++] = (uint8_t)i;
        }
    }
    const int sparse = 2u * nnz <= n; /* else the dense loops are faster (M7) */
    size_t j = 0;
    for (; j + 2u <= n; j += 2u) {
        double *restrict c0 = &ud[VPMS_UD_IDX(0u, j)];
        double *restrict c1 = &ud[VPMS_UD_IDX(0u, j + 1u)];
        double a0 = 0.0, a1 = 0.0, b0 = 0.0, b1 = 0.0; /* even, odd i (the dense pairs) */
        size_t i = 0;
        if (sparse) {
            while (nq < nnz && nz[nq] < j) {
                ++nq;
            }
            for (size_t t = 0; t < nq; ++t) {
                i = nz[t];
                if (i & 1u) {
                    a1 += h[i] * c0[i];
                    b1 += h[i] * c1[i];
                } else {
                    a0 += h[i] * c0[i];
                    b0 += h[i] * c1[i];
                }
            }
        } else {
            for (; i + 2u <= j; i += 2u) { /* pairs: packed on the host */
                a0 += h[i] * c0[i];
                a1 += h[i + 1u] * c0[i + 1u];
                b0 += h[i] * c1[i];
                b1 += h[i + 1u] * c1[i + 1u];
            }
        }
        const double f0 = h[j] + (a0 + a1);
        const double f1 = h[j + 1u] + ((b0 + b1) + h[j] * c1[j]);
        const bcol_t p = bierman_col(&c0[j], f0, &alpha, &inv_alpha);
        const bcol_t q = bierman_col(&c1[j + 1u], f1, &alpha, &inv_alpha);
        /* one pointer per array, immediate offsets (the M7 has no indexed VLDR) */
        double *pk = k, *pu = c0, *pw = c1;
        const double *const pend = k + (j & ~(size_t)1u);
        for (; pk != pend; pk += 2, pu += 2, pw += 2) {
            const double k0 = pk[0], k1 = pk[1];
            const double u0 = pu[0], u1 = pu[1];
            const double w0 = pw[0], w1 = pw[1];
            pu[0] = u0 + p.lambda * k0;
            pu[1] = u1 + p.lambda * k1;
            const double m0 = k0 + u0 * p.v, m1 = k1 + u1 * p.v; /* k after column j */
            pw[0] = w0 + q.lambda * m0;
            pw[1] = w1 + q.lambda * m1;
            pk[0] = m0 + w0 * q.v;
            pk[1] = m1 + w1 * q.v;
        }
        i = j & ~(size_t)1u;
        if (i < j) {
            const double k0 = k[i], u0 = c0[i], w0 = c1[i];
            c0[i] = u0 + p.lambda * k0;
            const double m0 = k0 + u0 * p.v;
            c1[i] = w0 + q.lambda * m0;
            k[i] = m0 + w0 * q.v;
        }
        const double wj = c1[j]; /* k_j after column j is v_j */
        c1[j] = wj + q.lambda * p.v;
        k[j] = p.v + wj * q.v;
        k[j + 1u] = q.v;
    }
    if (j < n) { /* odd n: the last column alone */
        double *restrict c0 = &ud[VPMS_UD_IDX(0u, j)];
        /* dot(h, c0, j) over the nonzeros: i into partial sum i % 4, the
         * tail past the last group of four into the first */
        double f0;
        if (sparse) {
            double s4[4] = {0.0, 0.0, 0.0, 0.0};
            const size_t tail = j & ~(size_t)3u;
            while (nq < nnz && nz[nq] < j) {
                ++nq;
            }
            for (size_t t = 0; t < nq; ++t) {
                const size_t i = nz[t];
                s4[i < tail ? (i & 3u) : 0u] += h[i] * c0[i];
            }
            f0 = h[j] + ((s4[0] + s4[1]) + (s4[2] + s4[3]));
        } else {
            f0 = h[j] + dot(h, c0, j);
        }
        const bcol_t p = bierman_col(&c0[j], f0, &alpha, &inv_alpha);
        size_t i = 0;
        for (; i + 2u <= j; i += 2u) {
            const double u0 = c0[i], u1 = c0[i + 1u];
            const double k0 = k[i], k1 = k[i + 1u];
            c0[i] = u0 + p.lambda * k0;
            c0[i + 1u] = u1 + p.lambda * k1;
            k[i] = k0 + u0 * p.v;
            k[i + 1u] = k1 + u1 * p.v;
        }
        if (i < j) {
            const double u0 = c0[i];
            c0[i] = u0 + p.lambda * k[i];
            k[i] += u0 * p.v;
        }
        k[j] = p.v;
    }
    for (size_t i = 0; i < n; ++i) {
        k[i] *= inv_alpha;
    }
    return alpha;
}

vpms_status_t vpms_ud_update_scalar(vpms_ud_t *f, const double *h, double r, double innov,
                                    double *k_out, vpms_ud_scalar_t *res,
                                    double *work, size_t work_len)
{
    vpms_status_t st = check_meas(f, h, r, work, work_len, f != NULL ? 2u * f->n : 0u);
    if (st != VPMS_OK) {
        return st;
    }
    if (k_out == NULL) {
        return VPMS_E_NULL;
    }
    if (!isfinite(innov)) {
        return VPMS_E_NONFINITE;
    }
    const double alpha = bierman(f, h, r, k_out);
    if (res != NULL) {
        res->alpha = alpha;
        res->nis = innov * innov / alpha;
    }
    return VPMS_OK;
}

/* vpms_ud_seq_innov's S += G D G^T, G = H U over the nonzero columns nz (hz:
 * their m entries each): column k of G from the nonzero columns below k
 * (U(k, k) = 1); columns left of the first nonzero one are 0. */
static void seq_gdg(const vpms_ud_t *f, size_t m, const double *h, const uint8_t *nz,
                           size_t nnz, const double *hz, double sm[VPMS_UD_MAX_M][VPMS_UD_MAX_M])
{
    const size_t n = f->n;
    double g[VPMS_UD_MAX_M];
    size_t q = 0; /* nz[0 .. q) < k */
    for (size_t k = (nnz > 0u) ? nz[0] : n; k < n; ++k) {
        const double *uk = &f->ud[VPMS_UD_IDX(0u, k)];
        while (q < nnz && nz[q] < k) {
            ++q;
        }
        for (size_t a = 0; a < m; ++a) {
            g[a] = h[a * n + k];
        }
        for (size_t t = 0; t < q; ++t) {
            const double u = uk[nz[t]];
            const double *z = &hz[t * m];
            for (size_t a = 0; a < m; ++a) {
                g[a] += u * z[a];
            }
        }
        const double d = uk[k];
        for (size_t a = 0; a < m; ++a) {
            const double da = d * g[a];
            for (size_t b = a; b < m; ++b) {
                sm[a][b] += da * g[b];
            }
        }
    }
}

/* seq_gdg for m = 3 with the sums in registers (the gate of every position
 * and attitude fix; same operations in the same order). */
static void seq_gdg3(const vpms_ud_t *f, const double *h, const uint8_t *nz, size_t nnz,
                     const double *hz, double sm[VPMS_UD_MAX_M][VPMS_UD_MAX_M])
{
    const size_t n = f->n;
    double s00 = sm[0][0], s01 = sm[0][1], s02 = sm[0][2];
    double s11 = sm[1][1], s12 = sm[1][2], s22 = sm[2][2];
    size_t q = 0;
    for (size_t k = (nnz > 0u) ? nz[0] : n; k < n; ++k) {
        const double *uk = &f->ud[VPMS_UD_IDX(0u, k)];
        while (q < nnz && nz[q] < k) {
            ++q;
        }
        double g0 = h[k], g1 = h[n + k], g2 = h[2u * n + k];
        const double *z = hz;
        for (size_t t = 0; t < q; ++t, z += 3) {
            const double u = uk[nz[t]];
            g0 += u * z[0];
            g1 += u * z[1];
            g2 += u * z[2];
        }
        const double d = uk[k];
        const double d0 = d * g0, d1 = d * g1, d2 = d * g2;
        s00 += d0 * g0;
        s01 += d0 * g1;
        s02 += d0 * g2;
        s11 += d1 * g1;
        s12 += d1 * g2;
        s22 += d2 * g2;
    }
    sm[0][0] = s00;
    sm[0][1] = s01;
    sm[0][2] = s02;
    sm[1][1] = s11;
    sm[1][2] = s12;
    sm[2][2] = s22;
}

vpms_status_t vpms_ud_seq_innov(const vpms_ud_t *f, size_t m, const double *h, const double *r,
                                const double *nu, double *e_out, double *alpha_out,
                                double *work, size_t work_len)
{
    vpms_status_t st = check_filter(f);
    if (st != VPMS_OK) {
        return st;
    }
    if (h == NULL || r == NULL || nu == NULL || e_out == NULL || alpha_out == NULL || work == NULL) {
        return VPMS_E_NULL;
    }
    const size_t n = f->n;
    if (m == 0u || m > (size_t)VPMS_UD_MAX_M || work_len < m * n) {
        return VPMS_E_SIZE;
    }
    if (!all_finite(h, m * n) || !all_finite(r, m) || !all_finite(nu, m)) {
        return VPMS_E_NONFINITE;
    }
    for (size_t a = 0; a < m; ++a) {
        if (!(r[a] > 0.0)) {
            return VPMS_E_RANGE;
        }
    }
    /* the columns where a row is nonzero, their m entries contiguous in work */
    uint8_t nz[VPMS_UD_MAX_N];
    size_t nnz = 0;
    for (size_t j = 0; j < n; ++j) {
        int any = 0;
        for (size_t a = 0; a < m; ++a) {
            any |= (h[a * n + j] != 0.0);
        }
        if (any) {
            for (size_t a = 0; a < m; ++a) {
                work[nnz * m + a] = h[a * n + j];
            }
            nz[nnz++] = (uint8_t)j;
        }
    }
    /* S = G D G^T + diag(r) */
    double sm[VPMS_UD_MAX_M][VPMS_UD_MAX_M];
    for (size_t a = 0; a < m; ++a) {
        for (size_t b = 0; b < m; ++b) {
            sm[a][b] = (a == b) ? r[a] : 0.0;
        }
    }
    if (m == 3u) {
        seq_gdg3(f, h, nz, nnz, work, sm);
    } else {
        seq_gdg(f, m, h, nz, nnz, work, sm);
    }
    /* S = L diag(alpha) L^T: sm's lower triangle receives L, its upper the
     * unscaled columns C(k, i) = L(k, i) alpha_i */
    double alpha[VPMS_UD_MAX_M], e[VPMS_UD_MAX_M];
    for (size_t i = 0; i < m; ++i) {
        for (size_t k = i; k < m; ++k) {
            double t = sm[i][k];
            for (size_t j = 0; j < i; ++j) {
                t -= sm[k][j] * sm[j][i];
            }
            if (k == i) {
                if (!(t > 0.0) || !isfinite(t)) {
                    return VPMS_E_NOT_POSDEF; /* rounding only: alpha_i >= r_i > 0 */
                }
                alpha[i] = t;
            } else {
                sm[i][k] = t;
                sm[k][i] = t / alpha[i];
            }
        }
    }
    for (size_t i = 0; i < m; ++i) {
        double t = nu[i];
        for (size_t j = 0; j < i; ++j) {
            t -= sm[i][j] * e[j];
        }
        e[i] = t;
    }
    for (size_t i = 0; i < m; ++i) {
        e_out[i] = e[i];
        alpha_out[i] = alpha[i];
    }
    return VPMS_OK;
}

vpms_status_t vpms_ud_update_seq(vpms_ud_t *f, size_t m, const double *h, const double *r,
                                 const double *z, double *dx, double *nis_sum,
                                 double *work, size_t work_len)
{
    vpms_status_t st = check_filter(f);
    if (st != VPMS_OK) {
        return st;
    }
    if (h == NULL || r == NULL || z == NULL || dx == NULL || work == NULL) {
        return VPMS_E_NULL;
    }
    const size_t n = f->n;
    if (m == 0u || m > (size_t)VPMS_UD_MAX_M || work_len < 3u * n) {
        return VPMS_E_SIZE;
    }
    for (size_t i = 0; i < m; ++i) {
        st = check_meas(f, &h[i * n], r[i], work, work_len, 3u * n);
        if (st != VPMS_OK) {
            return st;
        }
    }
    if (!all_finite(z, m) || !all_finite(dx, n)) {
        return VPMS_E_NONFINITE;
    }
    double *k = work + 2u * n;
    double nis = 0.0;
    for (size_t i = 0; i < m; ++i) {
        const double *hi = &h[i * n];
        double innov = z[i];
        for (size_t j = 0; j < n; ++j) {
            innov -= hi[j] * dx[j];
        }
        const double alpha = bierman(f, hi, r[i], k);
        for (size_t j = 0; j < n; ++j) {
            dx[j] += k[j] * innov;
        }
        nis += innov * innov / alpha;
    }
    if (nis_sum != NULL) {
        *nis_sum = nis;
    }
    return VPMS_OK;
}

vpms_status_t vpms_ud_decorrelate(size_t m, size_t n, const double *r_cov, double *h,
                                  double *z, double *r_out)
{
    if (r_cov == NULL || h == NULL || z == NULL || r_out == NULL) {
        return VPMS_E_NULL;
    }
    if (m == 0u || m > (size_t)VPMS_UD_MAX_M || n == 0u || n > (size_t)VPMS_UD_MAX_N) {
        return VPMS_E_SIZE;
    }
    for (size_t i = 0; i < m; ++i) {
        if (!all_finite(&r_cov[i * m + i], m - i)) {
            return VPMS_E_NONFINITE;
        }
    }
    if (!all_finite(h, m * n) || !all_finite(z, m)) {
        return VPMS_E_NONFINITE;
    }
    /* UD factor of R (dense m x m, upper part), last column first. */
    double u[VPMS_UD_MAX_M * VPMS_UD_MAX_M];
    double d[VPMS_UD_MAX_M];
    for (size_t jj = m; jj-- > 0u;) {
        double dj = r_cov[jj * m + jj];
        for (size_t k = jj + 1u; k < m; ++k) {
            dj -= d[k] * u[jj * m + k] * u[jj * m + k];
        }
        if (!(dj > 0.0)) {
            return VPMS_E_NOT_POSDEF;
        }
        d[jj] = dj;
        for (size_t i = 0; i < jj; ++i) {
            double s = r_cov[i * m + jj];
            for (size_t k = jj + 1u; k < m; ++k) {
                s -= d[k] * u[i * m + k] * u[jj * m + k];
            }
            u[i * m + jj] = s / dj;
        }
    }
    /* Solve Ur y = z and Ur H' = H by back substitution, last row first
     * (rows below i are already transformed). */
    for (size_t i = m; i-- > 0u;) {
        for (size_t k = i + 1u; k < m; ++k) {
            const double uik = u[i * m + k];
            z[i] -= uik * z[k];
            for (size_t j = 0; j < n; ++j) {
                h[i * n + j] -= uik * h[k * n + j];
            }
        }
        r_out[i] = d[i];
    }
    return VPMS_OK;
}
