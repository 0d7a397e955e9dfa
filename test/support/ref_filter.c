/* Textbook reference filters for the UD tests and bench (see ref_filter.h). */
#include "ref_filter.h"

#include <string.h>

typedef long double ld;

void refl_time_update(size_t n, size_t q, const double *phi, const double *gamma,
                      const double *q1, ld *P)
{
    static ld T[REF_N * REF_N];
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            ld s = 0.0L;
            for (size_t k = 0; k < n; ++k) {
                s += (ld)phi[i * n + k] * P[k * n + j];
            }
            T[i * n + j] = s;
        }
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            ld s = 0.0L;
            for (size_t k = 0; k < n; ++k) {
                s += T[i * n + k] * (ld)phi[j * n + k];
            }
            for (size_t p = 0; p < q; ++p) {
                s += (ld)gamma[i * q + p] * (ld)q1[p] * (ld)gamma[j * q + p];
            }
            P[i * n + j] = s;
        }
    }
}

void refl_joseph_update(size_t n, const double *h, double r, ld *P, ld *k_out, ld *alpha_out)
{
    static ld ph[REF_N], k[REF_N], A[REF_N * REF_N], T[REF_N * REF_N];
    ld alpha = (ld)r;
    for (size_t i = 0; i < n; ++i) {
        ld s = 0.0L;
        for (size_t j = 0; j < n; ++j) {
            s += P[i * n + j] * (ld)h[j];
        }
        ph[i] = s;
    }
    for (size_t i = 0; i < n; ++i) {
        alpha += (ld)h[i] * ph[i];
    }
    for (size_t i = 0; i < n; ++i) {
        k[i] = ph[i] / alpha;
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            A[i * n + j] = (i == j ? 1.0L : 0.0L) - k[i] * (ld)h[j];
        }
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            ld s = 0.0L;
            for (size_t l = 0; l < n; ++l) {
                s += A[i * n + l] * P[l * n + j];
            }
            T[i * n + j] = s;
        }
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            ld s = k[i] * (ld)r * k[j];
            for (size_t l = 0; l < n; ++l) {
                s += T[i * n + l] * A[j * n + l];
            }
            P[i * n + j] = s;
        }
    }
    if (k_out != NULL) {
        memcpy(k_out, k, n * sizeof *k);
    }
    if (alpha_out != NULL) {
        *alpha_out = alpha;
    }
}

/* In-place Gauss-Jordan inverse with partial pivoting of an m x m matrix. */
static void inverse_ld(size_t m, ld *a, ld *inv)
{
    for (size_t i = 0; i < m; ++i) {
        for (size_t j = 0; j < m; ++j) {
            inv[i * m + j] = (i == j) ? 1.0L : 0.0L;
        }
    }
    for (size_t c = 0; c < m; ++c) {
        size_t piv = c;
        for (size_t i = c + 1; i < m; ++i) {
            ld x = a[i * m + c] < 0 ? -a[i * m + c] : a[i * m + c];
            ld y = a[piv * m + c] < 0 ? -a[piv * m + c] : a[piv * m + c];
            if (x > y) {
                piv = i;
            }
        }
        for (size_t j = 0; j < m; ++j) {
            ld t = a[c * m + j]; a[c * m + j] = a[piv * m + j]; a[piv * m + j] = t;
            t = inv[c * m + j]; inv[c * m + j] = inv[piv * m + j]; inv[piv * m + j] = t;
        }
        const ld p = a[c * m + c];
        for (size_t j = 0; j < m; ++j) {
            a[c * m + j] /= p;
            inv[c * m + j] /= p;
        }
        for (size_t i = 0; i < m; ++i) {
            if (i == c) {
                continue;
            }
            const ld f = a[i * m + c];
            for (size_t j = 0; j < m; ++j) {
                a[i * m + j] -= f * a[c * m + j];
                inv[i * m + j] -= f * inv[c * m + j];
            }
        }
    }
}

ld refl_vector_update(size_t n, size_t m, const double *H, const double *R, const double *z,
                      ld *P, ld *dx)
{
    static ld PHt[REF_N * 8], K[REF_N * 8], A[REF_N * REF_N], T[REF_N * REF_N];
    ld S[64], Si[64];
    for (size_t i = 0; i < n; ++i) {
        for (size_t c = 0; c < m; ++c) {
            ld s = 0.0L;
            for (size_t j = 0; j < n; ++j) {
                s += P[i * n + j] * (ld)H[c * n + j];
            }
            PHt[i * m + c] = s;
        }
    }
    for (size_t a = 0; a < m; ++a) {
        for (size_t b = 0; b < m; ++b) {
            ld s = (ld)R[a * m + b];
            for (size_t j = 0; j < n; ++j) {
                s += (ld)H[a * n + j] * PHt[j * m + b];
            }
            S[a * m + b] = s;
        }
    }
    inverse_ld(m, S, Si);
    for (size_t i = 0; i < n; ++i) {
        for (size_t c = 0; c < m; ++c) {
            ld s = 0.0L;
            for (size_t b = 0; b < m; ++b) {
                s += PHt[i * m + b] * Si[b * m + c];
            }
            K[i * m + c] = s;
        }
    }
    ld nis = 0.0L;
    for (size_t a = 0; a < m; ++a) {
        for (size_t b = 0; b < m; ++b) {
            nis += (ld)z[a] * Si[a * m + b] * (ld)z[b];
        }
    }
    for (size_t i = 0; i < n; ++i) {
        ld s = 0.0L;
        for (size_t c = 0; c < m; ++c) {
            s += K[i * m + c] * (ld)z[c];
        }
        dx[i] = s;
        for (size_t j = 0; j < n; ++j) {
            ld kh = 0.0L;
            for (size_t c = 0; c < m; ++c) {
                kh += K[i * m + c] * (ld)H[c * n + j];
            }
            A[i * n + j] = (i == j ? 1.0L : 0.0L) - kh;
        }
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            ld s = 0.0L;
            for (size_t l = 0; l < n; ++l) {
                s += A[i * n + l] * P[l * n + j];
            }
            T[i * n + j] = s;
        }
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            ld s = 0.0L;
            for (size_t l = 0; l < n; ++l) {
                s += T[i * n + l] * A[j * n + l];
            }
            for (size_t a = 0; a < m; ++a) {
                for (size_t b = 0; b < m; ++b) {
                    s += K[i * m + a] * (ld)R[a * m + b] * K[j * m + b];
                }
            }
            P[i * n + j] = s;
        }
    }
    return nis;
}

void refd_conventional_update(size_t n, const double *h, double r, double *P, double *k_out)
{
    double hp[REF_N];
    double alpha = r;
    for (size_t j = 0; j < n; ++j) {
        double s = 0.0;
        for (size_t i = 0; i < n; ++i) {
            s += h[i] * P[i * n + j];
        }
        hp[j] = s;
        alpha += s * h[j];
    }
    for (size_t i = 0; i < n; ++i) {
        double s = 0.0;
        for (size_t j = 0; j < n; ++j) {
            s += P[i * n + j] * h[j];
        }
        k_out[i] = s / alpha;
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            P[i * n + j] -= k_out[i] * hp[j];
        }
    }
}

/* ---- bench (b): naive dense double ---------------------------------------- */

static void matmul(size_t n, const double *a, const double *b, double *c)
{
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            double s = 0.0;
            for (size_t k = 0; k < n; ++k) {
                s += a[i * n + k] * b[k * n + j];
            }
            c[i * n + j] = s;
        }
    }
}

/* c = a b^T */
static void matmul_bt(size_t n, const double *a, const double *b, double *c)
{
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            double s = 0.0;
            for (size_t k = 0; k < n; ++k) {
                s += a[i * n + k] * b[j * n + k];
            }
            c[i * n + j] = s;
        }
    }
}

void refd_time_update(size_t n, size_t q, const double *phi, const double *gamma,
                      const double *q1, double *P, double *work)
{
    double *T = work;
    matmul(n, phi, P, T);
    matmul_bt(n, T, phi, P);
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            double s = 0.0;
            for (size_t p = 0; p < q; ++p) {
                s += gamma[i * q + p] * q1[p] * gamma[j * q + p];
            }
            P[i * n + j] += s;
        }
    }
}

void refd_joseph_update(size_t n, const double *h, double r, double *P, double *k_out,
                        double *work)
{
    double *A = work;
    double *T = A + n * n;
    double *ph = T + n * n;
    double alpha = r;
    for (size_t i = 0; i < n; ++i) {
        double s = 0.0;
        for (size_t j = 0; j < n; ++j) {
            s += P[i * n + j] * h[j];
        }
        ph[i] = s;
        alpha += h[i] * s;
    }
    for (size_t i = 0; i < n; ++i) {
        k_out[i] = ph[i] / alpha;
        for (size_t j = 0; j < n; ++j) {
            A[i * n + j] = (i == j ? 1.0 : 0.0) - k_out[i] * h[j];
        }
    }
    matmul(n, A, P, T);
    matmul_bt(n, T, A, P);
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            P[i * n + j] += k_out[i] * r * k_out[j];
        }
    }
}

/* ---- bench (c): efficient conventional ------------------------------------- */

void conv_time_update(const vpms_ud_model_t *m, double *P, double *work)
{
    const size_t nx = m->nx;
    const size_t n = nx + m->nm + m->nb;
    const size_t m_first = nx + m->nm - m->nmc;
    const size_t b_first = n - m->nbc;
    double *T = work; /* nx x n: the dynamic rows of Phi P */

    /* T = Phi_a P over the nonzero columns of the dynamic rows only. */
    for (size_t i = 0; i < nx; ++i) {
        double *ti = &T[i * n];
        const double *ai = &m->phi_aa[i * nx];
        const double *bmi = &m->phi_am[i * m->nmc];
        const double *bbi = &m->phi_ab[i * m->nbc];
        for (size_t j = 0; j < n; ++j) {
            double s = 0.0;
            for (size_t k = 0; k < nx; ++k) {
                s += ai[k] * P[k * n + j];
            }
            for (size_t k = 0; k < m->nmc; ++k) {
                s += bmi[k] * P[(m_first + k) * n + j];
            }
            for (size_t k = 0; k < m->nbc; ++k) {
                s += bbi[k] * P[(b_first + k) * n + j];
            }
            ti[j] = s;
        }
    }
    /* Dynamic x dynamic block: T Phi_a^T (symmetric: upper half), plus G Q1 G^T. */
    for (size_t i = 0; i < nx; ++i) {
        const double *ti = &T[i * n];
        for (size_t j = i; j < nx; ++j) {
            const double *aj = &m->phi_aa[j * nx];
            const double *bmj = &m->phi_am[j * m->nmc];
            const double *bbj = &m->phi_ab[j * m->nbc];
            double s = 0.0;
            for (size_t k = 0; k < nx; ++k) {
                s += ti[k] * aj[k];
            }
            for (size_t k = 0; k < m->nmc; ++k) {
                s += ti[m_first + k] * bmj[k];
            }
            for (size_t k = 0; k < m->nbc; ++k) {
                s += ti[b_first + k] * bbj[k];
            }
            for (size_t p = 0; p < m->q; ++p) {
                s += m->gamma_a[i * m->q + p] * m->q1[p] * m->gamma_a[j * m->q + p];
            }
            P[i * n + j] = s;
            P[j * n + i] = s;
        }
    }
    /* Dynamic x non-dynamic: T times the diagonal of Phi there. */
    for (size_t i = 0; i < nx; ++i) {
        const double *ti = &T[i * n];
        for (size_t j = nx; j < n; ++j) {
            const double e = (j < nx + m->nm) ? m->markov_phi[j - nx] : 1.0;
            const double s = ti[j] * e;
            P[i * n + j] = s;
            P[j * n + i] = s;
        }
    }
    /* Markov rows and columns scale (upper half from each Markov row, then
     * mirrored); Markov noise on the diagonal. Constant x constant unchanged. */
    const size_t m_end = nx + m->nm;
    for (size_t i = nx; i < m_end; ++i) {
        const double ei = m->markov_phi[i - nx];
        for (size_t j = i; j < n; ++j) {
            const double ej = (j < m_end) ? m->markov_phi[j - nx] : 1.0;
            const double s = P[i * n + j] * ei * ej;
            P[i * n + j] = s;
            P[j * n + i] = s;
        }
        const double g = m->markov_gamma[i - nx];
        P[i * n + i] += g * g * m->markov_q1[i - nx];
    }
}

double conv_scalar_update(size_t n, const double *h, double r, double *P, double *k_out,
                          double *work)
{
    double *ph = work;
    double alpha = r;
    for (size_t i = 0; i < n; ++i) {
        const double *pi = &P[i * n];
        double s = 0.0;
        for (size_t j = 0; j < n; ++j) {
            s += pi[j] * h[j];
        }
        ph[i] = s;
        alpha += h[i] * s;
    }
    const double inv = 1.0 / alpha;
    for (size_t i = 0; i < n; ++i) {
        k_out[i] = ph[i] * inv;
    }
    /* P <- P - K (P h)^T, upper half then mirror (P stays exactly symmetric). */
    for (size_t i = 0; i < n; ++i) {
        const double ki = k_out[i];
        double *pi = &P[i * n];
        for (size_t j = i; j < n; ++j) {
            pi[j] -= ki * ph[j];
        }
        for (size_t j = i + 1; j < n; ++j) {
            P[j * n + i] = pi[j];
        }
    }
    return alpha;
}
