/*
 * vpms-modal-mc: Monte Carlo of the modal tracker (issue 14), `make modal-mc`.
 * Usage: vpms-modal-mc [RUNS [CSV_DIR [SEED_SHIFT]]]   (default 20 per campaign)
 *   CSV_DIR: the first flutter-onset run and the first three-mode run as time
 *   series (flutter.csv, three.csv; columns in tools/sim/modal_run.h) for
 *   tools/plot_modal.py; "-": none
 *   SEED_SHIFT: added to the flutter and constant campaigns' seeds (5000 +
 *   run, 6000 + run): other sets of runs for the warning statistics
 * Campaigns (tools/sim/modal_run.h), 120 s each, turbulence only:
 *   three     2.2 Hz 1.5 %, 5.5 Hz 3 %, 9.0 Hz 2 %
 *   corners   2 Hz 1 % + 10 Hz 5 %, and 2 Hz 5 % + 10 Hz 1 %
 *   flutter   8 Hz mode 3 % -> 0.3 % over 120 s (warning before 0.5 %?)
 *   constant  the same at a constant 2 % (no warning?)
 *   close     5.0 and 5.25 Hz (5 % apart), 1 %: told apart or flagged
 * Prints one table row per truth mode: rms and max errors, fractions within
 * the tolerances (1 % frequency, 0.5 percentage points damping) and
 * within 1 sigma, the mean reported sigma, the worst direction cosine.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "modal_run.h"

static vpms_modal_t trk;

typedef struct {
    int n, found;
    double se_f, se_z, max_f, max_z, sum_sf, sum_sz, min_dot;
    int in_tol_f, in_tol_z, in1_f, in1_z;
} acc_t;

static void acc_add(acc_t *a, const modal_result_t *r, int i, double f_true)
{
    a->n++;
    if (r->match[i] < 0) {
        return;
    }
    const vpms_modal_mode_t *o = &r->rep.mode[r->match[i]];
    a->found++;
    const double ef = fabs(r->f_err_rel[i]), ez = fabs(r->z_err[i]);
    a->se_f += ef * ef;
    a->se_z += ez * ez;
    a->max_f = ef > a->max_f ? ef : a->max_f;
    a->max_z = ez > a->max_z ? ez : a->max_z;
    a->sum_sf += o->freq_sigma_hz / f_true;
    a->sum_sz += o->damping_sigma;
    a->in_tol_f += ef < 0.01;
    a->in_tol_z += ez < 0.005;
    a->in1_f += fabs(r->f_norm[i]) < 1.0;
    a->in1_z += fabs(r->z_norm[i]) < 1.0;
    if (a->found == 1 || r->dir_dot[i] < a->min_dot) {
        a->min_dot = r->dir_dot[i];
    }
}

static void acc_print(const char *name, double f, double z, const acc_t *a)
{
    const double k = a->found > 0 ? (double)a->found : 1.0;
    printf("%-9s %5.2f %4.1f | %2d/%-2d | %6.3f %6.3f %6.3f %4.2f %4.2f | %5.3f %5.3f %5.3f %4.2f %4.2f | %5.3f\n",
           name, f, 100.0 * z, a->found, a->n,
           100.0 * sqrt(a->se_f / k), 100.0 * a->max_f, 100.0 * a->sum_sf / k,
           a->in_tol_f / k, a->in1_f / k,
           100.0 * sqrt(a->se_z / k), 100.0 * a->max_z, 100.0 * a->sum_sz / k,
           a->in_tol_z / k, a->in1_z / k, a->min_dot);
}

static void campaign(const char *name, const modal_case_t *proto, int runs, uint64_t seed0)
{
    acc_t acc[SIM_MODES_MAX];
    memset(acc, 0, sizeof acc);
    vpms_modal_config_t cfg;
    modal_accuracy_config(&cfg);
    for (int r = 0; r < runs; ++r) {
        modal_case_t c = *proto;
        c.sim.seed = seed0 + (uint64_t)r;
        modal_result_t res;
        if (modal_run(&c, &cfg, &trk, &res) != 0) {
            fprintf(stderr, "modal-mc: bad case\n");
            exit(1);
        }
        for (unsigned i = 0; i < c.sim.n; ++i) {
            acc_add(&acc[i], &res, (int)i, c.sim.mode[i].freq_hz);
        }
    }
    for (unsigned i = 0; i < proto->sim.n; ++i) {
        acc_print(name, proto->sim.mode[i].freq_hz, proto->sim.mode[i].damping0, &acc[i]);
    }
}

static int write_series(const char *dir)
{
    char path[4096];
    vpms_modal_config_t cfg;
    modal_result_t res;
    modal_case_t c;
    snprintf(path, sizeof path, "%s/flutter.csv", dir);
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        perror(path);
        return 0;
    }
    modal_flutter_config(&cfg);
    modal_case_flutter(&c, 5000, 0.03, 0.003);
    c.csv = f;
    (void)modal_run(&c, &cfg, &trk, &res);
    fclose(f);
    snprintf(path, sizeof path, "%s/three.csv", dir);
    f = fopen(path, "w");
    if (f == NULL) {
        perror(path);
        return 0;
    }
    modal_accuracy_config(&cfg);
    modal_case_three(&c, 1000, 120.0);
    c.csv = f;
    (void)modal_run(&c, &cfg, &trk, &res);
    fclose(f);
    printf("modal-mc: time series in %s/flutter.csv, %s/three.csv\n", dir, dir);
    return 1;
}

int main(int argc, char **argv)
{
    const int runs = argc > 1 ? atoi(argv[1]) : 20;
    const uint64_t shift = argc > 3 ? (uint64_t)strtoull(argv[3], NULL, 10) : 0u;
    if (runs < 1) {
        fprintf(stderr, "usage: vpms-modal-mc [RUNS [CSV_DIR [SEED_SHIFT]]]\n");
        return 2;
    }
    if (argc > 2 && strcmp(argv[2], "-") != 0) {
        if (!write_series(argv[2])) {
            return 1;
        }
    }
    printf("modal tracker Monte Carlo, %d runs per campaign, 120 s each, VPMS_MODES %d\n", runs, VPMS_MODES);
    printf("                         |       | frequency (%% of f)                 | damping (percentage points)       |\n");
    printf("campaign   f_Hz  z_%% | found | rms    max    sigma  <1%%  <1s  | rms   max   sigma <.5pp <1s | min cos(dir)\n");
    modal_case_t c;
    modal_case_three(&c, 0, 120.0);
    campaign("three", &c, runs, 1000);
    modal_case_t k = c;
    k.sim.n = 2;
    k.sim.mode[0].freq_hz = 2.0;
    k.sim.mode[0].damping0 = k.sim.mode[0].damping1 = 0.01;
    k.sim.mode[1] = c.sim.mode[2];
    k.sim.mode[1].freq_hz = 10.0;
    k.sim.mode[1].damping0 = k.sim.mode[1].damping1 = 0.05;
    campaign("corner-a", &k, runs, 2000);
    k.sim.mode[0].damping0 = k.sim.mode[0].damping1 = 0.05;
    k.sim.mode[1].damping0 = k.sim.mode[1].damping1 = 0.01;
    campaign("corner-b", &k, runs, 3000);

    /* close modes */
    modal_case_t cl;
    int apart = 0, flagged = 0, bad = 0;
    vpms_modal_config_t acfg;
    modal_accuracy_config(&acfg);
    for (int r = 0; r < runs; ++r) {
        modal_case_close(&cl, 4000 + (uint64_t)r);
        modal_result_t res;
        (void)modal_run(&cl, &acfg, &trk, &res);
        const int both = modal_close_apart(&res);
        apart += both;
        flagged += res.n_close > 0;
        bad += !both && res.n_close == 0;
    }
    printf("close 5.00/5.25 Hz 1 %%: told apart (both within 1 %%) %d/%d, CLOSE flagged %d/%d, "
           "neither (silent failure) %d/%d\n", apart, runs, flagged, runs, bad, runs);

    /* flutter onset and constant damping */
    vpms_modal_config_t fcfg;
    modal_flutter_config(&fcfg);
    int early = 0, warned = 0, other = 0;
    double zsum = 0.0, tsum = 0.0;
    for (int r = 0; r < runs; ++r) {
        modal_case_t f;
        modal_case_flutter(&f, 5000 + shift + (uint64_t)r, 0.03, 0.003);
        modal_result_t res;
        (void)modal_run(&f, &fcfg, &trk, &res);
        if (res.t_warn_watch >= 0.0) {
            warned++;
            early += res.zeta_at_warn > 0.005;
            zsum += res.zeta_at_warn;
            tsum += res.t_warn_watch;
        }
        other += res.t_warn_other >= 0.0;
    }
    printf("flutter 8 Hz 3 %% -> 0.3 %% over 120 s: warned %d/%d, before damping 0.5 %% %d/%d "
           "(mean at %.2f %%, t %.0f s), warnings on other modes %d/%d\n", warned, runs, early, runs,
           warned ? 100.0 * zsum / warned : 0.0, warned ? tsum / warned : 0.0, other, runs);
    int fa = 0;
    for (int r = 0; r < runs; ++r) {
        modal_case_t f;
        modal_case_flutter(&f, 6000 + shift + (uint64_t)r, 0.02, 0.02);
        modal_result_t res;
        (void)modal_run(&f, &fcfg, &trk, &res);
        fa += res.t_warn_watch >= 0.0 || res.t_warn_other >= 0.0;
    }
    printf("constant 2 %%: runs with any warning %d/%d\n", fa, runs);
    return 0;
}
