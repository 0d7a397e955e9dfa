/*
 * vpms-bench: the library live from LCM (or from a recorded log), exactly as
 * in firmware: samples in through port/lcm, one vpms_run_tick per tick,
 * outputs and health published back on LCM.
 *
 *   vpms-bench [--lcm-url URL | --replay LOG] [--prefix P]
 *              [--scenario paper|tactical] [--seed S] [--correction closed|open]
 *              [--hp-corner HZ] [--duration T] [--timeout-ms MS] [--idle-s S]
 *              [--start-timeout-s S] [--output-every N] [--health-every N]
 *              [--check] [--dump FILE] [--stats FILE] [--quiet] [--can IFACE]
 *
 * Configuration and initial alignment are the simulator's for (scenario,
 * seed): the same figures vpms-sim uses. Ticks run in lockstep with the data
 * (lcm_port.h): tick k runs once the samples due for it have arrived, or
 * after --timeout-ms (default 100) without them (counted). --duration T runs
 * ticks 0..T*rate and stops; without it the runner stops after --idle-s
 * (default 2) without any message. --replay LOG reads LOG through LCM's file
 * provider at speed=0: deterministic, bit for bit.
 * --check runs the offline simulator (same scenario and seed) in the same
 * process and compares every tick's output field by field, bit for bit.
 * --dump FILE writes every tick's output and health as LCM-encoded messages
 * (without transport counters): equal files = equal outputs.
 * --stats FILE writes "key value" lines (counters, latency) for scripts.
 * --can IFACE takes the sensors from a SocketCAN bus instead (port/socketcan,
 * lockstep with the frames' time stamps) and publishes the outputs on LCM: the
 * HAL mixes the two ports. --check then compares the run's digest with the
 * offline run's.
 * Exit status: 0; 1 on a --check mismatch or an error; 2 on bad usage.
 */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "config/cfgfile.h"
#include "vpms/align.h"
#include "vpms/vmath.h"

#define CM3X(m) ((const double (*)[3])(m))

#include "can/can_run.h"
#include "sim/cli.h"
#include "lcm/lcm_port.h"
#include "lcm/lcm_ref.h"
#include "socketcan/can_socket.h"

#define LAT_BINS 200000 /* 1 us bins up to 200 ms */

static volatile sig_atomic_t g_stop = 0;
static vlcm_port_t g_port;
static vpms_t g_sys;
static sim_scenario_t g_sc;
static vlcm_ref_t g_ref;
static uint32_t g_lat_hist[LAT_BINS + 1];

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

static const char *const PROG = "vpms-bench";
static const char *const SYN = "[--lcm-url URL | --replay LOG | --can IFACE] [options]";
static const char *const PURPOSE =
    "The library live from LCM (or a recorded log, or CAN), as in firmware; outputs and health\n"
    "published on LCM. Exit 1 on any failure: no data, an incomplete run (--duration not\n"
    "reached), a --check mismatch.";
static const cli_opt_t OPTS[] = {
    {"--lcm-url", "URL", "LCM URL; default $LCM_DEFAULT_URL or udpm://239.255.76.67:7667?ttl=0", "live input"},
    {"--replay", "LOG", "lcm-logger file", "read a recorded log (deterministic, as fast as possible)"},
    {"--can", "IFACE", "SocketCAN interface", "sensors from CAN, outputs on LCM"},
    {"--prefix", "P", "channel prefix; default VPMS_", "LCM channel names"},
    {"--scenario", "NAME", "paper|tactical; default paper", "simulator scenario for configuration and alignment"},
    {"--seed", "S", "integer >= 0; default 1", "simulator seed for configuration and alignment"},
    {"--correction", "MODE", "closed|open; default closed", "filter correction"},
    {"--hp-corner", "HZ", "Hz, > 0; default 0.1", "dynamic-displacement high-pass corner"},
    {"--duration", "T", "s, (0, 1e6]; default: until the data stop", "ticks 0..T*rate, then stop"},
    {"--timeout-ms", "MS", "ms, 0..600000; default 100", "a tick runs without its samples after this"},
    {"--idle-s", "S", "s, > 0; default 2", "stop after this long without any message"},
    {"--start-timeout-s", "S", "s, > 0; default 30", "fail if no message arrives within this"},
    {"--output-every", "N", "ticks, 1..1000000; default 1", "publish every N-th output"},
    {"--health-every", "N", "ticks, 0..1000000; default port's", "publish health every N ticks"},
    {"--config", "FILE", "INI file (vpms-config)", "with --replay: this configuration, alignment from the log (no simulator)"},
    {"--align-s", "S", "s, 0.1..600; default 2", "--config: static interval at the start of the log used for alignment"},
    {"--csv", "FILE", "path", "every output (at --output-every) as CSV, the columns of vpms-log2csv's outputs.csv"},
    {"--out-log", "FILE", "path", "write the OUTPUT and HEALTH messages into an LCM log (for tools/plot_lcm.py)"},
    {"--check", NULL, NULL, "compare every tick with the offline simulator, bit for bit (needs --duration)"},
    {"--dump", "FILE", "path", "every tick's output and health, LCM-encoded"},
    {"--stats", "FILE", "path", "\"key value\" counters for scripts"},
    {"--quiet", NULL, NULL, "no summary table"},
    {"--modal", NULL, NULL, "attach the modal tracker (modal.h defaults, first 20 s skipped): MODES messages at each solve"},
    {NULL, NULL, NULL, NULL},
};


static double lat_quantile_ms(uint64_t n, double q)
{
    if (n == 0u) {
        return NAN;
    }
    const uint64_t rank = (uint64_t)ceil(q * (double)n);
    uint64_t c = 0;
    for (int i = 0; i <= LAT_BINS; ++i) {
        c += g_lat_hist[i];
        if (c >= rank && c > 0u) {
            return (double)i * 1e-3;
        }
    }
    return (double)LAT_BINS * 1e-3;
}

static int dump_tick(FILE *f, const vpms_output_t *out, vpms_status_t st)
{
    static vpms_output_msg_t om;
    static vpms_health_msg_t hm;
    static uint8_t buf[8192];
    vlcm_output_to_msg(out, (int64_t)out->tick, &om);
    vlcm_health_to_msg(out, NULL, (int32_t)st, (int64_t)out->tick, &hm);
    int n = vpms_output_msg_t_encode(buf, 0, (int)sizeof buf, &om);
    if (n < 0 || fwrite(buf, 1, (size_t)n, f) != (size_t)n) {
        return 0;
    }
    n = vpms_health_msg_t_encode(buf, 0, (int)sizeof buf, &hm);
    return n >= 0 && fwrite(buf, 1, (size_t)n, f) == (size_t)n;
}

/* --config: the initial alignment of both IMUs from the first align_s seconds
 * of the log (static): levelling from each IMU's mean specific force, heading
 * and position from the first NS sample, IMU2's lever arm from the mean DS
 * vector. t0 is the first IMU1 sample's time stamp. */
static int align_from_log(const char *path, const char *prefix, double align_s, vpms_config_t *cfg,
                          vpms_nav_init_t init[2])
{
    char ch[4][128];
    const char *suffix[4] = {"IMU1", "IMU2", "DS", "NS"};
    for (int k = 0; k < 4; ++k) {
        snprintf(ch[k], sizeof ch[k], "%s%s", prefix, suffix[k]);
    }
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    if (log == NULL) {
        fprintf(stderr, "%s: cannot read %s\n", PROG, path);
        return 0;
    }
    static vpms_align_acc_t acc[2];
    vpms_align_acc_init(&acc[0]);
    vpms_align_acc_init(&acc[1]);
    double ds_sum[3] = {0.0, 0.0, 0.0};
    long n_ds = 0;
    int have_ns = 0, have_t0 = 0;
    vpms_ns_sample_t ns;
    int64_t t0 = 0;
    memset(&ns, 0, sizeof ns);
    for (lcm_eventlog_event_t *ev; (ev = lcm_eventlog_read_next_event(log)) != NULL;
         lcm_eventlog_free_event(ev)) {
        const int len = (int)ev->datalen;
        int k = 0;
        while (k < 4 && strcmp(ev->channel, ch[k]) != 0) {
            ++k;
        }
        if (k == 4) {
            continue;
        }
        int64_t t_us = 0;
        if (k < 2) {
            vpms_imu_msg_t m;
            if (vpms_imu_msg_t_decode(ev->data, 0, len, &m) < 0 || m.status != 0 || !vlcm_imu_msg_finite(&m)) {
                continue;
            }
            if (!have_t0 && k == 0) {
                t0 = m.t_us;
                have_t0 = 1;
            }
            t_us = m.t_us;
            if (have_t0 && t_us <= t0 + (int64_t)(align_s * 1e6)) {
                vpms_imu_sample_t s;
                vlcm_imu_from_msg(&m, &s);
                vpms_align_acc_add(&acc[k], &s);
            }
        } else if (k == 2) {
            vpms_ds_msg_t m;
            if (vpms_ds_msg_t_decode(ev->data, 0, len, &m) < 0 || m.status != 0 || !vlcm_ds_msg_finite(&m)) {
                continue;
            }
            t_us = m.t_us;
            if (have_t0 && t_us <= t0 + (int64_t)(align_s * 1e6)) {
                for (int j = 0; j < 3; ++j) {
                    ds_sum[j] += m.r_k2_ns_m[j];
                }
                ++n_ds;
            }
        } else {
            vpms_ns_msg_t m;
            if (vpms_ns_msg_t_decode(ev->data, 0, len, &m) < 0 || m.status != 0 || !vlcm_ns_msg_finite(&m)) {
                continue;
            }
            t_us = m.t_us;
            if (!have_ns) {
                vlcm_ns_from_msg(&m, &ns);
                have_ns = 1;
            }
        }
        if (have_t0 && have_ns && t_us > t0 + (int64_t)(align_s * 1e6) + 1000000) {
            lcm_eventlog_free_event(ev);
            break; /* past the interval on every channel (1 s of slack) */
        }
    }
    lcm_eventlog_destroy(log);
    double f[2][3], sd[2][3];
    if (!have_t0 || !have_ns || n_ds == 0 || vpms_align_acc_mean(&acc[0], f[0], sd[0], NULL) != VPMS_OK ||
        vpms_align_acc_mean(&acc[1], f[1], sd[1], NULL) != VPMS_OK) {
        fprintf(stderr, "%s: %s: alignment needs IMU1, IMU2, DS and NS samples in the first %.3g s "
                        "(IMU1 %u, IMU2 %u, DS %ld, NS %d)\n",
                PROG, path, align_s, acc[0].n, acc[1].n, n_ds, have_ns);
        return 0;
    }
    double eye[3][3], lever[2][3];
    vpms_m3_identity(eye);
    for (int j = 0; j < 3; ++j) {
        lever[0][j] = cfg->r_k1_ns_m[j];
        lever[1][j] = cfg->r_k1_ns_m[j] + ds_sum[j] / (double)n_ds;
    }
    for (int i = 0; i < 2; ++i) {
        const vpms_status_t st = vpms_align_static(&ns, f[i], CM3X(eye), lever[i], &init[i]);
        if (st != VPMS_OK) {
            fprintf(stderr, "%s: alignment of IMU%d failed: %s (mean |f| %.4f m/s^2: static?)\n", PROG,
                    i + 1, vpms_status_str(st), vpms_v3_norm(f[i]));
            return 0;
        }
        fprintf(stderr, "%s: IMU%d aligned from %u samples over %.3g s: mean f (%.5f, %.5f, %.5f) m/s^2, "
                        "std (%.2g, %.2g, %.2g)\n",
                PROG, i + 1, acc[i].n, align_s, f[i][0], f[i][1], f[i][2], sd[i][0], sd[i][1], sd[i][2]);
    }
    cfg->t0_us = t0;
    return 1;
}

static void csv_header(FILE *f)
{
    fprintf(f, "t_s,tick,filter_updated,disp_x_m,disp_y_m,disp_z_m,vel_x_mps,vel_y_mps,vel_z_mps,"
               "acc_x_mps2,acc_y_mps2,acc_z_mps2,dyn_disp_x_m,dyn_disp_y_m,dyn_disp_z_m,"
               "disp_sigma_x_m,disp_sigma_y_m,disp_sigma_z_m,vel_sigma_x_mps,vel_sigma_y_mps,"
               "vel_sigma_z_mps,acc_sigma_x_mps2,acc_sigma_y_mps2,acc_sigma_z_mps2,step_status\n");
}

static void csv_row(FILE *f, const vpms_output_t *o, vpms_status_t st)
{
    const double *v[7] = {o->disp_body1_m, o->vel_body1_mps, o->acc_body1_mps2, o->dyn_disp_body1_m,
                          o->disp_sigma_m, o->vel_sigma_mps, o->acc_sigma_mps2};
    fprintf(f, "%.9g,%llu,%d", (double)o->t_us * 1e-6, (unsigned long long)o->tick, o->filter_updated ? 1 : 0);
    for (int i = 0; i < 7; ++i) {
        fprintf(f, ",%.9g,%.9g,%.9g", v[i][0], v[i][1], v[i][2]);
    }
    fprintf(f, ",%d\n", (int)st);
}

/* --can: sensors from SocketCAN, outputs through the LCM port's publisher. */
static int run_can(const char *iface, const sim_preset_t *preset, uint64_t seed, double duration,
                   int check, const vpms_hal_t *lcm_hal, int quiet)
{
    static const unsigned pdus[6] = {VPMS_CAN_PDU_IMU1,  VPMS_CAN_PDU_IMU2,     VPMS_CAN_PDU_DS,
                                     VPMS_CAN_PDU_NS_PV, VPMS_CAN_PDU_NS_ATT01, VPMS_CAN_PDU_NS_ATT2};
    static can_socket_t sock;
    static can_run_result_t res, ref;
    can_bus_t bus;
    if (duration <= 0.0) {
        fprintf(stderr, "vpms-bench: --can needs --duration\n");
        return 0;
    }
    if (can_socket_open(&sock, iface, pdus, 6, &bus) != 0) {
        fprintf(stderr, "vpms-bench: cannot open CAN %s: %s\n", iface, strerror(errno));
        return 0;
    }
    can_run_opts_t o;
    can_run_opts_default(&o);
    o.preset = preset;
    o.seed = seed;
    o.duration_s = duration;
    o.publish_outputs = 0; /* outputs go to LCM */
    vpms_status_t st = can_run_bus(&o, &bus, lcm_hal->publish, lcm_hal->ctx, &res);
    can_socket_close(&sock);
    if (st != VPMS_OK) {
        fprintf(stderr, "vpms-bench: CAN run failed: %s\n", vpms_status_str(st));
        return 0;
    }
    if (!quiet) {
        printf("vpms-bench: %llu ticks from CAN %s, digest %016llx, %u step errors\n",
               (unsigned long long)res.ticks, iface, (unsigned long long)res.digest, res.step_errors);
    }
    if (check) {
        st = can_run_offline(&o, &ref);
        if (st != VPMS_OK || ref.digest != res.digest) {
            printf("check: FAILED: digest %016llx, offline %016llx\n",
                   (unsigned long long)res.digest, (unsigned long long)ref.digest);
            return 0;
        }
        printf("check: all %llu ticks equal the offline run (digest)\n", (unsigned long long)res.ticks);
    }
    return 1;
}

int main(int argc, char **argv)
{
    const char *url = NULL, *replay = NULL, *prefix = "VPMS_", *dump_path = NULL, *stats_path = NULL;
    const char *can_iface = NULL;
    const sim_preset_t *preset = &sim_preset_paper;
    uint64_t seed = 1u;
    vpms_correction_t correction = VPMS_CLOSED_LOOP;
    double hp_corner = 0.1, duration = 0.0, idle_s = 2.0, start_timeout_s = 30.0;
    long timeout_ms = 100;
    unsigned long long output_every = 1u, health_every = 0u;
    int check = 0, quiet = 0, modal = 0;
    const char *config_path = NULL, *csv_path = NULL, *out_log_path = NULL;
    double align_s = 2.0;
    const int pre = cli_prescan(argc, argv, PROG, SYN, PURPOSE, OPTS, 0);
    if (pre >= 0) {
        return pre;
    }
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
        unsigned long long u;
        double d;
        if (strcmp(a, "--check") == 0) {
            check = 1;
            continue;
        }
        if (strcmp(a, "--quiet") == 0) {
            quiet = 1;
            continue;
        }
        if (strcmp(a, "--modal") == 0) {
            modal = 1;
            continue;
        }
        ++i; /* cli_prescan: every other option has its value */
        if (strcmp(a, "--can") == 0) {
            can_iface = v;
        } else if (strcmp(a, "--lcm-url") == 0) {
            url = v;
        } else if (strcmp(a, "--replay") == 0) {
            replay = v;
        } else if (strcmp(a, "--prefix") == 0) {
            prefix = v;
        } else if (strcmp(a, "--scenario") == 0 && sim_preset_find(v) != NULL) {
            preset = sim_preset_find(v);
        } else if (strcmp(a, "--seed") == 0 && cli_parse_u64(v, &u)) {
            seed = (uint64_t)u;
        } else if (strcmp(a, "--correction") == 0 && strcmp(v, "closed") == 0) {
            correction = VPMS_CLOSED_LOOP;
        } else if (strcmp(a, "--correction") == 0 && strcmp(v, "open") == 0) {
            correction = VPMS_OPEN_LOOP;
        } else if (strcmp(a, "--hp-corner") == 0 && cli_parse_double(v, &d) && d > 0.0) {
            hp_corner = d;
        } else if (strcmp(a, "--duration") == 0 && cli_parse_double(v, &d) && d > 0.0 && d <= 1e6) {
            duration = d;
        } else if (strcmp(a, "--timeout-ms") == 0 && cli_parse_u64(v, &u) && u <= 600000u) {
            timeout_ms = (long)u;
        } else if (strcmp(a, "--idle-s") == 0 && cli_parse_double(v, &d) && d > 0.0) {
            idle_s = d;
        } else if (strcmp(a, "--start-timeout-s") == 0 && cli_parse_double(v, &d) && d > 0.0) {
            start_timeout_s = d;
        } else if (strcmp(a, "--output-every") == 0 && cli_parse_u64(v, &u) && u >= 1u && u <= 1000000u) {
            output_every = u;
        } else if (strcmp(a, "--health-every") == 0 && cli_parse_u64(v, &u) && u <= 1000000u) {
            health_every = u;
        } else if (strcmp(a, "--config") == 0) {
            config_path = v;
        } else if (strcmp(a, "--align-s") == 0 && cli_parse_double(v, &d) && d >= 0.1 && d <= 600.0) {
            align_s = d;
        } else if (strcmp(a, "--csv") == 0) {
            csv_path = v;
        } else if (strcmp(a, "--out-log") == 0) {
            out_log_path = v;
        } else if (strcmp(a, "--dump") == 0) {
            dump_path = v;
        } else if (strcmp(a, "--stats") == 0) {
            stats_path = v;
        } else {
            return cli_bad_opt(PROG, OPTS, a, v);
        }
    }
    if (url != NULL && replay != NULL) {
        fprintf(stderr, "vpms-bench: --lcm-url and --replay exclude each other\n");
        return 2;
    }
    if (config_path != NULL && (replay == NULL || check || can_iface != NULL)) {
        fprintf(stderr, "vpms-bench: --config needs --replay (alignment from the log) and excludes --check, --can\n");
        return 2;
    }
    if (check && duration <= 0.0) {
        fprintf(stderr, "vpms-bench: --check needs --duration\n");
        return 2;
    }
    char replay_url[4200];
    if (replay != NULL) {
        FILE *rf = fopen(replay, "rb");
        if (rf == NULL) {
            fprintf(stderr, "vpms-bench: cannot read %s: %s\n", replay, strerror(errno));
            return 1;
        }
        fclose(rf);
        snprintf(replay_url, sizeof replay_url, "file://%s?speed=0", replay);
        url = replay_url;
    }

    vpms_config_t cfg;
    vpms_status_t st;
    if (config_path != NULL) {
        /* a recording as if from real hardware: no simulator anywhere */
        char err[512];
        vpms_nav_init_t init[2];
        if (cfgfile_read(config_path, &cfg, err, sizeof err) != 0) {
            fprintf(stderr, "%s: %s\n", PROG, err);
            return 1;
        }
        if (!align_from_log(replay, prefix, align_s, &cfg, init)) {
            return 1;
        }
        st = vpms_init(&g_sys, &cfg, &init[0], &init[1]);
        if (st != VPMS_OK) {
            const char *bad = NULL;
            vpms_config_validate(&cfg, &bad);
            fprintf(stderr, "%s: vpms_init: %s%s%s\n", PROG, vpms_status_str(st), bad ? ": " : "", bad ? bad : "");
            return 1;
        }
    } else {
        st = sim_scenario_setup(&g_sc, preset, seed, hp_corner, correction, &cfg, &g_sys);
        if (st != VPMS_OK) {
            fprintf(stderr, "vpms-bench: set-up failed: %s\n", vpms_status_str(st));
            return 1;
        }
    }
    if (modal) {
        static vpms_modal_t trk; /* caller-owned, outside vpms_t */
        vpms_modal_config_t mc;
        (void)vpms_modal_default_config(&mc);
        mc.rate_hz = (double)cfg.imu_rate_hz;
        mc.solve_in_push = 0u;
        mc.skip_s = 20.0;
        st = vpms_modal_init(&trk, &mc);
        if (st == VPMS_OK) {
            st = vpms_attach_modal(&g_sys, &trk);
        }
        if (st != VPMS_OK) {
            fprintf(stderr, "%s: modal tracker: %s\n", PROG, vpms_status_str(st));
            return 1;
        }
    }
    if (check) {
        st = vlcm_ref_init(&g_ref, preset, seed, duration, hp_corner, correction);
        if (st != VPMS_OK) {
            fprintf(stderr, "vpms-bench: offline reference failed: %s\n", vpms_status_str(st));
            return 1;
        }
    }
    /* UDP multicast: a 1 kHz stream needs a larger socket buffer than the
     * kernel default (bursts are lost otherwise); ask for 4 MiB unless set. */
    char udp_url[4300];
    if (url == NULL) {
        url = getenv("LCM_DEFAULT_URL");
        if (url == NULL || url[0] == '\0') {
            url = "udpm://239.255.76.67:7667?ttl=0";
        }
    }
    if (strncmp(url, "udpm://", 7) == 0 && strstr(url, "recv_buf_size=") == NULL) {
        snprintf(udp_url, sizeof udp_url, "%s%crecv_buf_size=4194304", url,
                 strchr(url, '?') != NULL ? '&' : '?');
        url = udp_url;
    }
    lcm_t *lcm = lcm_create(url);
    if (lcm == NULL) {
        fprintf(stderr, "vpms-bench: cannot open LCM %s\n", url != NULL ? url : "(default)");
        return 1;
    }
    vlcm_channels_t ch;
    vlcm_channels_default(&ch, prefix);
    if (replay != NULL && out_log_path == NULL) {
        /* a replay publishes nothing back into the log */
        ch.name[4][0] = '\0';
        ch.name[5][0] = '\0';
        ch.name[6][0] = '\0';
    }
    lcm_t *out_lcm = NULL;
    if (out_log_path != NULL) {
        char out_url[4200];
        snprintf(out_url, sizeof out_url, "file://%s?mode=w", out_log_path);
        if ((out_lcm = lcm_create(out_url)) == NULL) {
            fprintf(stderr, "vpms-bench: cannot write %s\n", out_log_path);
            return 1;
        }
    }
    FILE *csv = NULL;
    if (csv_path != NULL) {
        if ((csv = fopen(csv_path, "w")) == NULL) {
            fprintf(stderr, "vpms-bench: cannot write %s: %s\n", csv_path, strerror(errno));
            return 1;
        }
        csv_header(csv);
    }
    vpms_hal_t hal;
    st = vlcm_port_init(&g_port, lcm, &ch, &cfg, &hal);
    if (st != VPMS_OK) {
        fprintf(stderr, "vpms-bench: port: %s\n", vpms_status_str(st));
        lcm_destroy(lcm);
        return 1;
    }
    if (can_iface != NULL) {
        return run_can(can_iface, preset, seed, duration, check, &hal, quiet) ? 0 : 1;
    }
    g_port.output_every = (uint32_t)output_every;
    if (health_every != 0u) {
        g_port.health_every = (uint32_t)health_every;
    }
    FILE *dump = NULL;
    if (dump_path != NULL && (dump = fopen(dump_path, "wb")) == NULL) {
        fprintf(stderr, "vpms-bench: cannot write %s\n", dump_path);
        return 1;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);

    const int64_t last_tick = duration > 0.0 ? (int64_t)llround(duration * (double)cfg.imu_rate_hz) : INT64_MAX;
    const int tmo = replay != NULL ? -1 : (int)timeout_ms;
    /* wait for the first message (live) */
    if (replay == NULL && !quiet) {
        fprintf(stderr, "vpms-bench: waiting for data on %s (up to %.0f s, --start-timeout-s)\n", url,
                start_timeout_s);
    }
    const int64_t t_start = vlcm_monotonic_us();
    while (replay == NULL && g_port.messages == 0u && !g_stop) {
        if (lcm_handle_timeout(lcm, 100) < 0 ||
            vlcm_monotonic_us() - t_start > (int64_t)(start_timeout_s * 1e6)) {
            break;
        }
    }
    static vpms_output_t out, ref_out;
    memset(&out, 0, sizeof out);
    memset(&ref_out, 0, sizeof ref_out);
    uint64_t ticks = 0, mismatches = 0, timed_out_ticks = 0, step_errors = 0, n_lat = 0;
    int64_t first_bad_tick = -1;
    const char *first_bad_field = NULL;
    int end_of_log = 0;
    const int64_t t_run0 = vlcm_monotonic_us();
    while (!g_stop && (int64_t)ticks <= last_tick && (replay != NULL || g_port.messages > 0u)) {
        const int64_t due = vlcm_port_due_us(&g_sys, &cfg);
        st = vlcm_port_wait_tick(&g_port, due, tmo);
        if (st == VPMS_E_EMPTY) {
            end_of_log = 1;
            break;
        }
        if (st == VPMS_E_TIME) {
            if (vlcm_monotonic_us() - g_port.last_rx_mono_us > (int64_t)(idle_s * 1e6)) {
                break; /* the stream has ended */
            }
            ++timed_out_ticks;
        }
        vlcm_port_tick_begin(&g_port);
        /* --out-log: the port's publisher (the HAL's output callback and the
         * health message) writes into the output log for this tick; samples
         * were taken from the input before (vlcm_port_wait_tick) */
        lcm_t *in_lcm = g_port.lcm;
        if (out_lcm != NULL) {
            g_port.lcm = out_lcm;
        }
        const vpms_status_t step = vpms_run_tick(&g_sys, &hal, &out);
        if (step != VPMS_OK) {
            ++step_errors;
        }
        vlcm_port_publish_health(&g_port, &out, step);
        g_port.lcm = in_lcm;
        if (csv != NULL && out.tick % output_every == 0u) {
            csv_row(csv, &out, step);
        }
        if (replay == NULL) {
            for (uint32_t i = 0; i < g_port.n_tick_arrivals; ++i) {
                int64_t lat = g_port.last_publish_utime - g_port.tick_arrival_us[i];
                lat = lat < 0 ? 0 : (lat > LAT_BINS ? LAT_BINS : lat);
                ++g_lat_hist[lat];
                ++n_lat;
            }
        }
        if (dump != NULL && !dump_tick(dump, &out, step)) {
            fprintf(stderr, "vpms-bench: write error on %s\n", dump_path);
            return 1;
        }
        if (check) {
            const vpms_status_t rs = vlcm_ref_step(&g_ref, &ref_out);
            const char *diff = (rs == VPMS_E_EMPTY) ? "tick beyond the reference"
                                                    : vlcm_output_diff(&out, &ref_out);
            if (diff != NULL) {
                if (mismatches == 0u) {
                    first_bad_tick = (int64_t)ticks;
                    first_bad_field = diff;
                }
                ++mismatches;
            }
        }
        ++ticks;
    }
    const double run_s = (double)(vlcm_monotonic_us() - t_run0) * 1e-6;
    if (csv != NULL && fclose(csv) != 0) {
        fprintf(stderr, "vpms-bench: write error on %s\n", csv_path);
        return 1;
    }
    if (out_lcm != NULL) {
        lcm_destroy(out_lcm);
    }
    if (dump != NULL && fclose(dump) != 0) {
        fprintf(stderr, "vpms-bench: write error on %s\n", dump_path);
        return 1;
    }
    int ok = 1;
    const int complete = duration <= 0.0 || (int64_t)ticks == last_tick + 1;
    uint64_t n_delivered = 0;
    for (int k = 0; k < VLCM_N_SENSORS; ++k) {
        n_delivered += g_port.cnt[k].delivered;
    }
    if (mismatches != 0u || !complete) {
        ok = 0;
    }
    if (g_port.messages == 0u || n_delivered == 0u || ticks == 0u) {
        fprintf(stderr, "vpms-bench: FAILED: no sensor data %s\n",
                replay != NULL ? "in the log (not an LCM log, or other channel names: --prefix)"
                               : "arrived (is a producer running? --start-timeout-s)");
        ok = 0;
    } else if (!complete) {
        fprintf(stderr, "vpms-bench: FAILED: INCOMPLETE: %llu of %lld ticks ran\n",
                (unsigned long long)ticks, (long long)(last_tick + 1));
    }
    const char *names[4] = {"imu1", "imu2", "ds", "ns"};
    if (!quiet) {
        printf("vpms-bench: %llu ticks in %.2f s wall%s%s\n", (unsigned long long)ticks, run_s,
               end_of_log ? " (end of log)" : "", complete ? "" : " (INCOMPLETE)");
        printf("%-5s %9s %9s %7s %7s %7s %7s %7s %7s %7s | %9s %7s %7s %7s\n", "chan", "received",
               "delivered", "decode", "nan", "status", "gaps", "dupseq", "ovfl", "tmo", "accepted",
               "late", "time", "missing");
        for (int k = 0; k < VLCM_N_SENSORS; ++k) {
            const vlcm_counters_t *c = &g_port.cnt[k];
            const vpms_sensor_health_t *h = &out.health[k];
            printf("%-5s %9llu %9llu %7llu %7llu %7llu %7llu %7llu %7llu %7llu | %9u %7u %7u %7u\n",
                   names[k], (unsigned long long)c->received, (unsigned long long)c->delivered,
                   (unsigned long long)c->decode_errors, (unsigned long long)c->nonfinite,
                   (unsigned long long)c->status_bad, (unsigned long long)c->seq_gaps,
                   (unsigned long long)c->seq_rejected, (unsigned long long)c->overflow,
                   (unsigned long long)c->timeouts, h->accepted, h->rejected_late,
                   h->rejected_time, h->missing);
        }
        if (n_lat > 0u) {
            printf("latency sample arrival -> output published: median %.3f ms, p99 %.3f ms "
                   "(%llu samples)\n",
                   lat_quantile_ms(n_lat, 0.5), lat_quantile_ms(n_lat, 0.99),
                   (unsigned long long)n_lat);
        }
        if (check) {
            if (mismatches == 0u && complete) {
                printf("check: all %llu ticks equal the offline run bit for bit\n",
                       (unsigned long long)ticks);
            } else if (mismatches == 0u) {
                printf("check: FAILED: only %llu of %lld ticks ran\n", (unsigned long long)ticks,
                       (long long)(last_tick + 1));
            } else {
                printf("check: FAILED: %llu of %llu ticks differ; first tick %lld, field %s\n",
                       (unsigned long long)mismatches, (unsigned long long)ticks,
                       (long long)first_bad_tick, first_bad_field);
            }
        }
    }
    if (stats_path != NULL) {
        FILE *f = fopen(stats_path, "w");
        if (f == NULL) {
            fprintf(stderr, "vpms-bench: cannot write %s\n", stats_path);
            return 1;
        }
        fprintf(f, "ticks %llu\ncomplete %d\nrun_s %.6f\nmismatches %llu\n", (unsigned long long)ticks,
                complete, run_s, (unsigned long long)mismatches);
        fprintf(f, "timed_out_ticks %llu\nstep_errors %llu\n", (unsigned long long)timed_out_ticks,
                (unsigned long long)step_errors);
        for (int k = 0; k < VLCM_N_SENSORS; ++k) {
            const vlcm_counters_t *c = &g_port.cnt[k];
            fprintf(f, "%s_received %llu\n%s_delivered %llu\n%s_gaps %llu\n%s_decode_errors %llu\n",
                    names[k], (unsigned long long)c->received, names[k],
                    (unsigned long long)c->delivered, names[k], (unsigned long long)c->seq_gaps,
                    names[k], (unsigned long long)c->decode_errors);
            fprintf(f, "%s_nonfinite %llu\n%s_timeouts %llu\n%s_overflow %llu\n%s_missing %u\n",
                    names[k], (unsigned long long)c->nonfinite, names[k],
                    (unsigned long long)c->timeouts, names[k], (unsigned long long)c->overflow,
                    names[k], out.health[k].missing);
        }
        fprintf(f, "latency_n %llu\nlatency_p50_ms %.6f\nlatency_p99_ms %.6f\n",
                (unsigned long long)n_lat, lat_quantile_ms(n_lat, 0.5), lat_quantile_ms(n_lat, 0.99));
        fclose(f);
    }
    vlcm_port_close(&g_port);
    lcm_destroy(lcm);
    return ok ? 0 : 1;
}
