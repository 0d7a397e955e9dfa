/* Fault injection between the sensor models and the pushes (fault.h). */
#include "sim/fault.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim/cli.h"

typedef struct {
    const char *name;
    int lasting;
    int has_arg;
    double def_arg, def_arg2;
    const char *doc;
} kind_info_t;

/* Order = sim_fault_kind_t. */
static const kind_info_t k_info[SIM_FAULT_N_KINDS] = {
    { "imu2_gap", 0, 0, 0.0, 0.0, "IMU2 samples not delivered (the HAL has none)" },
    { "imu1_gap", 0, 0, 0.0, 0.0, "IMU1 samples not delivered" },
    { "imu2_nan", 0, 0, 0.0, 0.0, "IMU2 samples delivered with every value NaN (stamps good)" },
    { "imu1_nan", 0, 0, 0.0, 0.0, "IMU1 samples delivered with every value NaN" },
    { "imu2_stuck", 0, 0, 0.0, 0.0,
      "IMU2 repeats the last sample before T0 (bit-identical values, fresh stamps)" },
    { "imu1_stuck", 0, 0, 0.0, 0.0, "IMU1 repeats the last sample before T0" },
    { "ns_step", 1, 1, 100.0, 0.0,
      "NS position jumps by ARG m (default 100) along ECEF (1,1,1)/sqrt(3) and stays; lasting" },
    { "clock_step", 1, 1, 1.0, 0.0,
      "every sensor's time stamp moves by ARG s (default +1; may be < 0) and stays; lasting" },
    { "future_stamp", 0, 1, 1.0, 0.0,
      "IMU2 samples stamped ARG s (default 1) in the future; DUR 0 = one sample" },
    { "all_nan", 0, 0, 0.0, 0.0, "every sensor (IMU1, IMU2, DS, NS) delivers NaN values" },
    { "ds_outlier", 0, 1, 0.05, 50.0,
      "ARG = FRACTION/SIZE (default 0.05/50): that fraction of DS samples, drawn at random, "
      "get +-SIZE x the DS white sigma on each axis (random signs)" },
    { "ds_dropout", 0, 0, 0.0, 0.0, "DS samples not delivered" },
    { "ns_spike", 0, 1, 100.0, 0.0,
      "NS position off by ARG m (default 100) along ECEF (1,1,1)/sqrt(3); DUR 0 = one sample" },
    { "ns_dropout", 0, 0, 0.0, 0.0, "NS samples not delivered" },
};

enum { S_IMU1 = 0, S_IMU2 = 1, S_DS = 2, S_NS = 3 };

const char *sim_fault_name(sim_fault_kind_t k)
{
    return ((unsigned)k < SIM_FAULT_N_KINDS) ? k_info[k].name : "?";
}

int sim_fault_lasting(sim_fault_kind_t k)
{
    return ((unsigned)k < SIM_FAULT_N_KINDS) ? k_info[k].lasting : 0;
}

int sim_fault_is_imu(sim_fault_kind_t k)
{
    return k == SIM_FAULT_IMU1_GAP || k == SIM_FAULT_IMU2_GAP || k == SIM_FAULT_IMU1_NAN ||
           k == SIM_FAULT_IMU2_NAN || k == SIM_FAULT_IMU1_STUCK || k == SIM_FAULT_IMU2_STUCK;
}

double sim_fault_anchor_s(const sim_fault_t *f)
{
    return sim_fault_lasting(f->kind) ? f->t0_s : f->t0_s + f->dur_s;
}

static void set_err(char *err, size_t len, const char *spec, const char *why)
{
    if (err != NULL && len > 0u) {
        snprintf(err, len, "bad fault '%s': %s", spec, why);
    }
}

int sim_fault_parse(const char *spec, sim_fault_t *f, char *err, size_t errlen)
{
    char buf[128];
    if (spec == NULL || f == NULL) {
        return 0;
    }
    if (strlen(spec) >= sizeof buf) {
        set_err(err, errlen, spec, "too long");
        return 0;
    }
    strcpy(buf, spec);
    char *field[5] = { NULL, NULL, NULL, NULL, NULL };
    int nf = 0;
    for (char *p = buf; nf < 5;) {
        field[nf++] = p;
        char *c = strchr(p, ':');
        if (c == NULL) {
            break;
        }
        *c = '\0';
        p = c + 1;
    }
    if (nf < 3 || nf > 4) {
        set_err(err, errlen, spec, "want KIND:T0:DUR[:ARG]");
        return 0;
    }
    int kind = -1;
    for (int k = 0; k < SIM_FAULT_N_KINDS; ++k) {
        if (strcmp(field[0], k_info[k].name) == 0) {
            kind = k;
        }
    }
    if (kind < 0) {
        set_err(err, errlen, spec, "unknown kind (vpms-sim --help lists them)");
        return 0;
    }
    sim_fault_t g;
    memset(&g, 0, sizeof g);
    g.kind = (sim_fault_kind_t)kind;
    if (!cli_parse_double(field[1], &g.t0_s) || !(g.t0_s >= 0.0 && g.t0_s <= 1e6) ||
        !cli_parse_double(field[2], &g.dur_s) || !(g.dur_s >= 0.0 && g.dur_s <= 1e6)) {
        set_err(err, errlen, spec, "T0 and DUR are seconds >= 0");
        return 0;
    }
    g.arg = k_info[kind].def_arg;
    g.arg2 = k_info[kind].def_arg2;
    if (nf == 4) {
        if (!k_info[kind].has_arg) {
            set_err(err, errlen, spec, "this kind takes no ARG");
            return 0;
        }
        if (g.kind == SIM_FAULT_DS_OUTLIER) {
            char *slash = strchr(field[3], '/');
            if (slash == NULL) {
                set_err(err, errlen, spec, "ds_outlier ARG is FRACTION/SIZE");
                return 0;
            }
            *slash = '\0';
            if (!cli_parse_double(field[3], &g.arg) || !(g.arg >= 0.0 && g.arg <= 1.0) ||
                !cli_parse_double(slash + 1, &g.arg2) || !(g.arg2 >= 0.0)) {
                set_err(err, errlen, spec, "FRACTION in [0,1], SIZE >= 0");
                return 0;
            }
        } else if (!cli_parse_double(field[3], &g.arg) || !(fabs(g.arg) <= 1e7)) {
            set_err(err, errlen, spec, "ARG is a number");
            return 0;
        }
    }
    if (g.kind == SIM_FAULT_CLOCK_STEP && !(g.t0_s + g.arg >= 0.0)) {
        set_err(err, errlen, spec, "clock_step would stamp before t = 0");
        return 0;
    }
    *f = g;
    return 1;
}

void sim_fault_format(const sim_fault_t *f, char *buf, size_t len)
{
    if (f->kind == SIM_FAULT_DS_OUTLIER) {
        snprintf(buf, len, "%s:%g:%g:%g/%g", sim_fault_name(f->kind), f->t0_s, f->dur_s, f->arg,
                 f->arg2);
    } else if (k_info[f->kind].has_arg) {
        snprintf(buf, len, "%s:%g:%g:%g", sim_fault_name(f->kind), f->t0_s, f->dur_s, f->arg);
    } else {
        snprintf(buf, len, "%s:%g:%g", sim_fault_name(f->kind), f->t0_s, f->dur_s);
    }
}

void sim_fault_help(FILE *out)
{
    fprintf(out,
            "faults (--fault KIND:T0:DUR[:ARG], repeatable; seconds of simulated time):\n"
            "  a fault hits the samples whose true time is in [T0, T0+DUR); DUR 0 = the first\n"
            "  sample at or after T0 only; lasting kinds hit every sample from T0 on (DUR\n"
            "  ignored, write 0). Samples are delivered when due whatever stamp they carry;\n"
            "  the truth is unaffected (the fault is in the data).\n");
    for (int k = 0; k < SIM_FAULT_N_KINDS; ++k) {
        fprintf(out, "  %-13s %s\n", k_info[k].name, k_info[k].doc);
    }
}

/* ---- the wrapper ----------------------------------------------------------- */

static int64_t us_of(double s)
{
    return (int64_t)llround(s * 1e6);
}

/* Is fault j active for a sample of sensor `sensor` with true time t_us?
 * Marks a DUR = 0 fault as used for that sensor. */
static int active(sim_fault_hal_t *fh, unsigned j, int sensor, int64_t t_us)
{
    const sim_fault_t *f = &fh->f[j];
    const int64_t t0 = us_of(f->t0_s);
    if (t_us < t0) {
        return 0;
    }
    if (sim_fault_lasting(f->kind)) {
        return 1;
    }
    if (f->dur_s == 0.0) {
        const unsigned bit = 1u << sensor;
        if (fh->done_once[j] & bit) {
            return 0;
        }
        fh->done_once[j] |= bit;
        return 1;
    }
    return t_us < t0 + us_of(f->dur_s);
}

static int64_t now_cb(void *ctx)
{
    sim_fault_hal_t *fh = ctx;
    return fh->inner.now_us != NULL ? fh->inner.now_us(fh->inner.ctx) : 0;
}

static void publish_cb(void *ctx, const vpms_output_t *out)
{
    sim_fault_hal_t *fh = ctx;
    if (fh->inner.publish != NULL) {
        fh->inner.publish(fh->inner.ctx, out);
    }
}

static void nan_v3(double v[3])
{
    v[0] = v[1] = v[2] = NAN;
}

static const double k_dir[3] = { 0.57735026918962576, 0.57735026918962576, 0.57735026918962576 };

/* Bounded re-reads: a dropped sample makes the wrapper read the next one. */
#define FAULT_READ_GUARD 4096

/* With a clock step, a sensor delivers a sample when it is due in TRUE time,
 * whatever the library's tick grid asks for: once the library has moved its
 * grid to the stepped clock, its poll's limit is in the sensors' clock (ahead
 * of or behind true time), and the simulator's port, which compares true
 * times, would hand out future samples or hold back due ones. */
static int64_t real_due(const sim_fault_hal_t *fh, int64_t up_to_us)
{
    int clock = 0;
    for (unsigned j = 0; j < fh->n; ++j) {
        clock |= fh->f[j].kind == SIM_FAULT_CLOCK_STEP;
    }
    if (!clock || fh->inner.now_us == NULL || fh->preset == NULL || fh->preset->imu_rate_hz == 0u) {
        return up_to_us;
    }
    const int64_t per = 1000000 / (int64_t)fh->preset->imu_rate_hz;
    return fh->inner.now_us(fh->inner.ctx) + (per - per / 2) - 1;
}

static vpms_status_t read_imu_cb(void *ctx, int which, int64_t up_to_us, vpms_imu_sample_t *s)
{
    sim_fault_hal_t *fh = ctx;
    up_to_us = real_due(fh, up_to_us);
    if (fh->inner.read_imu == NULL) {
        return VPMS_E_EMPTY;
    }
    const int sensor = (which == VPMS_IMU1) ? S_IMU1 : S_IMU2;
    const sim_fault_kind_t gap = which == VPMS_IMU1 ? SIM_FAULT_IMU1_GAP : SIM_FAULT_IMU2_GAP;
    const sim_fault_kind_t nan = which == VPMS_IMU1 ? SIM_FAULT_IMU1_NAN : SIM_FAULT_IMU2_NAN;
    const sim_fault_kind_t stuck = which == VPMS_IMU1 ? SIM_FAULT_IMU1_STUCK : SIM_FAULT_IMU2_STUCK;
    for (int guard = 0; guard < FAULT_READ_GUARD; ++guard) {
        const vpms_status_t st = fh->inner.read_imu(fh->inner.ctx, which, up_to_us, s);
        if (st != VPMS_OK || (which != VPMS_IMU1 && which != VPMS_IMU2)) {
            return st;
        }
        const vpms_imu_sample_t raw = *s;
        const int64_t t = raw.t_us;
        int drop = 0;
        for (unsigned j = 0; j < fh->n; ++j) {
            const sim_fault_kind_t k = fh->f[j].kind;
            if (k != gap && k != nan && k != stuck && k != SIM_FAULT_ALL_NAN &&
                k != SIM_FAULT_CLOCK_STEP && !(k == SIM_FAULT_FUTURE_STAMP && which == VPMS_IMU2)) {
                continue;
            }
            if (!active(fh, j, sensor, t)) {
                continue;
            }
            ++fh->injected[j];
            if (k == gap) {
                drop = 1;
            } else if (k == nan || k == SIM_FAULT_ALL_NAN) {
                nan_v3(s->w_body_rad_s);
                nan_v3(s->f_body_mps2);
            } else if (k == stuck) {
                if (!fh->stuck_have[j]) {
                    fh->stuck[j] = fh->have_last[which] ? fh->last_imu[which] : raw;
                    fh->stuck_have[j] = 1;
                }
                memcpy(s->w_body_rad_s, fh->stuck[j].w_body_rad_s, sizeof s->w_body_rad_s);
                memcpy(s->f_body_mps2, fh->stuck[j].f_body_mps2, sizeof s->f_body_mps2);
            } else {
                s->t_us += us_of(fh->f[j].arg); /* clock_step, future_stamp */
            }
        }
        fh->last_imu[which] = raw;
        fh->have_last[which] = 1;
        if (!drop) {
            return VPMS_OK;
        }
    }
    return VPMS_E_EMPTY;
}

static vpms_status_t read_ds_cb(void *ctx, int64_t up_to_us, vpms_ds_sample_t *s)
{
    sim_fault_hal_t *fh = ctx;
    up_to_us = real_due(fh, up_to_us);
    if (fh->inner.read_ds == NULL) {
        return VPMS_E_EMPTY;
    }
    for (int guard = 0; guard < FAULT_READ_GUARD; ++guard) {
        const vpms_status_t st = fh->inner.read_ds(fh->inner.ctx, up_to_us, s);
        if (st != VPMS_OK) {
            return st;
        }
        const int64_t t = s->t_us;
        int drop = 0;
        for (unsigned j = 0; j < fh->n; ++j) {
            const sim_fault_t *f = &fh->f[j];
            if (f->kind != SIM_FAULT_DS_DROPOUT && f->kind != SIM_FAULT_DS_OUTLIER &&
                f->kind != SIM_FAULT_ALL_NAN && f->kind != SIM_FAULT_CLOCK_STEP) {
                continue;
            }
            if (!active(fh, j, S_DS, t)) {
                continue;
            }
            if (f->kind == SIM_FAULT_DS_DROPOUT) {
                drop = 1;
                ++fh->injected[j];
            } else if (f->kind == SIM_FAULT_ALL_NAN) {
                nan_v3(s->r_k2_ns_m);
                ++fh->injected[j];
            } else if (f->kind == SIM_FAULT_CLOCK_STEP) {
                s->t_us += us_of(f->arg);
                ++fh->injected[j];
            } else if (rng_uniform(&fh->rng) < f->arg) {
                const double size = f->arg2 * fh->preset->ds.white_sigma_m;
                for (int i = 0; i < 3; ++i) {
                    s->r_k2_ns_m[i] += (rng_u64(&fh->rng) & 1u) ? size : -size;
                }
                ++fh->injected[j];
            }
        }
        if (!drop) {
            return VPMS_OK;
        }
    }
    return VPMS_E_EMPTY;
}

static vpms_status_t read_ns_cb(void *ctx, int64_t up_to_us, vpms_ns_sample_t *s)
{
    sim_fault_hal_t *fh = ctx;
    up_to_us = real_due(fh, up_to_us);
    if (fh->inner.read_ns == NULL) {
        return VPMS_E_EMPTY;
    }
    for (int guard = 0; guard < FAULT_READ_GUARD; ++guard) {
        const vpms_status_t st = fh->inner.read_ns(fh->inner.ctx, up_to_us, s);
        if (st != VPMS_OK) {
            return st;
        }
        const int64_t t = s->t_us;
        int drop = 0;
        for (unsigned j = 0; j < fh->n; ++j) {
            const sim_fault_t *f = &fh->f[j];
            if (f->kind != SIM_FAULT_NS_DROPOUT && f->kind != SIM_FAULT_NS_STEP &&
                f->kind != SIM_FAULT_NS_SPIKE && f->kind != SIM_FAULT_ALL_NAN &&
                f->kind != SIM_FAULT_CLOCK_STEP) {
                continue;
            }
            if (!active(fh, j, S_NS, t)) {
                continue;
            }
            ++fh->injected[j];
            if (f->kind == SIM_FAULT_NS_DROPOUT) {
                drop = 1;
            } else if (f->kind == SIM_FAULT_ALL_NAN) {
                nan_v3(s->r_ecef_m);
                nan_v3(s->u_ecef_mps);
                for (int i = 0; i < 3; ++i) {
                    nan_v3(s->a_ns_to_ecef[i]);
                }
            } else if (f->kind == SIM_FAULT_CLOCK_STEP) {
                s->t_us += us_of(f->arg);
            } else {
                for (int i = 0; i < 3; ++i) {
                    s->r_ecef_m[i] += f->arg * k_dir[i]; /* ns_step, ns_spike */
                }
            }
        }
        if (!drop) {
            return VPMS_OK;
        }
    }
    return VPMS_E_EMPTY;
}

vpms_status_t sim_fault_hal_init(sim_fault_hal_t *fh, const vpms_hal_t *inner,
                                 const sim_preset_t *preset, const sim_fault_t *faults,
                                 unsigned n, uint64_t seed, vpms_hal_t *hal)
{
    if (fh == NULL || inner == NULL || preset == NULL || hal == NULL || (n > 0u && faults == NULL)) {
        return VPMS_E_NULL;
    }
    if (n > SIM_MAX_FAULTS) {
        return VPMS_E_CONFIG;
    }
    memset(fh, 0, sizeof *fh);
    fh->inner = *inner;
    fh->preset = preset;
    fh->n = n;
    for (unsigned j = 0; j < n; ++j) {
        fh->f[j] = faults[j];
    }
    rng_seed(&fh->rng, seed ^ 0x6661756c74ULL); /* "fault": its own stream */
    hal->ctx = fh;
    hal->now_us = now_cb;
    hal->read_imu = inner->read_imu != NULL ? read_imu_cb : NULL;
    hal->read_ds = inner->read_ds != NULL ? read_ds_cb : NULL;
    hal->read_ns = inner->read_ns != NULL ? read_ns_cb : NULL;
    hal->publish = publish_cb;
    return VPMS_OK;
}
