/*
 * vpms-sim: the paper's scenario (issue 5) through the library's HAL.
 *
 *   vpms-sim [--scenario paper|tactical] [--seed S] [--duration T] [--runs N]
 *            [--correction closed|open] [--out DIR] [--hp-corner HZ] [--quiet]
 *            [--lcm URL [--speed X] [--no-truth]] [--can IFACE]
 *
 * With --lcm the scenario's sensor samples (and truth) are streamed over LCM,
 * paced at X times real time (default 1), for vpms-bench; nothing is written.
 * With --can the sensor frames go on a SocketCAN bus (port/socketcan/PROTOCOL.md),
 * paced by the consumer's FLOW frames.
 *
 * Defaults: paper, seed 1, 300 s, 1 run, closed, out/. Run i uses seed S + i.
 * Writes DIR/errors.csv and DIR/estimates.csv (run 0), DIR/summary.json (all
 * runs; fixed formatting, no timing, so one seed gives byte-identical output),
 * prints the comparison table with the paper's figures and the targets.
 * Wall-clock speed goes to stdout only.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "sim/cfgwrite.h"
#include "sim/cli.h"
#include "sim/run.h"
#include "can/can_sim.h"
#ifdef VPMS_WITH_LCM
#include <lcm/lcm.h>
#include "lcm/lcm_stream.h"
#endif

static const char *const PROG = "vpms-sim";
static const char *const SYN = "[options]  (defaults: paper, seed 1, 300 s, 1 run, closed, out/)";
static const char *const PURPOSE =
    "The paper's scenario through the library: error CSVs and summary.json in DIR,\n"
    "or the sensor stream on LCM (--lcm) or CAN (--can). Run i uses seed S+i.";
static const cli_opt_t OPTS[] = {
    {"--scenario", "NAME", "paper|tactical|flight; default paper", "sensor and vibration preset"},
    {"--preset", "NAME", "paper|tactical", "same as --scenario"},
    {"--seed", "S", "integer >= 0; default 1", "random seed of run 0"},
    {"--duration", "T", "s, 1..1e6; default 300", "simulated time per run"},
    {"--runs", "N", "1..100000; default 1", "Monte Carlo runs"},
    {"--correction", "MODE", "closed|open; default closed", "filter correction (eq. 8.1)"},
    {"--hp-corner", "HZ", "Hz, > 0; default 0.1", "dynamic-displacement high-pass corner"},
    {"--out", "DIR", "directory; default out", "where the CSVs and summary.json go"},
    {"--write-config", "FILE", "path", "write the scenario's vpms configuration (INI, vpms-config) and exit"},
    {"--quiet", NULL, NULL, "no progress lines"},
    {"--lcm", "URL", "LCM URL", "stream the sensors (and truth) over LCM instead"},
    {"--speed", "X", ">= 0, x real time; 0 = as fast as possible; default 1", "--lcm pacing"},
    {"--no-truth", NULL, NULL, "--lcm: sensors only, no truth messages"},
    {"--can", "IFACE", "SocketCAN interface", "put the sensor frames on a CAN bus instead"},
    {"--modal", "ON", "on|off; default on when the preset has wing modes (flight)", "attach the modal tracker: modes.csv, summary.json modes, the modal table"},
    {"--sched", "MODE", "step|split; default step", "vpms_step, or vpms_tick + vpms_epoch (the filter task right after each tick)"},
    {"--fus-sine", "F:RX,RY,RZ[:LX,LY,LZ]", "Hz, deg, mm; up to 4", "rigid fuselage sinusoid (NS, IMU1, IMU2 together)"},
    {"--fus-bb", "RX,RY,RZ[:LX,LY,LZ]", "deg, mm RMS", "broadband rigid fuselage vibration"},
    {"--fus-band", "LO:HI", "Hz; default 0.5:30", "band of --fus-bb"},
    {"--flex", "F:RX,RY,RZ", "Hz, deg", "extra IMU1 flex relative to the NS"},
    {"--ns-rate", "HZ", "1..1000, divides 1e6", "NS sample (attitude) rate"},
    {"--ns-pos-rate", "HZ", "1..1000, divides 1e6", "NS position fix rate"},
    {"--ns-latency-ms", "MS", "0..400", "NS delivery latency"},
    {"--ns-jitter-us", "US", ">= 0", "NS time-stamp error sigma"},
    {"--no-imu1-vib", NULL, NULL, "IMU1 rigid with the NS (no flex at all)"},
    {"--ns-carry", "MODE", "ns|imu1|blend|mount; default mount", "filter: how the NS attitude is carried between its samples"},
    {"--att-lever", "RAD", "0..0.1", "filter: carried NS attitude sigma times the lever arms"},
    {"--fault", "KIND:T0:DUR[:ARG]", "s; repeatable, kinds below", "inject a fault into the sample stream (not with --lcm)"},
    {NULL, NULL, NULL, NULL},
};

#define DEG2RAD (3.14159265358979323846 / 180.0)

/* "F:A,B,C[:D,E,G]" (nf = 1) or "A,B,C[:D,E,G]" (nf = 0) */
static int parse_vec(const char *v, int nf, double *f, double a[3], double b[3])
{
    char tail[8];
    int n;
    b[0] = b[1] = b[2] = 0.0;
    if (nf) {
        n = sscanf(v, "%lf:%lf,%lf,%lf:%lf,%lf,%lf%7s", f, &a[0], &a[1], &a[2], &b[0], &b[1], &b[2],
                   tail);
        return (n == 4 || n == 7) && *f > 0.0;
    }
    n = sscanf(v, "%lf,%lf,%lf:%lf,%lf,%lf%7s", &a[0], &a[1], &a[2], &b[0], &b[1], &b[2], tail);
    return n == 3 || n == 6;
}

/* the issue-12 options edit a copy of the chosen preset */
static sim_preset_t g_custom;

static sim_preset_t *custom(sim_run_config_t *rc)
{
    if (rc->preset != &g_custom) {
        g_custom = *rc->preset;
        rc->preset = &g_custom;
    }
    return &g_custom;
}


/* The configuration the scenario gives the filter, as a file for vpms-config
 * and vpms-bench --config (a recording replayed as if from real hardware). */
static int write_scenario_config(const sim_run_config_t *rc, const char *path)
{
    static sim_scenario_t sc;
    static vpms_t sys;
    vpms_config_t cfg;
    const vpms_status_t st =
        sim_scenario_setup(&sc, rc->preset, rc->seed, rc->hp_corner_hz, rc->correction, &cfg, &sys);
    if (st != VPMS_OK) {
        fprintf(stderr, "%s: set-up failed: %s\n", PROG, vpms_status_str(st));
        return 1;
    }
    FILE *f = strcmp(path, "-") == 0 ? stdout : fopen(path, "w");
    char title[160];
    snprintf(title, sizeof title, "vpms-sim --scenario %s --seed %llu", rc->preset->name,
             (unsigned long long)rc->seed);
    if (f == NULL || cfgfile_write(f, &cfg, title) != 0 || (f != stdout && fclose(f) != 0)) {
        fprintf(stderr, "%s: cannot write %s\n", PROG, path);
        return 1;
    }
    return 0;
}

static double vmax3(const double v[3])
{
    return fmax(v[0], fmax(v[1], v[2]));
}

static const char *pf(int ok)
{
    return ok ? "PASS" : "FAIL";
}

/* The modal table of run 0 at the end, next to the preset's wing modes. */
static void print_modes(const sim_run_config_t *rc, const sim_run_result_t *r)
{
    const vpms_modal_output_t *mo = &r->modal0;
    printf("\nmodal tracker (run 0, end): %u modes, %u solves, %u ticks not fed (output not valid), first 20 s skipped, warning %s\n",
           mo->n_valid, mo->n_solves, mo->n_skipped, mo->warn ? "RAISED" : "none");
    printf("  freq_hz   sigma   damping_%%  sigma   trend_%%/s   truth: freq_hz damping_%%  flags\n");
    for (int i = 0; i < VPMS_MODES; ++i) {
        const vpms_modal_brief_t *b = &mo->mode[i];
        if (!(b->flags & VPMS_MODAL_F_VALID)) {
            continue;
        }
        const int j = sim_modal_truth(rc->preset, b->freq_hz);
        char tr[48] = "  (none within 10 %)";
        if (j >= 0) {
            snprintf(tr, sizeof tr, "%8.3f  %7.2f", rc->preset->wing.mode[j].freq_hz,
                     100.0 * rc->preset->wing.mode[j].zeta);
        }
        printf("  %7.3f  %6.3f   %7.2f  %6.2f   %+8.4f   %s   %s%s%s%s\n", b->freq_hz,
               b->freq_sigma_hz, 100.0 * b->damping, 100.0 * b->damping_sigma, 100.0 * b->trend_per_s,
               tr, (b->flags & VPMS_MODAL_F_CLOSE) ? "CLOSE " : "",
               (b->flags & VPMS_MODAL_F_WEAK) ? "WEAK " : "",
               (b->flags & VPMS_MODAL_F_WARN_LOW) ? "WARN_LOW " : "",
               (b->flags & VPMS_MODAL_F_WARN_TREND) ? "WARN_TREND" : "");
    }
    if (rc->preset->wing.n_modes > 0u) {
        printf("  (the preset realises each wing mode as a %u-component multisine: a run's sample\n"
               "   damping is not the nominal one; exact modal truth: make modal-mc)\n",
               SIM_WING_COMP);
    }
}

static void print_table(const sim_run_config_t *rc, const sim_run_result_t *r)
{
    const int tactical = strcmp(rc->preset->name, "tactical") == 0;
    printf("\nvpms-sim: scenario %s, %u run(s) from seed %llu, %.0f s, %s loop; "
           "RMS over the last %.0f s, mean over runs; IMU1 axes (X fwd, Y up, Z right wing)\n",
           rc->preset->name, rc->runs, (unsigned long long)rc->seed, rc->duration_s,
           rc->correction == VPMS_OPEN_LOOP ? "open" : "closed", rc->stat_window_s);
    printf("%-34s %11s %11s %11s   %s\n", "figure", "x", "y", "z", "paper (Figs. 2-5)");
    printf("%-34s %11.5f %11.5f %11.5f   0.016-0.018\n", "displacement, total (m)", r->disp_rms_m[0],
           r->disp_rms_m[1], r->disp_rms_m[2]);
    printf("%-34s %11.5f %11.5f %11.5f\n", "  DS floor |DS systematic| (m)", r->ds_floor_m[0],
           r->ds_floor_m[1], r->ds_floor_m[2]);
    printf("%-34s %11.5f %11.5f %11.5f\n", "  filter 1-sigma (m)", r->disp_sigma_m[0],
           r->disp_sigma_m[1], r->disp_sigma_m[2]);
    printf("%-34s %11.5f %11.5f %11.5f   -\n", "displacement, dynamic (m)", r->dyn_disp_rms_m[0],
           r->dyn_disp_rms_m[1], r->dyn_disp_rms_m[2]);
    printf("%-34s %11.5f %11.5f %11.5f   0.002-0.005\n", "velocity (m/s)", r->vel_rms_mps[0],
           r->vel_rms_mps[1], r->vel_rms_mps[2]);
    printf("%-34s %11.5f %11.5f %11.5f   -\n", "acceleration (m/s^2)", r->acc_rms_mps2[0],
           r->acc_rms_mps2[1], r->acc_rms_mps2[2]);
    printf("%-34s %11.6f %11.6f %11.6f   0.0003-0.0004 (vertical)\n",
           "acc bias error, IMU2 (m/s^2)", r->acc_bias_err_mps2[1][0], r->acc_bias_err_mps2[1][1],
           r->acc_bias_err_mps2[1][2]);
    printf("%-34s %11.4f %11.4f %11.4f   0.06-0.08 (horizontal)\n", "gyro bias error, IMU2 (deg/h)",
           r->gyro_bias_err_degph[1][0], r->gyro_bias_err_degph[1][1], r->gyro_bias_err_degph[1][2]);
    printf("%-34s %11.6f %11.6f %11.6f\n", "acc bias error, IMU1 (m/s^2)", r->acc_bias_err_mps2[0][0],
           r->acc_bias_err_mps2[0][1], r->acc_bias_err_mps2[0][2]);
    printf("%-34s %11.4f %11.4f %11.4f\n", "gyro bias error, IMU1 (deg/h)",
           r->gyro_bias_err_degph[0][0], r->gyro_bias_err_degph[0][1], r->gyro_bias_err_degph[0][2]);
    printf("%-34s %11.3f   (6 dof; 95%% interval of the mean: target 3-12)\n", "NEES mean (disp+vel)",
           r->nees_mean);

    printf("\nerror growth: RMS over the 10 s before t (mean over runs, x/y/z)\n");
    printf("%8s  %-29s  %-29s  %-29s\n", "t (s)", "displacement total (m)", "dynamic (m)",
           "velocity (m/s)");
    for (unsigned g = 0; g < r->n_growth; ++g) {
        printf("%8.0f  %9.5f %9.5f %9.5f  %9.5f %9.5f %9.5f  %9.5f %9.5f %9.5f\n", r->growth_t_s[g],
               r->growth_disp_m[g][0], r->growth_disp_m[g][1], r->growth_disp_m[g][2],
               r->growth_dyn_m[g][0], r->growth_dyn_m[g][1], r->growth_dyn_m[g][2],
               r->growth_vel_mps[g][0], r->growth_vel_mps[g][1], r->growth_vel_mps[g][2]);
    }

    const double dyn_lim = tactical ? 0.005 : 0.004, vel_lim = tactical ? 0.004 : 0.002;
    const double ds_sig = rc->preset->ds.bias_sigma_m;
    int floor_ok = 1, sig_ok = 1;
    for (int i = 0; i < 3; ++i) {
        floor_ok &= fabs(r->disp_rms_m[i] - r->ds_floor_m[i]) <= 0.1 * r->ds_floor_m[i];
        sig_ok &= fabs(r->disp_sigma_m[i] - ds_sig) <= 0.1 * ds_sig;
    }
    const double gyro_h = fmax(r->gyro_bias_err_degph[1][0], r->gyro_bias_err_degph[1][2]);
    printf("\ntargets (issue 5; defined for closed loop, 20 runs, last 50 s of 300 s%s)\n",
           (rc->runs == 20u && rc->correction == VPMS_CLOSED_LOOP && rc->duration_s == 300.0)
               ? ""
               : "; this run differs, indicative only");
    printf("  %-58s %10.5f  %s\n", tactical ? "dynamic displacement RMS <= 0.005 m (max axis)"
                                             : "dynamic displacement RMS <= 0.004 m (max axis)",
           vmax3(r->dyn_disp_rms_m), pf(vmax3(r->dyn_disp_rms_m) <= dyn_lim));
    printf("  %-58s %10.5f  %s\n", tactical ? "velocity RMS <= 0.004 m/s (max axis)"
                                             : "velocity RMS <= 0.002 m/s (max axis)",
           vmax3(r->vel_rms_mps), pf(vmax3(r->vel_rms_mps) <= vel_lim));
    printf("  %-58s %10s  %s\n", "total displacement within 10% of the DS floor (each axis)", "",
           pf(floor_ok));
    printf("  %-58s %10s  %s\n", "  and the filter's sigma within 10% of the DS sigma", "",
           pf(sig_ok));
    printf("  %-58s %10.6f  %s\n", "vertical (Y) accelerometer bias error <= 0.0003 m/s^2",
           r->acc_bias_err_mps2[1][1], pf(r->acc_bias_err_mps2[1][1] <= 0.0003));
    printf("  %-58s %10.4f  %s\n", "horizontal (X, Z) gyro bias error <= 0.06 deg/h", gyro_h,
           pf(gyro_h <= 0.06));
    /* the filter's own sigma says what the run's measurements can resolve */
    printf("  %-58s %10.4f\n", "  the filter's sigma of it (max of X, Z)",
           fmax(r->gyro_bias_sigma_degph[1][0], r->gyro_bias_sigma_degph[1][2]));
    printf("  %-58s %10.3f  %s\n", "mean NEES (6 dof) in [3, 12]", r->nees_mean,
           pf(r->nees_mean >= 3.0 && r->nees_mean <= 12.0));
    {
        const char *nm[VPMS_N_SENSORS] = {"IMU1", "IMU2", "DS", "NS"};
        printf("  health (run 0): ");
        for (int k = 0; k < VPMS_N_SENSORS; ++k) {
            const vpms_sensor_health_t *h = &r->health[k];
            printf("%s %u ok, %u range, %u gate, %u missing%s", nm[k], h->accepted, h->rejected_range,
                   h->rejected_gate, h->missing, k + 1 < VPMS_N_SENSORS ? "; " : "\n");
        }
    }
    if (r->step_errors != 0u) {
        printf("  note: %u tick(s) returned %s\n", r->step_errors, vpms_status_str(r->first_error));
    }
}

int main(int argc, char **argv)
{
    sim_run_config_t rc;
    sim_run_config_default(&rc);
    const char *out_dir = "out";
    const char *lcm_url = NULL;
    const char *can_iface = NULL;
    double speed = 1.0;
    int quiet = 0;
    int truth = 1;
    const char *write_config = NULL;
    int modal = -1; /* --modal: -1 auto (on when the preset has wing modes) */
    static sim_fault_t faults[SIM_MAX_FAULTS];
    unsigned n_faults = 0;
    const int pre = cli_prescan(argc, argv, PROG, SYN, PURPOSE, OPTS, 0);
    if (pre >= 0) {
        for (int i = 1; pre == 0 && i < argc; ++i) {
            if (strcmp(argv[i], "--help") == 0) {
                sim_fault_help(stdout);
            }
        }
        return pre;
    }
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
        unsigned long long u;
        double d, r3[3], l3[3];
        if (strcmp(a, "--quiet") == 0) {
            quiet = 1;
            continue;
        }
        if (strcmp(a, "--no-imu1-vib") == 0) { /* IMU1 rigid with the NS (no flex) */
            sim_preset_t *c = custom(&rc);
            memset(&c->vib_imu1, 0, sizeof c->vib_imu1);
            c->vib_imu1.band_lo_hz = 0.5;
            c->vib_imu1.band_hi_hz = 20.0;
            c->vib_imu1.shape_f0_hz = 5.0;
            c->vib_imu1.shape_zeta = 0.3;
            memset(&c->flex, 0, sizeof c->flex);
            continue;
        }
        if (strcmp(a, "--no-truth") == 0) { /* --lcm: sensors only */
            truth = 0;
            continue;
        }
        ++i; /* cli_prescan: every other option has its value */
        if (strcmp(a, "--scenario") == 0 || strcmp(a, "--preset") == 0) {
            if (rc.preset == &g_custom) {
                fprintf(stderr, "vpms-sim: --scenario must come before the motion options\n");
                return 2;
            }
            rc.preset = sim_preset_find(v);
            if (rc.preset == NULL) {
                fprintf(stderr, "vpms-sim: unknown scenario '%s' (paper, tactical, flight)\n", v);
                return 2;
            }
        } else if (strcmp(a, "--seed") == 0 && cli_parse_u64(v, &u)) {
            rc.seed = (uint64_t)u;
        } else if (strcmp(a, "--runs") == 0 && cli_parse_u64(v, &u) && u >= 1u && u <= 100000u) {
            rc.runs = (unsigned)u;
        } else if (strcmp(a, "--duration") == 0 && cli_parse_double(v, &d) && d >= 1.0 && d <= 1e6) {
            rc.duration_s = d;
        } else if (strcmp(a, "--hp-corner") == 0 && cli_parse_double(v, &d) && d > 0.0) {
            rc.hp_corner_hz = d;
        } else if (strcmp(a, "--correction") == 0 && strcmp(v, "closed") == 0) {
            rc.correction = VPMS_CLOSED_LOOP;
        } else if (strcmp(a, "--correction") == 0 && strcmp(v, "open") == 0) {
            rc.correction = VPMS_OPEN_LOOP;
        } else if (strcmp(a, "--write-config") == 0) {
            write_config = v;
        } else if (strcmp(a, "--out") == 0) {
            out_dir = v;
        } else if (strcmp(a, "--lcm") == 0) {
            lcm_url = v;
        } else if (strcmp(a, "--fault") == 0) {
            char err[256];
            if (n_faults >= SIM_MAX_FAULTS) {
                fprintf(stderr, "vpms-sim: at most %d faults\n", SIM_MAX_FAULTS);
                return 2;
            }
            if (!sim_fault_parse(v, &faults[n_faults], err, sizeof err)) {
                fprintf(stderr, "vpms-sim: %s\n", err);
                return 2;
            }
            ++n_faults;
        } else if (strcmp(a, "--can") == 0) {
            can_iface = v;
        } else if (strcmp(a, "--speed") == 0 && cli_parse_double(v, &d) && d >= 0.0) {
            speed = d;
        } else if (strcmp(a, "--fus-sine") == 0 && parse_vec(v, 1, &d, r3, l3) &&
                   (rc.preset != &g_custom || g_custom.fus.n_sines < 4u)) {
            sim_preset_t *c = custom(&rc);
            sim_mode_t *m = &c->fus.sines[c->fus.n_sines++];
            m->freq_hz = d;
            for (int k = 0; k < 3; ++k) {
                m->ang_amp_rad[k] = r3[k] * DEG2RAD;
                m->lin_amp_m[k] = l3[k] * 1e-3;
            }
        } else if (strcmp(a, "--fus-bb") == 0 && parse_vec(v, 0, &d, r3, l3)) {
            sim_preset_t *c = custom(&rc);
            for (int k = 0; k < 3; ++k) {
                c->fus.bb_rot_rms_rad[k] = r3[k] * DEG2RAD;
                c->fus.bb_lin_rms_m[k] = l3[k] * 1e-3;
            }
            c->fus.bb_terms = SIM_FUS_BB_MAX;
            if (!(c->fus.bb_hi_hz > 0.0)) {
                c->fus.bb_lo_hz = 0.5;
                c->fus.bb_hi_hz = 30.0;
            }
        } else if (strcmp(a, "--fus-band") == 0 && sscanf(v, "%lf:%lf", &r3[0], &r3[1]) == 2 &&
                   r3[0] > 0.0 && r3[1] > r3[0]) {
            sim_preset_t *c = custom(&rc);
            c->fus.bb_lo_hz = r3[0];
            c->fus.bb_hi_hz = r3[1];
        } else if (strcmp(a, "--flex") == 0 && parse_vec(v, 1, &d, r3, l3)) {
            sim_preset_t *c = custom(&rc);
            c->flex.freq_hz = d;
            for (int k = 0; k < 3; ++k) {
                c->flex.ang_amp_rad[k] = r3[k] * DEG2RAD;
                c->flex.lin_amp_m[k] = l3[k] * 1e-3;
            }
        } else if (strcmp(a, "--ns-rate") == 0 && cli_parse_u64(v, &u) && u >= 1u && u <= 1000u &&
                   1000000u % u == 0u) {
            custom(&rc)->ns_rate_hz = (uint32_t)u;
        } else if (strcmp(a, "--ns-pos-rate") == 0 && cli_parse_u64(v, &u) && u >= 1u &&
                   u <= 1000u && 1000000u % u == 0u) {
            custom(&rc)->ns_pos_rate_hz = (uint32_t)u;
        } else if (strcmp(a, "--ns-latency-ms") == 0 && cli_parse_double(v, &d) && d >= 0.0 &&
                   d <= 400.0) {
            custom(&rc)->ns_latency_us = (int64_t)llround(d * 1000.0);
        } else if (strcmp(a, "--ns-carry") == 0 &&
                   (strcmp(v, "ns") == 0 || strcmp(v, "imu1") == 0 || strcmp(v, "blend") == 0 ||
                    strcmp(v, "mount") == 0)) {
            custom(&rc)->ns.attitude_carry = strcmp(v, "ns") == 0     ? 0
                                             : strcmp(v, "imu1") == 0 ? 1
                                             : strcmp(v, "blend") == 0 ? 2
                                                                       : 3;
        } else if (strcmp(a, "--att-lever") == 0 && cli_parse_double(v, &d) && d >= 0.0 && d <= 0.1) {
            custom(&rc)->ns.att_lever_sigma_rad = d;
        } else if (strcmp(a, "--ns-jitter-us") == 0 && cli_parse_double(v, &d) && d >= 0.0) {
            custom(&rc)->ns_jitter_us = d;
        } else if (strcmp(a, "--sched") == 0 && strcmp(v, "step") == 0) {
            rc.split = 0;
        } else if (strcmp(a, "--sched") == 0 && strcmp(v, "split") == 0) {
            rc.split = 1;
        } else if (strcmp(a, "--modal") == 0 && (strcmp(v, "on") == 0 || strcmp(v, "off") == 0)) {
            modal = strcmp(v, "on") == 0;
        } else {
            return cli_bad_opt(PROG, OPTS, a, v);
        }
    }
    if (write_config != NULL) {
        return write_scenario_config(&rc, write_config);
    }
    rc.modal = modal >= 0 ? modal : rc.preset->wing.n_modes > 0u;
    rc.stat_window_s = rc.duration_s < 50.0 ? rc.duration_s : 50.0;
    rc.faults = faults;
    rc.n_faults = n_faults;
    rc.progress = quiet ? 0 : (isatty(fileno(stderr)) ? 1 : 2);
    if (can_iface != NULL) {
        can_sim_opts_t co;
        can_sim_opts_default(&co);
        co.preset = rc.preset;
        co.seed = rc.seed;
        co.duration_s = rc.duration_s;
        co.window_ticks = 40; /* paced by the consumer's FLOW frames */
        co.faults = faults;
        co.n_faults = n_faults;
        return can_sim_stream(can_iface, &co, stdout);
    }
    if (lcm_url != NULL) {
#ifdef VPMS_WITH_LCM
        vlcm_stream_config_t sc;
        vlcm_stream_config_default(&sc);
        sc.preset = rc.preset;
        sc.seed = rc.seed;
        sc.duration_s = rc.duration_s;
        sc.hp_corner_hz = rc.hp_corner_hz;
        sc.speed = speed;
        sc.truth = truth;
        sc.progress = !quiet;
        if (n_faults > 0u) {
            fprintf(stderr, "vpms-sim: --fault is not applied to --lcm streams\n");
            return 2;
        }
        lcm_t *lcm = lcm_create(lcm_url);
        if (lcm == NULL) {
            fprintf(stderr, "vpms-sim: cannot open LCM %s\n", lcm_url);
            return 1;
        }
        vlcm_stream_result_t sr;
        const vpms_status_t lst = vlcm_stream_run(lcm, &sc, &sr);
        lcm_destroy(lcm);
        if (lst != VPMS_OK) {
            fprintf(stderr, "vpms-sim: %s\n", vpms_status_str(lst));
            return 1;
        }
        /* "key value" lines, for scripts (test/lcm, tools/lcm/bench-lcm.sh) */
        printf("sent_imu1 %llu\nsent_imu2 %llu\nsent_ds %llu\nsent_ns %llu\nsent_truth %llu\n",
               (unsigned long long)sr.sent[0], (unsigned long long)sr.sent[1],
               (unsigned long long)sr.sent[2], (unsigned long long)sr.sent[3],
               (unsigned long long)sr.sent[4]);
        printf("publish_errors %llu\nticks %lld\nwall_s %.3f\nmax_lag_ms %.3f\n",
               (unsigned long long)sr.publish_errors, (long long)sr.ticks, sr.wall_s,
               (double)sr.max_lag_us * 1e-3);
        return sr.publish_errors == 0u ? 0 : 1;
#else
        (void)speed;
        (void)truth;
        fprintf(stderr, "vpms-sim: built without LCM\n");
        return 2;
#endif
    }
    if (mkdir(out_dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "vpms-sim: cannot create %s: %s\n", out_dir, strerror(errno));
        return 1;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/errors.csv", out_dir);
    rc.errors_csv = fopen(path, "w");
    snprintf(path, sizeof path, "%s/estimates.csv", out_dir);
    rc.estimates_csv = fopen(path, "w");
    if (rc.modal) {
        snprintf(path, sizeof path, "%s/modes.csv", out_dir);
        rc.modes_csv = fopen(path, "w");
    }
    if (rc.errors_csv == NULL || rc.estimates_csv == NULL || (rc.modal && rc.modes_csv == NULL)) {
        fprintf(stderr, "vpms-sim: cannot write in %s\n", out_dir);
        return 1;
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    static sim_run_result_t res;
    const vpms_status_t st = sim_run(&rc, &res);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    fclose(rc.errors_csv);
    fclose(rc.estimates_csv);
    if (rc.modes_csv != NULL) {
        fclose(rc.modes_csv);
    }
    if (st != VPMS_OK) {
        fprintf(stderr, "vpms-sim: simulation failed: %s\n", vpms_status_str(st));
        return 1;
    }
    snprintf(path, sizeof path, "%s/summary.json", out_dir);
    FILE *js = fopen(path, "w");
    if (js == NULL || !sim_write_summary(js, &rc, &res) || fclose(js) != 0) {
        fprintf(stderr, "vpms-sim: cannot write %s\n", path);
        return 1;
    }
    print_table(&rc, &res);
    if (rc.modal) {
        print_modes(&rc, &res);
    }
    if (n_faults > 0u) {
        static const char *const sname[VPMS_N_SENSORS] = { "IMU1", "IMU2", "DS", "NS" };
        printf("\nfaults injected (run 0):\n");
        for (unsigned j = 0; j < n_faults; ++j) {
            char spec[128];
            sim_fault_format(&faults[j], spec, sizeof spec);
            printf("  %-32s %llu sample(s) hit\n", spec, (unsigned long long)res.fault_injected[j]);
        }
        printf("health at the end (run 0): accepted nonfinite range time late gate full missing\n");
        for (int k = 0; k < VPMS_N_SENSORS; ++k) {
            const vpms_sensor_health_t *h = &res.health[k];
            printf("  %-4s %9u %9u %5u %5u %4u %6u %4u %7u\n", sname[k], h->accepted,
                   h->rejected_nonfinite, h->rejected_range, h->rejected_time, h->rejected_late,
                   h->rejected_gate, h->rejected_full, h->missing);
        }
    }
    const double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    const double simulated = rc.duration_s * (double)rc.runs;
    printf("\nspeed: %.1f s simulated in %.2f s wall: %.0fx real time\n", simulated, wall,
           wall > 0.0 ? simulated / wall : 0.0);
    printf("outputs: %s/errors.csv, %s/estimates.csv, %s/summary.json\n", out_dir, out_dir,
           out_dir);
    return 0;
}
