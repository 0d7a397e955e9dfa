/*
 * Peer for the UD filter cycle (issue 11): a conventional covariance Kalman
 * filter in Eigen 3 (fixed-size matrices, no heap) doing the same work as
 * bench_ud's "ud" case: one time update P' = Phi P Phi^T + Gamma Q1 Gamma^T and
 * three scalar updates (K = P h / (h^T P h + r), P -= K (P h)^T) for the two
 * structures (IMU2 n = 51, IMU1 n = 39), on the same random problems (same
 * seeds and draw order as tools/bench/bench_ud.c).
 *
 * It exploits the same block sparsity as src/ud.c: only the 9 dynamic rows of
 * Phi are dense and they touch only [a | coupling Markov | coupling constants];
 * Markov states are a diagonal scaling, constants are identity; Gamma feeds
 * the dynamic rows and the Markov diagonal only.
 *   T      = [A Bm Bb] P([a mc bc], :)                (9 x n)
 *   P'aa   = T(:, [a mc bc]) [A Bm Bb]^T + G Q1 G^T
 *   P'ay   = T(:, y) diag(e on Markov, 1 on constants)
 *   P'yy   = E P_yy E + diag(g^2 q on Markov)
 * Bench protocol: tools/bench/bench.h (--list, CASE, --report). --report also
 * checks that this filter's P equals the UD filter's U D U^T after the run
 * (relative difference, key eigen_block_vs_ud_relerr_n*) and prints the
 * instruction ratio ud / eigen_block measured under callgrind.
 */
#include "eigen_block.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>

extern "C" {
#include "bench/bench.h"
#include "rng.h"
#include "vpms/ud.h"
}

using peer::Kf39;
using peer::Kf51;
using peer::NMEAS;

namespace {

const long ITERS = 200;

Kf51 kf51;
Kf39 kf39;
ud_problem_t prob;
int shape_cur;

/* Same problem as bench_ud.c setup(): seed 2024 + shape, model, then H, R, innov. */
template <class KF>
void setup_kf(KF &kf, int shape, double *h_rows /* NMEAS x n or NULL */)
{
    rng_t r;
    rng_seed(&r, 2024u + (uint64_t)shape);
    if (shape == 0) {
        udp_imu2(&prob, &r);
    } else {
        udp_imu1(&prob, &r);
    }
    const int n = (int)udp_n(&prob.m);
    kf.load(prob);
    for (int s = 0; s < NMEAS; ++s) {
        for (int i = 0; i < n; ++i) {
            kf.H(i, s) = rng_normal(&r);
            if (h_rows != NULL) h_rows[s * n + i] = kf.H(i, s);
        }
        kf.R[s] = rng_range(&r, 0.5, 2.0);
        kf.innov[s] = rng_normal(&r);
    }
}

/* max |P_eigen - U D U^T| / max |U D U^T| after `cycles` cycles of both filters. */
template <class KF>
double compare_ud(KF &kf, int shape, int cycles)
{
    static double hrows[NMEAS * VPMS_UD_MAX_N], store[VPMS_UD_PACKED_LEN(VPMS_UD_MAX_N)];
    static double work[VPMS_UD_WORK_LEN(VPMS_UD_MAX_N, VPMS_UD_MAX_N, VPMS_UD_MAX_Q)];
    static double pud[VPMS_UD_MAX_N * VPMS_UD_MAX_N], k[VPMS_UD_MAX_N], p0[VPMS_UD_MAX_N];
    setup_kf(kf, shape, hrows);
    const size_t n = udp_n(&prob.m);
    for (size_t i = 0; i < n; ++i) p0[i] = 1.0;
    vpms_ud_t f;
    if (vpms_ud_init(&f, store, sizeof store / sizeof store[0], n, p0) != VPMS_OK) return -1.0;
    for (int c = 0; c < cycles; ++c) {
        kf.cycle();
        if (vpms_ud_time_update(&f, &prob.m, work, sizeof work / sizeof work[0]) != VPMS_OK) return -1.0;
        for (int s = 0; s < NMEAS; ++s) {
            if (vpms_ud_update_scalar(&f, &hrows[s * n], kf.R[s], kf.innov[s], k, NULL, work,
                                      sizeof work / sizeof work[0]) != VPMS_OK) return -1.0;
        }
    }
    (void)vpms_ud_cov(&f, pud);
    double num = 0.0, den = 0.0;
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            num = std::fmax(num, std::fabs(kf.P((int)i, (int)j) - pud[i * n + j]));
            den = std::fmax(den, std::fabs(pud[i * n + j]));
        }
    }
    return num / den;
}

double callgrind_per_iter(const std::string &bin, int bench_case, long iters)
{
    char path[] = "/tmp/bench_eigen_cg_XXXXXX";
    const int fd = mkstemp(path);
    if (fd < 0) return -1.0;
    close(fd);
    const std::string cmd = "valgrind --tool=callgrind --collect-atstart=no "
                            "--toggle-collect=bench_measured --callgrind-out-file=" +
                            std::string(path) + " '" + bin + "' " + std::to_string(bench_case) +
                            " >/dev/null 2>&1";
    double per = -1.0;
    if (std::system(cmd.c_str()) == 0) {
        FILE *fp = std::fopen(path, "r");
        char line[512];
        while (fp != NULL && std::fgets(line, sizeof line, fp) != NULL) {
            unsigned long long t;
            if (std::sscanf(line, "totals: %llu", &t) == 1 || std::sscanf(line, "summary: %llu", &t) == 1) {
                per = (double)t / (double)iters;
                break;
            }
        }
        if (fp != NULL) std::fclose(fp);
    }
    std::remove(path);
    return per;
}

} // namespace

extern "C" __attribute__((noinline)) void bench_measured(int bench_case, long iters)
{
    for (long i = 0; i < iters; ++i) {
        if (bench_case == 0) {
            kf51.cycle();
        } else {
            kf39.cycle();
        }
    }
}

int main(int argc, char **argv)
{
    static const int shape_n[2] = { 51, 39 };
    if (argc == 2 && std::strcmp(argv[1], "--list") == 0) {
        for (int s = 0; s < 2; ++s) {
            std::printf("eigen_block_cycle_instr_n%d %d %ld\n", shape_n[s], s, ITERS);
        }
        return 0;
    }
    if (argc == 2 && std::strcmp(argv[1], "--report") == 0) {
        std::printf("eigen_block_vs_ud_relerr_n51 %.3e\n", compare_ud(kf51, 0, 20));
        std::printf("eigen_block_vs_ud_relerr_n39 %.3e\n", compare_ud(kf39, 1, 20));
        if (std::system("valgrind --version >/dev/null 2>&1") == 0) {
            std::string self = argv[0];
            const std::string dir = self.substr(0, self.find_last_of('/') + 1);
            for (int s = 0; s < 2; ++s) {
                /* bench_ud cases: 0 = ud n51, 3 = ud n39; 200 iterations each */
                const double ud = callgrind_per_iter(dir + "bench_ud", 3 * s, 200);
                const double eg = callgrind_per_iter(self, s, ITERS);
                if (ud > 0.0 && eg > 0.0) {
                    std::printf("ud_over_eigen_block_n%d %.4f\n", shape_n[s], ud / eg);
                }
            }
        }
        return 0;
    }
    if (argc == 2) {
        const int c = std::atoi(argv[1]);
        if (c == 0) {
            setup_kf(kf51, 0, NULL);
            kf51.cycle(); /* warm-up outside the measured region */
        } else if (c == 1) {
            setup_kf(kf39, 1, NULL);
            kf39.cycle();
        } else {
            std::fprintf(stderr, "bench_eigen_block: unknown case %s\n", argv[1]);
            return 1;
        }
        shape_cur = c;
        bench_measured(c, ITERS);
        return 0;
    }
    std::fprintf(stderr, "usage: %s --list | --report | CASE\n", argv[0]);
    return 1;
}
