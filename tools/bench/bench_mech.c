/* Cost of one mechanisation step (vpms_mech_step) on the host, in
 * instructions per step under callgrind: key mech_step_instr. The samples
 * are the exact wing-tip motion of test 4, precomputed outside the measured
 * function and replayed cyclically. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench.h"
#include "sim/traj.h"
#include "vpms/mech.h"
#include "vpms/vmath.h"

#define PI 3.14159265358979323846
#define D2R (PI / 180.0)
#define N_SAMPLES 1000
#define ITERS 20000L

static double w_tab[N_SAMPLES][3], n_tab[N_SAMPLES][3];
static vpms_mech_t mech;
static volatile int sink;

static int setup(void)
{
    double r0[3], ab[3][3], d[3];
    vpms_traj_t tr;
    vpms_traj_sample_t s;
    vpms_mech_config_t cfg;
    if (vpms_traj_base_from_geodetic(55.97 * D2R, 37.41 * D2R, 190.0, 0.5, 0.03, -0.02, r0, ab) != VPMS_OK) {
        return -1;
    }
    const double tip[3] = { 0, 0, 9.6 };
    vpms_m3_mul_v((const double (*)[3])ab, tip, d);
    vpms_v3_add(r0, d, r0);
    vpms_traj_init(&tr, r0, (const double (*)[3])ab);
    const double p1[3] = { 0.004, 0.065, 0.002 }, e1[3] = { 3.5 * D2R, 0.2 * D2R, 0.3 * D2R };
    vpms_traj_add_pos(&tr, p1, 2.0, 0.3);
    vpms_traj_add_rot(&tr, e1, 2.0, 1.3);
    for (int k = 0; k < N_SAMPLES; ++k) {
        if (vpms_traj_eval(&tr, k * 1e-3, &s) != VPMS_OK) {
            return -1;
        }
        memcpy(w_tab[k], s.omega_body, sizeof w_tab[k]);
        memcpy(n_tab[k], s.n_body, sizeof n_tab[k]);
    }
    vpms_traj_eval(&tr, 0.0, &s);
    vpms_mech_config_default(&cfg);
    if (vpms_mech_init(&mech, &cfg, s.r_ecef, s.u_ecef, (const double (*)[3])s.a_body_to_ecef) != VPMS_OK) {
        return -1;
    }
    /* warm-up past start-up (prime + linear step) so steady-state steps are timed */
    for (int k = 0; k < 3; ++k) {
        vpms_mech_step(&mech, w_tab[k], n_tab[k]);
    }
    return 0;
}

__attribute__((noinline)) void bench_measured(int bench_case, long iters)
{
    int bad = 0;
    (void)bench_case;
    for (long i = 0; i < iters; ++i) {
        const int k = (int)((i + 3) % N_SAMPLES);
        bad |= (int)vpms_mech_step(&mech, w_tab[k], n_tab[k]);
    }
    sink = bad;
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--list") == 0) {
        printf("mech_step_instr 0 %ld\n", ITERS);
        return 0;
    }
    if (argc > 1 && strcmp(argv[1], "--report") == 0) {
        return 0;
    }
    if (setup() != 0) {
        fprintf(stderr, "bench_mech: setup failed\n");
        return 1;
    }
    bench_measured(argc > 1 ? atoi(argv[1]) : 0, ITERS);
    return sink != 0;
}
