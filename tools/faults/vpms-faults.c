/*
 * vpms-faults: the fault campaign of issue 10 (make faults; short form in make check).
 *
 *   vpms-faults [--preset paper,tactical] [--seeds N] [--seed0 S] [--duration T]
 *               [--t0 T0] [--matrix full|short] [--fault KIND:T0:DUR[:ARG]]...
 *               [--jobs J] [--json FILE] [--strict [--relax RULE,...]] [--quiet]
 *
 * For every preset and seed: one fault-free reference run, then one run per
 * fault of the matrix (the same seed: identical sensor errors and motion; the
 * fault is the only difference). Per fault run, at every filter update: the
 * output's displacement error, sigma and integrity bits (tools/sim/judge.h: the
 * definitions of wrong, valid, available, bound(t) and recovery, shared with
 * test/test_faults.c). Figures (per axis, then the worst axis):
 *   max_during max |e| over [T0, T0+DUR] (lasting kinds: [T0, end])
 *   err30      RMS of e over the 1 s ending at anchor + 30 s (anchor = T0+DUR, or T0
 *              for a lasting kind), against bound(anchor + 30 s)
 *   recovery   sim_judge_recovery_s: from the anchor until every later update is
 *              available (valid but for SUSPECT) and within bound(t) (-1: never)
 *   wrong_valid updates flagged valid while wrong (|e| > 5 sigma on some axis; whole run)
 *   counters   end-of-run health of the fault run minus the reference run's;
 *              flags = integrity bits seen
 * Rules (issue 10, "Done when"), per seed:
 *   finite     every output value finite
 *   integrity  wrong_valid == 0
 *   accuracy   err30 <= bound on every axis
 *   valid30    the output is available at anchor + 30 s
 *   recovery5  IMU gaps/NaN of <= 0.5 s: recovery <= 5 s
 *   counted    the fault shows in a counter (non-"accepted" health counter or step status
 *              different from the reference) or in an integrity bit the reference never raised
 * Default mode asserts only finite and counted (what today's code meets) and REPORTS the
 * rest; --strict (or FAULTS_STRICT=1) asserts every rule, but those --relax names. The fault-free row ("none")
 * is checked against the same rules except counted, so the criteria are attainable.
 * Exit status 0 when every asserted rule holds. Closing line: "faults: N passed, N failed"
 * (one per preset x fault row).
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "sim/cli.h"
#include "sim/fault.h"
#include "sim/judge.h"
#include "sim/run.h"
#include "out_fields.h"

#define X(name) +1
enum { NH = 0 FAULTS_HEALTH_FIELDS };
#undef X
#define X(name) #name,
static const char *const k_hname[NH] = { FAULTS_HEALTH_FIELDS };
#undef X
static const char *const k_sname[VPMS_N_SENSORS] = { "IMU1", "IMU2", "DS", "NS" };

enum {
    R_FINITE = 1 << 0,
    R_INTEGRITY = 1 << 1,
    R_ACCURACY = 1 << 2,
    R_VALID30 = 1 << 3,
    R_RECOVERY5 = 1 << 4,
    R_COUNTED = 1 << 5,
    R_RUN = 1 << 6, /* the run itself failed (setup) */
};
static const char *const k_rule[7] = { "finite", "integrity", "accuracy", "valid30",
                                       "recovery5", "counted", "run" };

#define MAX_MATRIX 40
#define MAX_PRESETS 4

typedef struct {
    int none;        /* the fault-free row */
    sim_fault_t f;
    char spec[96];
} mrow_t;

typedef struct {
    sim_judge_upd_t *u;
    size_t n, cap;
    int oom;
} trace_t;

typedef struct {
    int preset, row;
    unsigned seed;
    int run_status;
    int finite;
    double max_during;        /* worst axis */
    double err30[3], bound[3];
    double err30_ratio;       /* max over axes of err30 / bound */
    int valid30;
    double recovery_s;        /* -1 never */
    uint32_t wrong_valid, wrong_valid_ref, n_upd;
    double first_wrong_valid_t;
    uint64_t flags_seen, flags_ref;
    uint32_t step_errors, step_errors_ref;
    int first_error;
    uint64_t injected;
    uint64_t health[VPMS_N_SENSORS][NH], health_ref[VPMS_N_SENSORS][NH];
    unsigned failed;          /* R_* bits that do not hold */
} fres_t;

static void on_update(void *ctx, unsigned run, const vpms_output_t *out, const sim_truth_t *tr,
                      vpms_status_t st)
{
    trace_t *t = ctx;
    (void)run;
    (void)st;
    if (t->n == t->cap) {
        size_t nc = t->cap ? 2 * t->cap : 32768;
        sim_judge_upd_t *nu = realloc(t->u, nc * sizeof *nu);
        if (nu == NULL) {
            t->oom = 1;
            return;
        }
        t->u = nu;
        t->cap = nc;
    }
    sim_judge_record(out, tr->disp_body1_m, &t->u[t->n++]);
}

typedef struct {
    const sim_preset_t *preset[MAX_PRESETS];
    unsigned n_presets;
    unsigned seeds;
    unsigned seed0;
    double duration_s, t0_s;
    mrow_t rows[MAX_MATRIX];
    unsigned n_rows;
    int jobs, strict, quiet;
    unsigned relaxed;        /* R_* bits --relax takes out of the strict set */
    const char *json;
} opts_t;

static vpms_status_t run_one(const opts_t *o, const sim_preset_t *p, unsigned seed,
                             const sim_fault_t *f, trace_t *tr, sim_run_result_t *res)
{
    sim_run_config_t rc;
    sim_run_config_default(&rc);
    rc.preset = p;
    rc.seed = seed;
    rc.runs = 1;
    rc.duration_s = o->duration_s;
    rc.stat_window_s = o->duration_s < 50.0 ? o->duration_s : 50.0;
    rc.faults = f;
    rc.n_faults = f != NULL ? 1u : 0u;
    rc.update_hook = on_update;
    rc.hook_ctx = tr;
    tr->n = 0;
    tr->oom = 0;
    const vpms_status_t st = sim_run(&rc, res);
    return (st == VPMS_OK && tr->oom) ? VPMS_E_FULL : st;
}

static void evaluate(const opts_t *o, const mrow_t *row, const trace_t *ref,
                     const sim_run_result_t *rref, const trace_t *tr, const sim_run_result_t *r,
                     fres_t *out)
{
    const double t0 = row->none ? o->t0_s : row->f.t0_s;
    const double anchor = row->none ? o->t0_s : sim_fault_anchor_s(&row->f);
    const double during_end = row->none ? anchor
                              : sim_fault_lasting(row->f.kind) ? o->duration_s
                                                               : row->f.t0_s + row->f.dur_s;
    double gbound[3];
    sim_judge_global_bound(ref->u, ref->n, t0, gbound);
    out->finite = 1;
    out->max_during = 0.0;
    out->wrong_valid = 0;
    out->first_wrong_valid_t = -1.0;
    out->flags_seen = 0;
    out->n_upd = (uint32_t)tr->n;
    size_t k30 = tr->n ? tr->n - 1 : 0;
    for (size_t k = 0; k < tr->n; ++k) {
        const sim_judge_upd_t *u = &tr->u[k];
        out->finite &= u->finite;
        out->flags_seen |= u->integrity;
        if (u->t_s >= t0 - 1e-9 && u->t_s <= during_end + 1e-9) {
            for (int i = 0; i < 3; ++i) {
                out->max_during = fmax(out->max_during, fabs(u->e_m[i]));
            }
        }
        if (sim_judge_valid(u) && sim_judge_wrong(u)) {
            if (out->wrong_valid == 0u) {
                out->first_wrong_valid_t = u->t_s;
            }
            ++out->wrong_valid;
        }
        if (u->t_s <= anchor + 30.0 + 1e-9) {
            k30 = k;
        }
    }
    out->flags_ref = 0;
    out->wrong_valid_ref = 0;
    for (size_t k = 0; k < ref->n; ++k) {
        const sim_judge_upd_t *u = &ref->u[k];
        out->flags_ref |= u->integrity;
        out->wrong_valid_ref += (sim_judge_valid(u) && sim_judge_wrong(u)) ? 1u : 0u;
    }
    out->err30_ratio = 0.0;
    for (int i = 0; i < 3; ++i) {
        out->bound[i] = sim_judge_bound(ref->u, ref->n, gbound, k30, i);
        out->err30[i] = tr->n ? sim_judge_rms1s(tr->u, k30, i) : INFINITY;
        const double ratio = out->bound[i] > 0.0 ? out->err30[i] / out->bound[i] : INFINITY;
        out->err30_ratio = fmax(out->err30_ratio, isnan(ratio) ? INFINITY : ratio);
    }
    out->valid30 = tr->n ? sim_judge_available(&tr->u[k30]) : 0;
    out->recovery_s = sim_judge_recovery_s(tr->u, tr->n, ref->u, ref->n, gbound, anchor);
    out->step_errors = r->step_errors;
    out->step_errors_ref = rref->step_errors;
    out->first_error = (int)r->first_error;
    out->injected = row->none ? 0u : r->fault_injected[0];
    for (int s = 0; s < VPMS_N_SENSORS; ++s) {
        const uint32_t *h = (const uint32_t *)(const void *)&r->health[s];
        const uint32_t *h0 = (const uint32_t *)(const void *)&rref->health[s];
        for (int j = 0; j < NH; ++j) {
            out->health[s][j] = h[j];
            out->health_ref[s][j] = h0[j];
        }
    }
    /* rules */
    unsigned failed = 0;
    if (!out->finite) {
        failed |= R_FINITE;
    }
    if (out->wrong_valid != 0u) {
        failed |= R_INTEGRITY;
    }
    if (!(out->err30_ratio <= 1.0)) {
        failed |= R_ACCURACY;
    }
    if (!out->valid30) {
        failed |= R_VALID30;
    }
    if (!row->none && sim_fault_is_imu(row->f.kind) && row->f.kind != SIM_FAULT_IMU1_STUCK &&
        row->f.kind != SIM_FAULT_IMU2_STUCK && row->f.dur_s <= 0.5 &&
        !(out->recovery_s >= 0.0 && out->recovery_s <= 5.0)) {
        failed |= R_RECOVERY5;
    }
    if (!row->none) {
        int shows = out->step_errors != out->step_errors_ref ||
                    (out->flags_seen & ~out->flags_ref) != 0u;
        for (int s = 0; s < VPMS_N_SENSORS; ++s) {
            for (int j = 0; j < NH; ++j) {
                if (strcmp(k_hname[j], "accepted") != 0 && out->health[s][j] > out->health_ref[s][j]) {
                    shows = 1;
                }
            }
        }
        if (!shows) {
            failed |= R_COUNTED;
        }
    }
    out->failed = failed;
}

/* One (preset, seed) job: the reference then every row. */
static int run_job(const opts_t *o, unsigned pi, unsigned seed, FILE *sink)
{
    static trace_t ref, tr;
    static sim_run_result_t rref, r;
    const sim_preset_t *p = o->preset[pi];
    vpms_status_t st = run_one(o, p, seed, NULL, &ref, &rref);
    for (unsigned ri = 0; ri < o->n_rows; ++ri) {
        fres_t fr;
        memset(&fr, 0, sizeof fr);
        fr.preset = (int)pi;
        fr.row = (int)ri;
        fr.seed = seed;
        const mrow_t *row = &o->rows[ri];
        vpms_status_t s2 = st;
        if (st == VPMS_OK && !row->none) {
            s2 = run_one(o, p, seed, &row->f, &tr, &r);
        }
        fr.run_status = (int)s2;
        if (s2 != VPMS_OK) {
            fr.failed = R_RUN;
        } else if (row->none) {
            evaluate(o, row, &ref, &rref, &ref, &rref, &fr);
        } else {
            evaluate(o, row, &ref, &rref, &tr, &r, &fr);
        }
        if (fwrite(&fr, sizeof fr, 1, sink) != 1) {
            return 1;
        }
        if (!o->quiet) {
            fprintf(stderr, "vpms-faults: %s seed %u %-28s err30/bound %8.3g  %s\n", p->name, seed,
                    row->spec, fr.err30_ratio, fr.failed ? "rules broken" : "ok");
        }
    }
    return 0;
}

static const char *const k_full[] = {
    "imu2_gap:%g:0.01", "imu2_gap:%g:0.5", "imu2_gap:%g:5", "imu1_gap:%g:0.5",
    "imu2_nan:%g:0.5", "imu1_nan:%g:0.5", "imu2_stuck:%g:2", "imu1_stuck:%g:2",
    "ns_step:%g:0:100", "clock_step:%g:0:1", "clock_step:%g:0:-0.01", "future_stamp:%g:0:1",
    "all_nan:%g:0.2", "ds_outlier:%g:100:0.05/50", "ds_dropout:%g:10", "ns_spike:%g:0:100",
    "ns_dropout:%g:5",
};
/* The short form for make check: faults today's code already counts. */
static const char *const k_short[] = {
    "imu2_gap:%g:0.5", "imu1_nan:%g:0.2", "future_stamp:%g:0:1", "clock_step:%g:0:-0.01",
    "ds_dropout:%g:10", "all_nan:%g:0.2",
};

static int add_row(opts_t *o, const char *spec)
{
    char err[256];
    if (o->n_rows >= MAX_MATRIX) {
        fprintf(stderr, "vpms-faults: too many faults\n");
        return 0;
    }
    mrow_t *m = &o->rows[o->n_rows];
    memset(m, 0, sizeof *m);
    if (strcmp(spec, "none") == 0) {
        m->none = 1;
        snprintf(m->spec, sizeof m->spec, "none");
    } else {
        if (!sim_fault_parse(spec, &m->f, err, sizeof err)) {
            fprintf(stderr, "vpms-faults: %s\n", err);
            return 0;
        }
        sim_fault_format(&m->f, m->spec, sizeof m->spec);
    }
    ++o->n_rows;
    return 1;
}

static void counters_str(const fres_t *f, char *buf, size_t len)
{
    size_t used = 0;
    buf[0] = '\0';
    for (int s = 0; s < VPMS_N_SENSORS; ++s) {
        for (int j = 0; j < NH; ++j) {
            const long long d = (long long)f->health[s][j] - (long long)f->health_ref[s][j];
            if (d != 0 && strcmp(k_hname[j], "accepted") != 0 && used < len) {
                used += (size_t)snprintf(buf + used, len - used, "%s%s.%s%+lld", used ? " " : "",
                                         k_sname[s], k_hname[j], d);
            }
        }
    }
    if (f->step_errors != f->step_errors_ref && used < len) {
        used += (size_t)snprintf(buf + used, len - used, "%sstep!=OK:%u(%s)", used ? " " : "",
                                 f->step_errors, vpms_status_str((vpms_status_t)f->first_error));
    }
    if (used == 0) {
        snprintf(buf, len, "-");
    }
}

static void rules_str(unsigned failed, char *buf, size_t len)
{
    size_t used = 0;
    buf[0] = '\0';
    for (int b = 0; b < 7; ++b) {
        if ((failed & (1u << b)) && used < len) {
            used += (size_t)snprintf(buf + used, len - used, "%s%s", used ? "," : "", k_rule[b]);
        }
    }
    if (used == 0) {
        snprintf(buf, len, "-");
    }
}

static double jnum(double v)
{
    return isfinite(v) ? v : (v > 0 ? 1e300 : (v < 0 ? -1e300 : 1e300));
}

int main(int argc, char **argv)
{
    static opts_t o;
    memset(&o, 0, sizeof o);
    o.seeds = 5;
    o.seed0 = 1;
    o.duration_s = 300.0;
    o.t0_s = 150.0;
    o.jobs = 1;
    const char *matrix = "full";
    const char *presets = "paper,tactical";
    const char *custom[MAX_MATRIX];
    unsigned n_custom = 0;
    const char *env = getenv("FAULTS_STRICT");
    o.strict = env != NULL && strcmp(env, "1") == 0;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        unsigned long long u;
        double d;
        if (strcmp(a, "--strict") == 0) {
            o.strict = 1;
            continue;
        }
        if (strcmp(a, "--quiet") == 0) {
            o.quiet = 1;
            continue;
        }
        if (strcmp(a, "--help") == 0) {
            printf("usage: vpms-faults [--preset paper,tactical] [--seeds N] [--seed0 S]\n"
                   "       [--duration T] [--t0 T0] [--matrix full|short] [--fault SPEC]...\n"
                   "       [--jobs J] [--json FILE] [--strict [--relax RULE,...]] [--quiet]\n"
                   "rules asserted: finite, counted (default); every rule with --strict or\n"
                   "FAULTS_STRICT=1. The header comment of tools/faults/vpms-faults.c defines them.\n");
            sim_fault_help(stdout);
            return 0;
        }
        if (v == NULL) {
            fprintf(stderr, "vpms-faults: %s needs a value\n", a);
            return 2;
        }
        ++i;
        if (strcmp(a, "--preset") == 0) {
            presets = v;
        } else if (strcmp(a, "--seeds") == 0 && cli_parse_u64(v, &u) && u >= 1 && u <= 1000) {
            o.seeds = (unsigned)u;
        } else if (strcmp(a, "--seed0") == 0 && cli_parse_u64(v, &u) && u <= 1000000) {
            o.seed0 = (unsigned)u;
        } else if (strcmp(a, "--duration") == 0 && cli_parse_double(v, &d) && d >= 10 && d <= 1e5) {
            o.duration_s = d;
        } else if (strcmp(a, "--t0") == 0 && cli_parse_double(v, &d) && d >= 1) {
            o.t0_s = d;
        } else if (strcmp(a, "--matrix") == 0 && (strcmp(v, "full") == 0 || strcmp(v, "short") == 0)) {
            matrix = v;
        } else if (strcmp(a, "--fault") == 0 && n_custom < MAX_MATRIX) {
            custom[n_custom++] = v;
        } else if (strcmp(a, "--jobs") == 0 && cli_parse_u64(v, &u) && u >= 1 && u <= 64) {
            o.jobs = (int)u;
        } else if (strcmp(a, "--json") == 0) {
            o.json = v;
        } else if (strcmp(a, "--relax") == 0) {
            char buf[128];
            snprintf(buf, sizeof buf, "%s", v);
            for (char *tok = strtok(buf, ","); tok != NULL; tok = strtok(NULL, ",")) {
                int b = 0;
                while (b < 6 && strcmp(tok, k_rule[b]) != 0) {
                    ++b;
                }
                if (b == 6) {
                    fprintf(stderr, "vpms-faults: --relax: unknown rule '%s'\n", tok);
                    return 2;
                }
                o.relaxed |= 1u << b;
            }
        } else {
            fprintf(stderr, "vpms-faults: bad option or value: %s %s\n", a, v);
            return 2;
        }
    }
    {
        char buf[256];
        snprintf(buf, sizeof buf, "%s", presets);
        for (char *tok = strtok(buf, ","); tok != NULL; tok = strtok(NULL, ",")) {
            const sim_preset_t *p = sim_preset_find(tok);
            if (p == NULL || o.n_presets >= MAX_PRESETS) {
                fprintf(stderr, "vpms-faults: unknown preset '%s'\n", tok);
                return 2;
            }
            o.preset[o.n_presets++] = p;
        }
    }
    add_row(&o, "none");
    if (n_custom > 0) {
        for (unsigned j = 0; j < n_custom; ++j) {
            if (!add_row(&o, custom[j])) {
                return 2;
            }
        }
    } else {
        const int full = strcmp(matrix, "full") == 0;
        const size_t n = full ? sizeof k_full / sizeof k_full[0] : sizeof k_short / sizeof k_short[0];
        for (size_t j = 0; j < n; ++j) {
            char spec[96];
            snprintf(spec, sizeof spec, full ? k_full[j] : k_short[j], o.t0_s);
            if (!add_row(&o, spec)) {
                return 2;
            }
        }
    }
    for (unsigned r = 1; r < o.n_rows; ++r) {
        if (sim_fault_anchor_s(&o.rows[r].f) + 30.0 > o.duration_s - 1e-9) {
            fprintf(stderr, "vpms-faults: %s: anchor + 30 s is beyond the %g s run\n", o.rows[r].spec,
                    o.duration_s);
            return 2;
        }
    }

    /* jobs: (preset, seed), spread over worker processes */
    const unsigned n_jobs = o.n_presets * o.seeds;
    const int nw = o.jobs < (int)n_jobs ? o.jobs : (int)n_jobs;
    FILE *part[64];
    pid_t pid[64];
    for (int w = 0; w < nw; ++w) {
        part[w] = tmpfile();
        if (part[w] == NULL) {
            fprintf(stderr, "vpms-faults: tmpfile: %s\n", strerror(errno));
            return 1;
        }
        fflush(NULL);
        pid[w] = nw > 1 ? fork() : 0;
        if (pid[w] < 0) {
            fprintf(stderr, "vpms-faults: fork: %s\n", strerror(errno));
            return 1;
        }
        if (pid[w] == 0) {
            int rc = 0;
            for (unsigned j = (unsigned)w; j < n_jobs; j += (unsigned)nw) {
                rc |= run_job(&o, j / o.seeds, o.seed0 + j % o.seeds, part[w]);
            }
            fflush(part[w]);
            if (nw > 1) {
                _exit(rc);
            }
        }
    }
    int bad_worker = 0;
    for (int w = 0; nw > 1 && w < nw; ++w) {
        int ws;
        if (waitpid(pid[w], &ws, 0) < 0 || !WIFEXITED(ws) || WEXITSTATUS(ws) != 0) {
            bad_worker = 1;
        }
    }
    if (bad_worker) {
        fprintf(stderr, "vpms-faults: a worker failed\n");
        return 1;
    }
    /* collect */
    const size_t n_res = (size_t)n_jobs * o.n_rows;
    fres_t *res = calloc(n_res, sizeof *res);
    char *have = calloc(n_res, 1);
    if (res == NULL || have == NULL) {
        return 1;
    }
    for (int w = 0; w < nw; ++w) {
        rewind(part[w]);
        fres_t fr;
        while (fread(&fr, sizeof fr, 1, part[w]) == 1) {
            const size_t idx = ((size_t)fr.preset * o.seeds + (fr.seed - o.seed0)) * o.n_rows + (size_t)fr.row;
            if (idx < n_res) {
                res[idx] = fr;
                have[idx] = 1;
            }
        }
        fclose(part[w]);
    }
    const unsigned assert_mask = o.strict ? ~o.relaxed : (unsigned)(R_FINITE | R_COUNTED | R_RUN);
    char relaxed[128];
    rules_str(o.relaxed, relaxed, sizeof relaxed);
    unsigned n_pass = 0, n_fail = 0;
    printf("\nvpms-faults: %u seed(s) from %u, %g s runs, faults at %g s; total displacement error "
           "e (IMU1 axes) vs the fault-free run of the same seed\n",
           o.seeds, o.seed0, o.duration_s, o.t0_s);
    printf("asserted rules: %s%s%s\n",
           o.strict ? "all (strict)" : "finite, counted (report mode; FAULTS_STRICT=1 for all)",
           o.strict && o.relaxed ? " but " : "", o.strict && o.relaxed ? relaxed : "");
    printf("%-8s %-27s %11s %11s %8s %9s %9s  %-22s %s\n", "preset", "fault", "maxdur(m)",
           "err30(m)", "/bound", "recov(s)", "wrongval", "rules broken (any seed)", "counters (seed 1, vs fault-free)");
    FILE *js = o.json ? fopen(o.json, "w") : NULL;
    if (o.json && js == NULL) {
        fprintf(stderr, "vpms-faults: cannot write %s\n", o.json);
        return 1;
    }
    if (js) {
        fprintf(js, "{\n  \"seeds\": %u, \"seed0\": %u, \"duration_s\": %g, \"t0_s\": %g,\n", o.seeds,
                o.seed0, o.duration_s, o.t0_s);
        fprintf(js, "  \"strict\": %d,\n", o.strict);
        fprintf(js, "  \"rows\": [\n");
    }
    int first_js = 1;
    for (unsigned pi = 0; pi < o.n_presets; ++pi) {
        for (unsigned ri = 0; ri < o.n_rows; ++ri) {
            double maxdur = 0, err30 = 0, ratio = 0, recov = 0;
            uint32_t wv = 0;
            unsigned failed = 0;
            int never = 0, missing = 0;
            const fres_t *f1 = NULL;
            for (unsigned s = 0; s < o.seeds; ++s) {
                const size_t idx = ((size_t)pi * o.seeds + s) * o.n_rows + ri;
                if (!have[idx]) {
                    missing = 1;
                    continue;
                }
                const fres_t *f = &res[idx];
                if (f1 == NULL) {
                    f1 = f;
                }
                maxdur = fmax(maxdur, f->max_during);
                ratio = fmax(ratio, f->err30_ratio);
                for (int i = 0; i < 3; ++i) {
                    err30 = fmax(err30, f->err30[i]);
                }
                if (f->recovery_s < 0) {
                    never = 1;
                }
                recov = fmax(recov, f->recovery_s);
                wv += f->wrong_valid;
                failed |= f->failed;
            }
            if (missing) {
                failed |= R_RUN;
            }
            char cnt[512], rules[128], rec[32];
            if (f1 != NULL) {
                counters_str(f1, cnt, sizeof cnt);
            } else {
                snprintf(cnt, sizeof cnt, "(no result)");
            }
            rules_str(failed, rules, sizeof rules);
            if (never) {
                snprintf(rec, sizeof rec, "never");
            } else {
                snprintf(rec, sizeof rec, "%.2f", recov);
            }
            const int ok = (failed & assert_mask) == 0u;
            ok ? ++n_pass : ++n_fail;
            printf("%-8s %-27s %11.4g %11.4g %8.3g %9s %9u  %-22s %s%s\n", o.preset[pi]->name,
                   o.rows[ri].spec, maxdur, err30, ratio, rec, wv, rules, cnt,
                   ok ? "" : "  <- FAIL");
            if (js) {
                fprintf(js, "%s    {\"preset\": \"%s\", \"fault\": \"%s\", \"max_during_m\": %.6g, "
                            "\"err30_m\": %.6g, \"err30_over_bound\": %.6g, \"recovery_s\": %.6g, "
                            "\"wrong_valid\": %u, \"rules_broken\": \"%s\", \"asserted_ok\": %s,\n"
                            "     \"seeds\": [",
                        first_js ? "" : ",\n", o.preset[pi]->name, o.rows[ri].spec, jnum(maxdur),
                        jnum(err30), jnum(ratio), never ? -1.0 : recov, wv, rules,
                        ok ? "true" : "false");
                first_js = 0;
                for (unsigned s = 0; s < o.seeds; ++s) {
                    const size_t idx = ((size_t)pi * o.seeds + s) * o.n_rows + ri;
                    const fres_t *f = &res[idx];
                    rules_str(f->failed, rules, sizeof rules);
                    counters_str(f, cnt, sizeof cnt);
                    fprintf(js,
                            "%s\n       {\"seed\": %u, \"finite\": %d, \"max_during_m\": %.6g, "
                            "\"err30_m\": [%.6g, %.6g, %.6g], \"bound_m\": [%.6g, %.6g, %.6g], "
                            "\"valid30\": %d, \"recovery_s\": %.6g, \"wrong_valid\": %u, "
                            "\"wrong_valid_fault_free\": %u, \"first_wrong_valid_s\": %.6g, "
                            "\"updates\": %u, \"flags_seen\": %llu, \"flags_fault_free\": %llu, "
                            "\"step_errors\": %u, \"injected\": %llu, \"counters\": \"%s\", "
                            "\"rules_broken\": \"%s\"}",
                            s ? "," : "", f->seed, f->finite, jnum(f->max_during), jnum(f->err30[0]),
                            jnum(f->err30[1]), jnum(f->err30[2]), f->bound[0], f->bound[1],
                            f->bound[2], f->valid30, f->recovery_s, f->wrong_valid,
                            f->wrong_valid_ref, f->first_wrong_valid_t, f->n_upd,
                            (unsigned long long)f->flags_seen, (unsigned long long)f->flags_ref,
                            f->step_errors, (unsigned long long)f->injected, cnt, rules);
                }
                fprintf(js, "]}");
            }
        }
    }
    if (js) {
        fprintf(js, "\n  ]\n}\n");
        if (fclose(js) != 0) {
            return 1;
        }
    }
    printf("faults: %u passed, %u failed\n", n_pass, n_fail);
    return n_fail == 0 ? 0 : 1;
}
