/*
 * Cortex-M7 bench image: the UD filter cycle (1 time update + 3 scalar updates,
 * bench_ud.c's "ud" case, same problems and seeds) and the block-sparse Eigen
 * peer on the same work, timed by SysTick. Run under QEMU with -icount shift=0
 * (one instruction per virtual nanosecond), SysTick counts instructions in
 * fixed steps; a calibration loop of a known instruction count gives the step.
 * Prints "KEY VALUE" lines (raw SysTick ticks); m7cycle.sh turns them into
 * instructions per cycle.
 */
#include <stdint.h>

#include "m7cycle.h"
#include "rng.h"
#include "ud_problem.h"
#include "vpms/ud.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define NMEAS 3
#define ITERS 50
#define CAL_LOOPS 1000000u

static ud_problem_t prob;
static double h[NMEAS * VPMS_UD_MAX_N], r[NMEAS], innov[NMEAS], k[VPMS_UD_MAX_N];
static double store[VPMS_UD_PACKED_LEN(VPMS_UD_MAX_N)];
static double work[VPMS_UD_WORK_LEN(VPMS_UD_MAX_N, VPMS_UD_MAX_N, VPMS_UD_MAX_Q)];
static double pud[VPMS_UD_MAX_N * VPMS_UD_MAX_N];
static vpms_ud_t filt;
static size_t n_cur;

static void put_kv(const char *key, const char *suffix, uint32_t v)
{
    char buf[16];
    int i = 15;
    buf[i] = '\0';
    do {
        buf[--i] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v > 0u && i > 0);
    m7_puts(key);
    m7_puts(suffix);
    m7_puts(" ");
    m7_puts(&buf[i]);
    m7_puts("\n");
}

static uint32_t now(void)
{
    return SYST_CVR;
}

static uint32_t since(uint32_t start)
{
    return (start - now()) & 0x00FFFFFFu;
}

static void ud_cycle(void)
{
    (void)vpms_ud_time_update(&filt, &prob.m, work, sizeof work / sizeof work[0]);
    for (int s = 0; s < NMEAS; ++s) {
        (void)vpms_ud_update_scalar(&filt, &h[(size_t)s * n_cur], r[s], innov[s], k, NULL, work,
                                    sizeof work / sizeof work[0]);
    }
}

static int setup(int shape)
{
    rng_t g;
    rng_seed(&g, 2024u + (uint64_t)shape);
    if (shape == 0) {
        udp_imu2(&prob, &g);
    } else {
        udp_imu1(&prob, &g);
    }
    n_cur = udp_n(&prob.m);
    for (int s = 0; s < NMEAS; ++s) {
        for (size_t i = 0; i < n_cur; ++i) {
            h[(size_t)s * n_cur + i] = rng_normal(&g);
        }
        r[s] = rng_range(&g, 0.5, 2.0);
        innov[s] = rng_normal(&g);
    }
    double p0[VPMS_UD_MAX_N];
    for (size_t i = 0; i < n_cur; ++i) {
        p0[i] = 1.0;
    }
    if (vpms_ud_init(&filt, store, sizeof store / sizeof store[0], n_cur, p0) != VPMS_OK) {
        return -1;
    }
    eigen_block_m7_load(shape, &prob, h, r);
    return 0;
}

int main(void)
{
    static const char *const suffix[2] = { "_n51", "_n39" };
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* enable, processor clock, no interrupt */

    /* calibration: CAL_LOOPS x (subs + bne) */
    uint32_t t0 = now();
    uint32_t cnt = CAL_LOOPS;
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(cnt) : : "cc");
    put_kv("m7cal_ticks_per_2M_instr", "", since(t0));

    for (int shape = 0; shape < 2; ++shape) {
        if (setup(shape) != 0) {
            m7_puts("m7cycle: setup failed\n");
            return 1;
        }
        ud_cycle(); /* warm-up, as on the host */
        eigen_block_m7_cycle(shape);
        t0 = now();
        for (int i = 0; i < ITERS; ++i) {
            ud_cycle();
        }
        put_kv("m7_ud_cycle_ticks_x50", suffix[shape], since(t0));
        t0 = now();
        for (int i = 0; i < ITERS; ++i) {
            (void)vpms_ud_time_update(&filt, &prob.m, work, sizeof work / sizeof work[0]);
        }
        put_kv("m7_ud_time_update_ticks_x50", suffix[shape], since(t0));
        t0 = now();
        for (int i = 0; i < ITERS; ++i) {
            (void)vpms_ud_update_scalar(&filt, h, r[0], innov[0], k, NULL, work,
                                        sizeof work / sizeof work[0]);
        }
        put_kv("m7_ud_scalar_ticks_x50", suffix[shape], since(t0));
        t0 = now();
        for (int i = 0; i < ITERS; ++i) {
            size_t bad;
            (void)vpms_ud_check(&filt, &bad);
        }
        put_kv("m7_ud_check_ticks_x50", suffix[shape], since(t0));
        /* the same number of cycles in both filters before comparing P */
        setup(shape);
        ud_cycle();
        eigen_block_m7_cycle(shape);
        for (int i = 0; i < ITERS; ++i) {
            ud_cycle();
        }
        t0 = now();
        for (int i = 0; i < ITERS; ++i) {
            eigen_block_m7_cycle(shape);
        }
        put_kv("m7_eigen_block_cycle_ticks_x50", suffix[shape], since(t0));
        /* same work: the two covariances agree (relative, in units of 1e-15) */
        (void)vpms_ud_cov(&filt, pud);
        double num = 0.0, den = 0.0;
        for (size_t i = 0; i < n_cur; ++i) {
            for (size_t j = 0; j < n_cur; ++j) {
                const double d = eigen_block_m7_p(shape, (int)i, (int)j) - pud[i * n_cur + j];
                const double a = d < 0.0 ? -d : d, b = pud[i * n_cur + j];
                num = a > num ? a : num;
                den = (b < 0.0 ? -b : b) > den ? (b < 0.0 ? -b : b) : den;
            }
        }
        put_kv("m7_eigen_block_vs_ud_relerr_e15", suffix[shape], (uint32_t)(num / den * 1e15 + 0.5));
    }
    return 0;
}
