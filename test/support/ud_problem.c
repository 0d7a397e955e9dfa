/* Random time-update models for the UD filter tests and bench. */
#include "ud_problem.h"

#include <math.h>
#include <string.h>

static void bind(ud_problem_t *p)
{
    p->m.phi_aa = p->phi_aa;
    p->m.phi_am = p->phi_am;
    p->m.phi_ab = p->phi_ab;
    p->m.gamma_a = p->gamma_a;
    p->m.q1 = p->q1;
    p->m.markov_phi = p->markov_phi;
    p->m.markov_gamma = p->markov_gamma;
    p->m.markov_q1 = p->markov_q1;
}

void udp_structured(ud_problem_t *p, rng_t *r, size_t nx, size_t nm, size_t nmc,
                    size_t nb, size_t nbc, size_t q)
{
    memset(p, 0, sizeof *p);
    p->m.nx = nx;
    p->m.nm = nm;
    p->m.nb = nb;
    p->m.nmc = nmc;
    p->m.nbc = nbc;
    p->m.q = q;
    const double sa = 0.03 / sqrt((double)nx);
    for (size_t i = 0; i < nx; ++i) {
        for (size_t j = 0; j < nx; ++j) {
            p->phi_aa[i * nx + j] = (i == j ? 0.97 : 0.0) + sa * rng_normal(r);
        }
        for (size_t j = 0; j < nmc; ++j) {
            p->phi_am[i * nmc + j] = 0.01 * rng_normal(r);
        }
        for (size_t j = 0; j < nbc; ++j) {
            p->phi_ab[i * nbc + j] = 0.01 * rng_normal(r);
        }
        for (size_t j = 0; j < q; ++j) {
            p->gamma_a[i * q + j] = 0.1 * rng_normal(r);
        }
    }
    for (size_t j = 0; j < q; ++j) {
        p->q1[j] = rng_range(r, 0.1, 1.0);
    }
    for (size_t k = 0; k < nm; ++k) {
        p->markov_phi[k] = rng_range(r, 0.9, 0.999);
        p->markov_gamma[k] = rng_range(r, 0.5, 1.5);
        p->markov_q1[k] = rng_range(r, 0.01, 0.1);
    }
    bind(p);
}

void udp_imu2(ud_problem_t *p, rng_t *r)
{
    udp_structured(p, r, 9, 9, 6, 33, 21, 6);
}

void udp_imu1(ud_problem_t *p, rng_t *r)
{
    udp_structured(p, r, 9, 6, 6, 24, 21, 6);
}

void udp_bench_shape(ud_problem_t *p, rng_t *r, int shape)
{
    rng_seed(r, 2024u + (uint64_t)shape);
    if (shape == 0) {
        udp_imu2(p, r);
    } else {
        udp_imu1(p, r);
    }
}

void udp_dense(ud_problem_t *p, rng_t *r, size_t n, size_t q)
{
    udp_structured(p, r, n, 0, 0, 0, 0, q);
}

size_t udp_n(const vpms_ud_model_t *m)
{
    return m->nx + m->nm + m->nb;
}

size_t udp_qfull(const vpms_ud_model_t *m)
{
    return m->q + m->nm;
}

void udp_expand(const vpms_ud_model_t *m, double *phi, double *gamma, double *q1)
{
    const size_t n = udp_n(m);
    const size_t qf = udp_qfull(m);
    const size_t nx = m->nx;
    memset(phi, 0, n * n * sizeof *phi);
    memset(gamma, 0, n * qf * sizeof *gamma);
    for (size_t i = 0; i < nx; ++i) {
        for (size_t j = 0; j < nx; ++j) {
            phi[i * n + j] = m->phi_aa[i * nx + j];
        }
        for (size_t j = 0; j < m->nmc; ++j) {
            phi[i * n + nx + m->nm - m->nmc + j] = m->phi_am[i * m->nmc + j];
        }
        for (size_t j = 0; j < m->nbc; ++j) {
            phi[i * n + n - m->nbc + j] = m->phi_ab[i * m->nbc + j];
        }
        for (size_t j = 0; j < m->q; ++j) {
            gamma[i * qf + j] = m->gamma_a[i * m->q + j];
        }
    }
    for (size_t k = 0; k < m->nm; ++k) {
        const size_t i = nx + k;
        phi[i * n + i] = m->markov_phi[k];
        gamma[i * qf + m->q + k] = m->markov_gamma[k];
    }
    for (size_t i = nx + m->nm; i < n; ++i) {
        phi[i * n + i] = 1.0;
    }
    for (size_t j = 0; j < m->q; ++j) {
        q1[j] = m->q1[j];
    }
    for (size_t k = 0; k < m->nm; ++k) {
        q1[m->q + k] = m->markov_q1[k];
    }
}
