/*
 * UD filter cycle cost (issue 3): one time update + three scalar measurement
 * updates for the system's two structures (IMU2, n = 51; IMU1, n = 39), three ways:
 *   ud    structure-aware UD filter (src/ud.c)
 *   dense naive dense reference: plain products Phi P Phi^T + Gamma Q1 Gamma^T,
 *         Joseph (I - K h) P (I - K h)^T + K r K^T per scalar
 *   conv  efficient conventional filter: Phi P Phi^T skipping the zero blocks,
 *         O(n^2) scalar update (the PX4 / ArduPilot kind)
 * Protocol: tools/bench/bench.h. --report prints the cost-model multiply-adds and,
 * when valgrind is available, the ratios (it runs its own cases under callgrind).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bench/bench.h"
#include "ref_filter.h"
#include "rng.h"
#include "ud_problem.h"
#include "vpms/ud.h"

#define N VPMS_UD_MAX_N
#define NMEAS 3

enum { KIND_UD, KIND_DENSE, KIND_CONV, KIND_COUNT };
static const char *const kind_name[KIND_COUNT] = { "ud", "dense", "conv" };
static const long kind_iters[KIND_COUNT] = { 200, 4, 200 };

static ud_problem_t prob;
static double phi[N * N], gam[N * UDP_QF], q1f[UDP_QF];
static double ud_store[VPMS_UD_PACKED_LEN(N)];
static double work[VPMS_UD_WORK_LEN(N, N, VPMS_UD_MAX_Q)];
static double P[N * N], dwork[3 * N * N + N];
static double H[NMEAS][N], R[NMEAS], innov[NMEAS], K[N];
static vpms_ud_t filt;
static size_t n_cur;
static int kind_cur;

static void setup(int bench_case)
{
    const int shape = bench_case / KIND_COUNT; /* 0: n = 51, 1: n = 39 */
    kind_cur = bench_case % KIND_COUNT;
    rng_t r;
    udp_bench_shape(&prob, &r, shape);
    n_cur = udp_n(&prob.m);
    udp_expand(&prob.m, phi, gam, q1f);
    for (int s = 0; s < NMEAS; ++s) {
        for (size_t i = 0; i < n_cur; ++i) {
            H[s][i] = rng_normal(&r);
        }
        R[s] = rng_range(&r, 0.5, 2.0);
        innov[s] = rng_normal(&r);
    }
    double p0[N];
    for (size_t i = 0; i < n_cur; ++i) {
        p0[i] = 1.0;
    }
    if (vpms_ud_init(&filt, ud_store, VPMS_UD_PACKED_LEN(N), n_cur, p0) != VPMS_OK) {
        fprintf(stderr, "bench_ud: init failed\n");
        exit(1);
    }
    memset(P, 0, sizeof P);
    for (size_t i = 0; i < n_cur; ++i) {
        P[i * n_cur + i] = 1.0;
    }
}

static void cycle(void)
{
    const size_t n = n_cur;
    switch (kind_cur) {
    case KIND_UD:
        (void)vpms_ud_time_update(&filt, &prob.m, work, sizeof work / sizeof work[0]);
        for (int s = 0; s < NMEAS; ++s) {
            (void)vpms_ud_update_scalar(&filt, H[s], R[s], innov[s], K, NULL, work,
                                        sizeof work / sizeof work[0]);
        }
        break;
    case KIND_DENSE:
        refd_time_update(n, udp_qfull(&prob.m), phi, gam, q1f, P, dwork);
        for (int s = 0; s < NMEAS; ++s) {
            refd_joseph_update(n, H[s], R[s], P, K, dwork);
        }
        break;
    default:
        conv_time_update(&prob.m, P, dwork);
        for (int s = 0; s < NMEAS; ++s) {
            (void)conv_scalar_update(n, H[s], R[s], P, K, dwork);
        }
        break;
    }
}

__attribute__((noinline)) void bench_measured(int bench_case, long iters)
{
    (void)bench_case;
    for (long i = 0; i < iters; ++i) {
        cycle();
    }
}

/* Cost model of ud.h, multiply-adds of one cycle. */
static double ud_cycle_model(const vpms_ud_model_t *m)
{
    const double nx = (double)m->nx, n = (double)udp_n(m), L = (double)(m->nx + m->q);
    double c = nx * nx * (nx - 1.0) / 2.0 + nx * nx * (double)(m->nm + m->nb)
             + nx * L * (nx + 1.0);
    const size_t m_first = m->nx + m->nm - m->nmc, m_end = m->nx + m->nm;
    const size_t b_first = m->nx + m->nm + m->nb - m->nbc;
    double cpl = 0.0;
    for (size_t j = m->nx; j < (size_t)n; ++j) {
        size_t cnt = 0;
        if (j >= m_first) {
            cnt += ((j < m_end) ? j + 1 : m_end) - m_first;
        }
        if (j >= b_first) {
            cnt += j + 1 - b_first;
        }
        cpl += (double)cnt;
    }
    c += nx * cpl;
    for (size_t k = m->nx; k < m_end; ++k) {
        c += (double)k * ((double)k - 1.0) + (n - (double)k);
    }
    c += NMEAS * (n * (n - 1.0) / 2.0 + n * (n - 1.0));
    return c;
}

/* Instructions per iteration of one case, by running this binary under callgrind. */
static double self_measure(const char *self, int bench_case)
{
    char path[] = "/tmp/bench_ud_cg_XXXXXX";
    const int fd = mkstemp(path);
    if (fd < 0) {
        return -1.0;
    }
    close(fd);
    char cmd[1024];
    snprintf(cmd, sizeof cmd,
             "valgrind --tool=callgrind --collect-atstart=no --toggle-collect=bench_measured "
             "--callgrind-out-file=%s '%s' %d >/dev/null 2>&1", path, self, bench_case);
    double per = -1.0;
    if (system(cmd) == 0) {
        FILE *fp = fopen(path, "r");
        char line[512];
        while (fp != NULL && fgets(line, sizeof line, fp) != NULL) {
            unsigned long long t;
            if (sscanf(line, "totals: %llu", &t) == 1 || sscanf(line, "summary: %llu", &t) == 1) {
                per = (double)t / (double)kind_iters[bench_case % KIND_COUNT];
                break;
            }
        }
        if (fp != NULL) {
            fclose(fp);
        }
    }
    remove(path);
    return per;
}

int main(int argc, char **argv)
{
    static const int shape_n[2] = { 51, 39 };
    if (argc == 2 && strcmp(argv[1], "--list") == 0) {
        for (int c = 0; c < 2 * KIND_COUNT; ++c) {
            printf("%s_cycle_instr_n%d %d %ld\n", kind_name[c % KIND_COUNT],
                   shape_n[c / KIND_COUNT], c, kind_iters[c % KIND_COUNT]);
        }
        return 0;
    }
    if (argc == 2 && strcmp(argv[1], "--report") == 0) {
        for (int s = 0; s < 2; ++s) {
            rng_t r;
            rng_seed(&r, 1);
            if (s == 0) {
                udp_imu2(&prob, &r);
            } else {
                udp_imu1(&prob, &r);
            }
            printf("ud_cycle_madd_model_n%d %.0f\n", shape_n[s], ud_cycle_model(&prob.m));
        }
        if (system("valgrind --version >/dev/null 2>&1") == 0) {
            for (int s = 0; s < 2; ++s) {
                const double ud = self_measure(argv[0], s * KIND_COUNT + KIND_UD);
                const double de = self_measure(argv[0], s * KIND_COUNT + KIND_DENSE);
                const double co = self_measure(argv[0], s * KIND_COUNT + KIND_CONV);
                if (ud > 0.0 && de > 0.0 && co > 0.0) {
                    printf("ud_over_dense_n%d %.4f\n", shape_n[s], ud / de);
                    printf("ud_over_conv_n%d %.4f\n", shape_n[s], ud / co);
                    rng_t r;
                    rng_seed(&r, 1);
                    if (s == 0) {
                        udp_imu2(&prob, &r);
                    } else {
                        udp_imu1(&prob, &r);
                    }
                    printf("ud_instr_per_madd_n%d %.2f\n", shape_n[s], ud / ud_cycle_model(&prob.m));
                }
            }
        }
        return 0;
    }
    if (argc == 2) {
        const int c = atoi(argv[1]);
        if (c < 0 || c >= 2 * KIND_COUNT) {
            fprintf(stderr, "bench_ud: unknown case %s\n", argv[1]);
            return 1;
        }
        setup(c);
        cycle(); /* warm-up outside the measured region */
        bench_measured(c, kind_iters[c % KIND_COUNT]);
        return 0;
    }
    fprintf(stderr, "usage: %s --list | --report | CASE\n", argv[0]);
    return 1;
}
