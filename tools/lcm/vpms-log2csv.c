/*
 * vpms-log2csv: an LCM log (lcm-logger) -> the simulator's CSVs, so the same
 * plotting script (tools/plot_sim.py) draws live-bench and simulated runs.
 *
 *   vpms-log2csv LOG [--out DIR] [--prefix P] [--every N] [--est-every N]
 *
 * Reads PREFIX{OUTPUT,HEALTH,TRUTH} (default prefix VPMS_), matched by tick.
 * Writes DIR/outputs.csv (every output: the estimates and their 1-sigma) and,
 * when the log holds the simulator's truth, DIR/errors.csv (every N-th tick,
 * default 10 = the filter rate; columns of tools/sim/run.c) and
 * DIR/estimates.csv (every est-every-th tick, default 100, from the health
 * messages), and DIR/modes.csv when the log holds PREFIX MODES messages (a
 * modal tracker attached: vpms-bench --modal; the columns of vpms-sim's
 * modes.csv, the truth columns NaN). Default DIR: out/.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <lcm/eventlog.h>

#include "lcm/lcm_msgs.h"
#include "sim/cli.h"
#include "sim/run.h"

static const char *const PROG = "vpms-log2csv";
static const char *const SYN = "LOG [--out DIR] [--prefix P] [--every N] [--est-every N]";
static const char *const PURPOSE =
    "An LCM log (lcm-logger, vpms-bench) -> DIR/outputs.csv, and with the simulator's truth\n"
    "DIR/errors.csv and DIR/estimates.csv. Fails on a file that is not an LCM log or holds no outputs.";
static const cli_opt_t OPTS[] = {
    {"--out", "DIR", "directory; default out", "where the CSVs go"},
    {"--prefix", "P", "channel prefix; default VPMS_", "reads POUTPUT, PHEALTH, PTRUTH"},
    {"--every", "N", "ticks, >= 1; default 10", "errors.csv row interval"},
    {"--est-every", "N", "ticks, >= 1; default 100", "estimates.csv row interval"},
    {NULL, NULL, NULL, NULL},
};

#define PI 3.14159265358979323846
#define RAD2DEGPH (180.0 / PI * 3600.0)

typedef struct {
    int have_out, have_truth, have_health;
    vpms_output_msg_t out;
    vpms_truth_msg_t truth;
    vpms_filter_health_msg_t filter[2];
} row_t;

static row_t *g_rows;
static size_t g_n, g_cap;

static row_t *row_at(int64_t tick)
{
    if (tick < 0 || tick > 100000000) {
        return NULL;
    }
    const size_t i = (size_t)tick;
    if (i >= g_cap) {
        size_t cap = g_cap ? g_cap : 4096;
        while (cap <= i) {
            cap *= 2;
        }
        row_t *nr = realloc(g_rows, cap * sizeof *nr);
        if (nr == NULL) {
            return NULL;
        }
        memset(nr + g_cap, 0, (cap - g_cap) * sizeof *nr);
        g_rows = nr;
        g_cap = cap;
    }
    if (i + 1 > g_n) {
        g_n = i + 1;
    }
    return &g_rows[i];
}

static void v3(FILE *f, const double v[3], double scale)
{
    fprintf(f, ",%.9g,%.9g,%.9g", v[0] * scale, v[1] * scale, v[2] * scale);
}

static void v3diff(FILE *f, const double a[3], const double b[3], double e[3])
{
    for (int i = 0; i < 3; ++i) {
        e[i] = a[i] - b[i];
    }
    v3(f, e, 1.0);
}

int main(int argc, char **argv)
{
    const char *log_path = NULL, *out_dir = "out", *prefix = "VPMS_";
    long every = 10, est_every = 100;
    const int pre = cli_prescan(argc, argv, PROG, SYN, PURPOSE, OPTS, 1);
    if (pre >= 0) {
        return pre;
    }
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (a[0] != '-' && log_path == NULL) {
            log_path = a;
            continue;
        }
        const char *v = argv[++i]; /* cli_prescan: options have their values */
        long long n;
        if (strcmp(a, "--out") == 0) {
            out_dir = v;
        } else if (strcmp(a, "--prefix") == 0) {
            prefix = v;
        } else if (strcmp(a, "--every") == 0 && cli_parse_long(v, 1, 1000000000, &n)) {
            every = (long)n;
        } else if (strcmp(a, "--est-every") == 0 && cli_parse_long(v, 1, 1000000000, &n)) {
            est_every = (long)n;
        } else {
            return cli_bad_value(PROG, a, v, "ticks, >= 1");
        }
    }
    if (log_path == NULL) {
        cli_print_help(stderr, PROG, SYN, PURPOSE, OPTS);
        return CLI_EXIT_USAGE;
    }
    char ch_out[128], ch_health[128], ch_truth[128];
    snprintf(ch_out, sizeof ch_out, "%sOUTPUT", prefix);
    snprintf(ch_health, sizeof ch_health, "%sHEALTH", prefix);
    snprintf(ch_truth, sizeof ch_truth, "%sTRUTH", prefix);
    lcm_eventlog_t *log = lcm_eventlog_create(log_path, "r");
    if (log == NULL) {
        fprintf(stderr, "vpms-log2csv: cannot read %s: %s\n", log_path, strerror(errno));
        return 1;
    }
    char ch_modes[128];
    snprintf(ch_modes, sizeof ch_modes, "%sMODES", prefix);
    FILE *fm = NULL; /* modes.csv, opened at the first MODES message */
    uint64_t n_modes = 0;
    uint64_t n_out = 0, n_truth = 0, n_health = 0, n_bad = 0, n_events = 0;
    static vpms_health_msg_t hm;
    for (lcm_eventlog_event_t *ev; (ev = lcm_eventlog_read_next_event(log)) != NULL;
         lcm_eventlog_free_event(ev)) {
        const int len = (int)ev->datalen;
        ++n_events;
        if (strcmp(ev->channel, ch_out) == 0) {
            vpms_output_msg_t m;
            row_t *r;
            if (vpms_output_msg_t_decode(ev->data, 0, len, &m) < 0 || (r = row_at(m.tick)) == NULL) {
                ++n_bad;
                continue;
            }
            r->out = m;
            r->have_out = 1;
            ++n_out;
        } else if (strcmp(ev->channel, ch_truth) == 0) {
            vpms_truth_msg_t m;
            row_t *r;
            if (vpms_truth_msg_t_decode(ev->data, 0, len, &m) < 0 || (r = row_at(m.seq)) == NULL) {
                ++n_bad;
                continue;
            }
            r->truth = m;
            r->have_truth = 1;
            ++n_truth;
        } else if (strcmp(ev->channel, ch_health) == 0) {
            row_t *r;
            if (vpms_health_msg_t_decode(ev->data, 0, len, &hm) < 0 || (r = row_at(hm.tick)) == NULL) {
                ++n_bad;
                continue;
            }
            memcpy(r->filter, hm.filter, sizeof r->filter);
            r->have_health = 1;
            ++n_health;
        } else if (strcmp(ev->channel, ch_modes) == 0) {
            vpms_modes_msg_t m;
            static vpms_output_t o;
            if (vpms_modes_msg_t_decode(ev->data, 0, len, &m) < 0 || !vlcm_modes_from_msg(&m, &o)) {
                ++n_bad;
                continue;
            }
            if (fm == NULL) {
                char mp[4096];
                snprintf(mp, sizeof mp, "%s/modes.csv", out_dir);
                if ((mkdir(out_dir, 0777) != 0 && errno != EEXIST) || (fm = fopen(mp, "w")) == NULL) {
                    fprintf(stderr, "vpms-log2csv: cannot write %s\n", mp);
                    return 1;
                }
                sim_modes_csv_header(fm);
            }
            sim_modes_csv_rows(fm, NULL, m.t_us, &o.modal);
            ++n_modes;
        }
    }
    lcm_eventlog_destroy(log);
    if (n_events == 0u) {
        fprintf(stderr, "vpms-log2csv: %s: not an LCM log (no event found)\n", log_path);
        return 1;
    }
    if (n_out == 0u) {
        fprintf(stderr, "vpms-log2csv: %s: %llu events but no %s message (a recording of sensors only? "
                        "replay it: vpms-bench --replay LOG --config FILE --csv DIR)\n",
                log_path, (unsigned long long)n_events, ch_out);
        return 1;
    }
    if (mkdir(out_dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "vpms-log2csv: cannot create %s: %s\n", out_dir, strerror(errno));
        return 1;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/outputs.csv", out_dir);
    FILE *fo = fopen(path, "w");
    FILE *fe = NULL, *fs = NULL;
    if (n_truth > 0u) {
        snprintf(path, sizeof path, "%s/errors.csv", out_dir);
        fe = fopen(path, "w");
        snprintf(path, sizeof path, "%s/estimates.csv", out_dir);
        fs = fopen(path, "w");
    }
    if (fo == NULL || (n_truth > 0u && (fe == NULL || fs == NULL))) {
        fprintf(stderr, "vpms-log2csv: cannot write in %s\n", out_dir);
        return 1;
    }
    fprintf(fo, "t_s,tick,filter_updated,disp_x_m,disp_y_m,disp_z_m,vel_x_mps,vel_y_mps,vel_z_mps,"
                "acc_x_mps2,acc_y_mps2,acc_z_mps2,dyn_disp_x_m,dyn_disp_y_m,dyn_disp_z_m,"
                "disp_sigma_x_m,disp_sigma_y_m,disp_sigma_z_m,vel_sigma_x_mps,vel_sigma_y_mps,"
                "vel_sigma_z_mps,acc_sigma_x_mps2,acc_sigma_y_mps2,acc_sigma_z_mps2\n");
    if (fe != NULL) {
        fprintf(fe, "t_s,disp_err_x_m,disp_err_y_m,disp_err_z_m,"
                    "dyn_disp_err_x_m,dyn_disp_err_y_m,dyn_disp_err_z_m,"
                    "vel_err_x_mps,vel_err_y_mps,vel_err_z_mps,"
                    "acc_err_x_mps2,acc_err_y_mps2,acc_err_z_mps2,"
                    "disp_sigma_x_m,disp_sigma_y_m,disp_sigma_z_m,"
                    "vel_sigma_x_mps,vel_sigma_y_mps,vel_sigma_z_mps,"
                    "acc_sigma_x_mps2,acc_sigma_y_mps2,acc_sigma_z_mps2,"
                    "disp_true_x_m,disp_true_y_m,disp_true_z_m,nees,"
                    "vel_rel_err_x_mps,vel_rel_err_y_mps,vel_rel_err_z_mps,"
                    "acc_rel_err_x_mps2,acc_rel_err_y_mps2,acc_rel_err_z_mps2,"
                    "vel_rel_true_x_mps,vel_rel_true_y_mps,vel_rel_true_z_mps\n");
        fprintf(fs, "t_s");
        for (int i = 1; i <= 2; ++i) {
            const char *ax = "xyz";
            for (int k = 0; k < 3; ++k) fprintf(fs, ",imu%d_gyro_est_%c_degph", i, ax[k]);
            for (int k = 0; k < 3; ++k) fprintf(fs, ",imu%d_gyro_true_%c_degph", i, ax[k]);
            for (int k = 0; k < 3; ++k) fprintf(fs, ",imu%d_gyro_sigma_%c_degph", i, ax[k]);
            for (int k = 0; k < 3; ++k) fprintf(fs, ",imu%d_acc_est_%c_mps2", i, ax[k]);
            for (int k = 0; k < 3; ++k) fprintf(fs, ",imu%d_acc_true_%c_mps2", i, ax[k]);
            for (int k = 0; k < 3; ++k) fprintf(fs, ",imu%d_acc_sigma_%c_mps2", i, ax[k]);
        }
        fprintf(fs, "\n");
    }
    uint64_t n_err = 0, n_est = 0;
    for (size_t k = 0; k < g_n; ++k) {
        const row_t *r = &g_rows[k];
        if (!r->have_out) {
            continue;
        }
        const vpms_output_msg_t *o = &r->out;
        const double t_s = (double)o->t_us * 1e-6;
        fprintf(fo, "%.9g,%lld,%d", t_s, (long long)o->tick, o->filter_updated ? 1 : 0);
        v3(fo, o->disp_body1_m, 1.0);
        v3(fo, o->vel_body1_mps, 1.0);
        v3(fo, o->acc_body1_mps2, 1.0);
        v3(fo, o->dyn_disp_body1_m, 1.0);
        v3(fo, o->disp_sigma_m, 1.0);
        v3(fo, o->vel_sigma_mps, 1.0);
        v3(fo, o->acc_sigma_mps2, 1.0);
        fprintf(fo, "\n");
        if (fe == NULL || !r->have_truth) {
            continue;
        }
        const vpms_truth_msg_t *tr = &r->truth;
        if (o->tick % every == 0) {
            double ed[3], ey[3], ev[3], ea[3];
            fprintf(fe, "%.9g", t_s);
            v3diff(fe, o->disp_body1_m, tr->disp_body1_m, ed);
            v3diff(fe, o->dyn_disp_body1_m, tr->dyn_disp_body1_m, ey);
            v3diff(fe, o->vel_body1_mps, tr->vel_body1_mps, ev);
            v3diff(fe, o->acc_body1_mps2, tr->acc_body1_mps2, ea);
            v3(fe, o->disp_sigma_m, 1.0);
            v3(fe, o->vel_sigma_mps, 1.0);
            v3(fe, o->acc_sigma_mps2, 1.0);
            v3(fe, tr->disp_body1_m, 1.0);
            const double e6[6] = {ed[0], ed[1], ed[2], ev[0], ev[1], ev[2]};
            double nees = -1.0;
            if (!sim_nees6(e6, o->dispvel_cov, &nees)) {
                nees = -1.0;
            }
            fprintf(fe, ",%.9g", nees);
            double evr[3], ear[3];
            v3diff(fe, o->vel_rel_body1_mps, tr->vel_rel_body1_mps, evr);
            v3diff(fe, o->acc_rel_body1_mps2, tr->acc_rel_body1_mps2, ear);
            v3(fe, tr->vel_rel_body1_mps, 1.0);
            fprintf(fe, "\n");
            ++n_err;
        }
        if (o->tick % est_every == 0 && r->have_health) {
            fprintf(fs, "%.9g", t_s);
            for (int i = 0; i < 2; ++i) {
                const vpms_filter_health_msg_t *f = &r->filter[i];
                v3(fs, f->gyro_sys_rad_s, RAD2DEGPH);
                v3(fs, tr->gyro_sys_rad_s[i], RAD2DEGPH);
                v3(fs, f->gyro_sys_sigma, RAD2DEGPH);
                v3(fs, f->acc_sys_mps2, 1.0);
                v3(fs, tr->acc_sys_mps2[i], 1.0);
                v3(fs, f->acc_sys_sigma, 1.0);
            }
            fprintf(fs, "\n");
            ++n_est;
        }
    }
    int ok = fclose(fo) == 0;
    if (fm != NULL) {
        ok &= fclose(fm) == 0;
    }
    if (fe != NULL) {
        ok &= fclose(fe) == 0;
        ok &= fclose(fs) == 0;
    }
    free(g_rows);
    printf("vpms-log2csv: %llu outputs, %llu health, %llu truth messages (%llu undecodable); "
           "wrote %s/outputs.csv",
           (unsigned long long)n_out, (unsigned long long)n_health, (unsigned long long)n_truth,
           (unsigned long long)n_bad, out_dir);
    if (fe != NULL) {
        printf(", errors.csv (%llu rows), estimates.csv (%llu rows)", (unsigned long long)n_err,
               (unsigned long long)n_est);
    }
    if (fm != NULL) {
        printf(", modes.csv (%llu solves)", (unsigned long long)n_modes);
    }
    printf("\n");
    return ok ? 0 : 1;
}
