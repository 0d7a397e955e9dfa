/*
 * M7 firmware: the UD filter cycle of tools/bench/bench_ud.c on the emulated
 * Cortex-M7 (one time update + three scalar updates, the system's two shapes:
 * IMU2 n = 51, IMU1 n = 39), beside the same work done by the efficient
 * conventional filter (conv: Phi P Phi^T skipping zero blocks, O(n^2) scalar
 * update, the PX4 kind), the block-sparse Eigen filter of
 * tools/bench/peer_eigen (eigen_block, through tools/bench/m7cycle's C entry
 * points) and the naive dense one (test/support/ref_filter.c).
 *
 * Each cycle runs between fw_mark_tick_begin/end, so the instruction-counting
 * plugin (tools/target/insn_plugin.c, ticks=FILE) records one interval per
 * cycle; the plan is printed first ("vpms-ud-bench: case KIND N ITERS", in
 * interval order) for tools/target/bench-m7.sh to slice the intervals.
 * Same problems and seeds as bench_ud.c (rng 2024 + shape).
 */
#include <stdint.h>
#include <string.h>

#include "m7cycle.h"
#include "ref_filter.h"
#include "rng.h"
#include "semihost.h"
#include "ud_problem.h"
#include "vpms/ud.h"

#define N VPMS_UD_MAX_N
#define NMEAS 3

enum { KIND_UD, KIND_CONV, KIND_EIGEN, KIND_DENSE, KIND_COUNT };
static const char *const kind_name[KIND_COUNT] = {"ud", "conv", "eigen_block", "dense"};
static const unsigned kind_iters[KIND_COUNT] = {8u, 8u, 8u, 2u};

static ud_problem_t prob;
static double phi[N * N], gam[N * UDP_QF], q1f[UDP_QF];
static double ud_store[VPMS_UD_PACKED_LEN(N)];
static double work[VPMS_UD_WORK_LEN(N, N, VPMS_UD_MAX_Q)];
static double P[N * N], dwork[3 * N * N + N];
static double H[NMEAS][N], R[NMEAS], innov[NMEAS], K[N];
static double h_rows[NMEAS * N]; /* H with row stride n, for the Eigen peer */
static vpms_ud_t filt;

/* the plugin's markers: port/cortexm/mps2/fw_marks.c */
void fw_mark_tick_begin(void);
void fw_mark_tick_end(void);

/* newlib's assert() handler, for Eigen's eigen_assert (kept, as on the host
 * peer): report and stop, instead of newlib's stdio version (heap, files). */
void __assert_func(const char *file, int line, const char *func, const char *expr);
void __assert_func(const char *file, int line, const char *func, const char *expr)
{
    sh_puts("vpms-ud-bench: assertion failed: ");
    sh_puts(expr);
    sh_puts(" in ");
    sh_puts(func != NULL ? func : "?");
    sh_puts(" at ");
    sh_puts(file);
    sh_puts(":");
    sh_put_u64((uint64_t)line);
    sh_puts("\n");
    sh_exit(3);
}

static int setup(int shape, size_t *n)
{
    rng_t r;
    rng_seed(&r, 2024u + (uint64_t)shape);
    if (shape == 0) {
        udp_imu2(&prob, &r);
    } else {
        udp_imu1(&prob, &r);
    }
    *n = udp_n(&prob.m);
    udp_expand(&prob.m, phi, gam, q1f);
    for (int s = 0; s < NMEAS; ++s) {
        for (size_t i = 0; i < *n; ++i) {
            H[s][i] = rng_normal(&r);
        }
        R[s] = rng_range(&r, 0.5, 2.0);
        innov[s] = rng_normal(&r);
    }
    double p0[N];
    for (size_t i = 0; i < *n; ++i) {
        p0[i] = 1.0;
    }
    memset(P, 0, sizeof P);
    for (size_t i = 0; i < *n; ++i) {
        P[i * *n + i] = 1.0;
    }
    for (int s = 0; s < NMEAS; ++s) {
        memcpy(&h_rows[(size_t)s * *n], H[s], *n * sizeof H[s][0]);
    }
    eigen_block_m7_load(shape, &prob, h_rows, R);
    return vpms_ud_init(&filt, ud_store, VPMS_UD_PACKED_LEN(N), *n, p0) == VPMS_OK;
}

static void cycle(int kind, size_t n)
{
    switch (kind) {
    case KIND_UD:
        (void)vpms_ud_time_update(&filt, &prob.m, work, sizeof work / sizeof work[0]);
        for (int s = 0; s < NMEAS; ++s) {
            (void)vpms_ud_update_scalar(&filt, H[s], R[s], innov[s], K, NULL, work,
                                        sizeof work / sizeof work[0]);
        }
        break;
    case KIND_CONV:
        conv_time_update(&prob.m, P, dwork);
        for (int s = 0; s < NMEAS; ++s) {
            (void)conv_scalar_update(n, H[s], R[s], P, K, dwork);
        }
        break;
    case KIND_EIGEN:
        eigen_block_m7_cycle(n == 51u ? 0 : 1);
        break;
    default:
        refd_time_update(n, udp_qfull(&prob.m), phi, gam, q1f, P, dwork);
        for (int s = 0; s < NMEAS; ++s) {
            refd_joseph_update(n, H[s], R[s], P, K, dwork);
        }
        break;
    }
}

int main(void)
{
    for (int shape = 0; shape < 2; ++shape) {
        for (int kind = 0; kind < KIND_COUNT; ++kind) {
            size_t n = 0;
            if (!setup(shape, &n)) {
                sh_puts("vpms-ud-bench: vpms_ud_init failed\n");
                return 1;
            }
            sh_puts("vpms-ud-bench: case ");
            sh_puts(kind_name[kind]);
            sh_puts(" ");
            sh_put_u64(n);
            sh_puts(" ");
            sh_put_u64(kind_iters[kind]);
            sh_puts("\n");
            for (unsigned i = 0; i < kind_iters[kind]; ++i) {
                fw_mark_tick_begin();
                cycle(kind, n);
                fw_mark_tick_end();
            }
        }
    }
    sh_puts("vpms-ud-bench: PASS\n");
    return 0;
}
