/*
 * QEMU TCG plugin: guest instructions per 1 kHz tick of the example firmware.
 *
 *   qemu-system-arm ... -plugin insn_plugin.so,begin=0xADDR,end=0xADDR,epoch=0xADDR,
 *                               calib_begin=0xADDR,calib_end=0xADDR,
 *                               task_begin=0xADDR,task_end=0xADDR,
 *                               isr_begin=0xADDR,isr_end=0xADDR,out=FILE
 *
 * begin/end/epoch are the addresses of fw_mark_tick_begin, fw_mark_tick_end
 * and fw_mark_epoch (nm of the ELF); calib_begin/calib_end (optional) those of
 * fw_mark_calib_begin/end, around a block of exactly 1000 NOPs: the count
 * seen there ("calib") checks the counter itself. task_begin/task_end
 * (optional, split scheduling): fw_mark_task_begin/end around each call of the
 * filter task; its instructions are counted less the interrupts that preempt
 * it: the bodies between isr_begin/isr_end (fw_mark_isr_begin/end, the whole
 * tick interrupt with its digest), or without those markers the tick
 * intervals alone. profile=FILE (optional)
 * also writes "VADDR N_INSNS EXECUTIONS IN_TICKS IN_EPOCH_TICKS" per
 * translated block (executions in all, inside ticks, inside the ticks that
 * ran an epoch), for the flat profile of tools/target/profile.py; ticks=FILE (optional)
 * "INSNS VDIV VSQRT EPOCH" per interval, in order. Every translated block adds its
 * instruction count to a counter when it starts executing (an inline add, so
 * the run stays fast); the begin and end markers snapshot it, and each
 * interval is one tick (vpms_run_tick: sample intake, mechanisation and, every
 * filter_divisor ticks, the filter epoch). The epoch marker flags the tick
 * just measured as one that ran a Kalman update. VDIV.F64 and VSQRT.F64
 * (T32 encodings, fpv5-d16) are counted per executed instruction.
 * Precision: a tick includes the end marker's one-instruction block (bx lr).
 *
 * At exit, FILE gets "KEY VALUE" lines: ticks, epochs, instr_total,
 * tick_mean, tick_max, tick_max_index, epoch_tick_mean, epoch_tick_max,
 * plain_tick_mean, plain_tick_max, vdiv_epoch_mean, vdiv_plain_mean,
 * vsqrt_epoch_mean, vsqrt_plain_mean, calib (-1 without calibration markers),
 * task_calls, task_busy_calls (calls of >= 1000 instructions), task_instr_total,
 * task_call_max.
 *
 * Debian's QEMU 7.2 ships no qemu-plugin.h, so the subset of the plugin API
 * (version 1) used here is declared below, as QEMU 7.2 defines it.
 */
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- QEMU plugin API v1 subset (include/qemu/qemu-plugin.h of QEMU 7.2) ---- */
#define QEMU_PLUGIN_EXPORT __attribute__((visibility("default")))
typedef uint64_t qemu_plugin_id_t;
typedef struct qemu_info_t {
    const char *target_name;
    struct {
        int min;
        int cur;
    } version;
    bool system_emulation;
    union {
        struct {
            int smp_vcpus;
            int max_vcpus;
        } system;
    };
} qemu_info_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb *tb, enum qemu_plugin_op op,
                                              void *ptr, uint64_t imm);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn *insn,
                                            qemu_plugin_vcpu_udata_cb_t cb,
                                            enum qemu_plugin_cb_flags flags, void *userdata);
void qemu_plugin_register_vcpu_insn_exec_inline(struct qemu_plugin_insn *insn,
                                                enum qemu_plugin_op op, void *ptr, uint64_t imm);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *tb, size_t idx);
const void *qemu_plugin_insn_data(const struct qemu_plugin_insn *insn);
size_t qemu_plugin_insn_size(const struct qemu_plugin_insn *insn);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn *insn);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
void qemu_plugin_outs(const char *string);
QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc,
                                           char **argv);
/* ---- end of the API subset ---- */

QEMU_PLUGIN_EXPORT int qemu_plugin_version = 1;

static uint64_t g_insns, g_vdiv, g_vsqrt;       /* running counters (inline adds) */
static uint64_t g_begin_insns, g_begin_vdiv, g_begin_vsqrt;
static uint64_t g_addr_begin = UINT64_MAX, g_addr_end = UINT64_MAX, g_addr_epoch = UINT64_MAX;
static char g_out[4096] = "";
static char g_ticks_out[4096] = "";
static int g_in_tick;
static uint64_t g_addr_cbegin = UINT64_MAX, g_addr_cend = UINT64_MAX, g_calib_start;
/* Filter task (split scheduling): its calls, less the ticks that preempt them. */
static uint64_t g_addr_tbegin = UINT64_MAX, g_addr_tend = UINT64_MAX;
static uint64_t g_addr_ibegin = UINT64_MAX, g_addr_iend = UINT64_MAX, g_isr_start;
static uint64_t g_task_start, g_task_ticks, g_task_total, g_task_max, g_task_calls, g_task_busy;
static int g_in_task;
static int64_t g_calib = -1;

typedef struct {
    uint64_t insns;
    uint32_t vdiv, vsqrt;
    int epoch;
} tick_t;
static tick_t *g_ticks;

/* Optional flat profile (profile=FILE): an execution counter per translated
 * block, in chunks that never move (the inline adds hold their addresses). */
typedef struct {
    uint64_t vaddr, n_insns, execs;   /* execs: every execution (inline add) */
    uint64_t snap, last, in_ticks, in_epochs; /* executions inside ticks / epoch ticks */
} tb_rec_t;
#define TB_CHUNK 4096
static tb_rec_t *g_tb_chunks[4096];
static size_t g_tb_n;
static char g_profile[4096] = "";

static tb_rec_t *tb_rec_new(void)
{
    const size_t c = g_tb_n / TB_CHUNK;
    if (c >= sizeof g_tb_chunks / sizeof g_tb_chunks[0]) {
        return NULL;
    }
    if (g_tb_chunks[c] == NULL) {
        g_tb_chunks[c] = calloc(TB_CHUNK, sizeof(tb_rec_t));
        if (g_tb_chunks[c] == NULL) {
            return NULL;
        }
    }
    return &g_tb_chunks[c][g_tb_n++ % TB_CHUNK];
}

#define FOR_EACH_TB(r) \
    for (size_t i_ = 0; i_ < g_tb_n; ++i_) \
        for (tb_rec_t *r = &g_tb_chunks[i_ / TB_CHUNK][i_ % TB_CHUNK]; r != NULL; r = NULL)

/* Profile bookkeeping at the markers: executions between begin and end are
 * the tick's; the epoch marker moves the last tick's into the epoch column. */
static void prof_begin(void)
{
    FOR_EACH_TB(r) { r->snap = r->execs; }
}

static void prof_end(void)
{
    FOR_EACH_TB(r)
    {
        r->last = r->execs - r->snap;
        r->in_ticks += r->last;
    }
}

static void prof_epoch(void)
{
    FOR_EACH_TB(r) { r->in_epochs += r->last; }
}
static size_t g_n, g_cap;

static void on_begin(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    (void)ud;
    g_begin_insns = g_insns;
    g_begin_vdiv = g_vdiv;
    g_begin_vsqrt = g_vsqrt;
    g_in_tick = 1;
    if (g_profile[0]) {
        prof_begin();
    }
}

static void on_end(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    (void)ud;
    if (!g_in_tick) {
        return;
    }
    g_in_tick = 0;
    if (g_profile[0]) {
        prof_end();
    }
    if (g_n == g_cap) {
        size_t cap = g_cap ? 2 * g_cap : 4096;
        tick_t *t = realloc(g_ticks, cap * sizeof *t);
        if (t == NULL) {
            return;
        }
        g_ticks = t;
        g_cap = cap;
    }
    tick_t *t = &g_ticks[g_n++];
    t->insns = g_insns - g_begin_insns;
    if (g_in_task && g_addr_ibegin == UINT64_MAX) {
        g_task_ticks += t->insns;     /* no interrupt markers: subtract the ticks */
    }
    t->vdiv = (uint32_t)(g_vdiv - g_begin_vdiv);
    t->vsqrt = (uint32_t)(g_vsqrt - g_begin_vsqrt);
    t->epoch = 0;
}

static void on_task_begin(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    (void)ud;
    g_task_start = g_insns;
    g_task_ticks = 0;
    g_in_task = 1;
}

static void on_isr_begin(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    (void)ud;
    g_isr_start = g_insns;
}

static void on_isr_end(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    (void)ud;
    if (g_in_task) {
        g_task_ticks += g_insns - g_isr_start;   /* the whole interrupt body */
    }
}

/* A call doing less than this is an idle poll (vpms_epoch with nothing pending). */
#define TASK_BUSY_INSNS 1000u

static void on_task_end(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    (void)ud;
    if (!g_in_task) {
        return;
    }
    g_in_task = 0;
    const uint64_t work = g_insns - g_task_start - g_task_ticks;
    g_task_total += work;
    g_task_max = work > g_task_max ? work : g_task_max;
    ++g_task_calls;
    g_task_busy += (work >= TASK_BUSY_INSNS);
}

static void on_calib_begin(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    (void)ud;
    g_calib_start = g_insns;
}

static void on_calib_end(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    (void)ud;
    g_calib = (int64_t)(g_insns - g_calib_start);
}

static void on_epoch(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    (void)ud;
    if (g_n > 0 && !g_ticks[g_n - 1].epoch) {
        g_ticks[g_n - 1].epoch = 1;
        if (g_profile[0]) {
            prof_epoch();
        }
    }
}

/* T32 VDIV.F64 / VSQRT.F64: first halfword, then second, little-endian. */
static int is_vdiv_f64(uint32_t hw1, uint32_t hw2)
{
    return (hw1 & 0xFFB0u) == 0xEE80u && (hw2 & 0x0F50u) == 0x0B00u;
}

static int is_vsqrt_f64(uint32_t hw1, uint32_t hw2)
{
    return (hw1 & 0xFFBFu) == 0xEEB1u && (hw2 & 0x0FD0u) == 0x0BC0u;
}

static void on_trans(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    (void)id;
    const size_t n = qemu_plugin_tb_n_insns(tb);
    qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &g_insns, n);
    if (g_profile[0] && n > 0) {
        tb_rec_t *r = tb_rec_new();
        if (r != NULL) {
            r->vaddr = qemu_plugin_insn_vaddr(qemu_plugin_tb_get_insn(tb, 0));
            r->n_insns = n;
            qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &r->execs, 1);
        }
    }
    for (size_t i = 0; i < n; ++i) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        const uint64_t va = qemu_plugin_insn_vaddr(insn);
        if (va == g_addr_begin) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_begin, QEMU_PLUGIN_CB_NO_REGS, NULL);
        } else if (va == g_addr_end) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_end, QEMU_PLUGIN_CB_NO_REGS, NULL);
        } else if (va == g_addr_epoch) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_epoch, QEMU_PLUGIN_CB_NO_REGS, NULL);
        } else if (va == g_addr_tbegin) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_task_begin, QEMU_PLUGIN_CB_NO_REGS, NULL);
        } else if (va == g_addr_tend) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_task_end, QEMU_PLUGIN_CB_NO_REGS, NULL);
        } else if (va == g_addr_ibegin) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_isr_begin, QEMU_PLUGIN_CB_NO_REGS, NULL);
        } else if (va == g_addr_iend) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_isr_end, QEMU_PLUGIN_CB_NO_REGS, NULL);
        } else if (va == g_addr_cbegin) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_calib_begin, QEMU_PLUGIN_CB_NO_REGS, NULL);
        } else if (va == g_addr_cend) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_calib_end, QEMU_PLUGIN_CB_NO_REGS, NULL);
        }
        if (qemu_plugin_insn_size(insn) == 4) {
            const unsigned char *b = qemu_plugin_insn_data(insn);
            const uint32_t hw1 = (uint32_t)b[0] | ((uint32_t)b[1] << 8);
            const uint32_t hw2 = (uint32_t)b[2] | ((uint32_t)b[3] << 8);
            if (is_vdiv_f64(hw1, hw2)) {
                qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &g_vdiv, 1);
            } else if (is_vsqrt_f64(hw1, hw2)) {
                qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &g_vsqrt, 1);
            }
        }
    }
}

static void on_exit(qemu_plugin_id_t id, void *ud)
{
    (void)id;
    (void)ud;
    uint64_t sum = 0, max = 0, e_sum = 0, e_max = 0, p_sum = 0, p_max = 0;
    uint64_t vd_e = 0, vd_p = 0, vs_e = 0, vs_p = 0;
    size_t max_i = 0, n_e = 0, n_p = 0;
    for (size_t i = 0; i < g_n; ++i) {
        const tick_t *t = &g_ticks[i];
        sum += t->insns;
        if (t->insns > max) {
            max = t->insns;
            max_i = i;
        }
        if (t->epoch) {
            ++n_e;
            e_sum += t->insns;
            e_max = t->insns > e_max ? t->insns : e_max;
            vd_e += t->vdiv;
            vs_e += t->vsqrt;
        } else {
            ++n_p;
            p_sum += t->insns;
            p_max = t->insns > p_max ? t->insns : p_max;
            vd_p += t->vdiv;
            vs_p += t->vsqrt;
        }
    }
#define MEAN(s, n) ((n) ? (double)(s) / (double)(n) : 0.0)
    char buf[2048];
    snprintf(buf, sizeof buf,
             "ticks %zu\nepochs %zu\ninstr_total %" PRIu64 "\ntick_mean %.1f\ntick_max %" PRIu64
             "\ntick_max_index %zu\nepoch_tick_mean %.1f\nepoch_tick_max %" PRIu64
             "\nplain_tick_mean %.1f\nplain_tick_max %" PRIu64 "\nvdiv_epoch_mean %.1f\n"
             "vdiv_plain_mean %.1f\nvsqrt_epoch_mean %.1f\nvsqrt_plain_mean %.1f\n"
             "calib %" PRId64 "\ntask_calls %" PRIu64 "\ntask_busy_calls %" PRIu64
             "\ntask_instr_total %" PRIu64 "\ntask_call_max %" PRIu64 "\n",
             g_n, n_e, g_insns, MEAN(sum, g_n), max, max_i, MEAN(e_sum, n_e), e_max,
             MEAN(p_sum, n_p), p_max, MEAN(vd_e, n_e), MEAN(vd_p, n_p), MEAN(vs_e, n_e),
             MEAN(vs_p, n_p), g_calib, g_task_calls, g_task_busy, g_task_total, g_task_max);
    FILE *f = g_out[0] ? fopen(g_out, "w") : NULL;
    if (f != NULL) {
        fputs(buf, f);
        fclose(f);
    } else {
        qemu_plugin_outs(buf);
    }
    FILE *tf = g_ticks_out[0] ? fopen(g_ticks_out, "w") : NULL;
    if (tf != NULL) {
        for (size_t i = 0; i < g_n; ++i) {
            fprintf(tf, "%" PRIu64 " %" PRIu32 " %" PRIu32 " %d\n", g_ticks[i].insns,
                    g_ticks[i].vdiv, g_ticks[i].vsqrt, g_ticks[i].epoch);
        }
        fclose(tf);
    }
    free(g_ticks);
    FILE *pf = g_profile[0] ? fopen(g_profile, "w") : NULL;
    if (pf != NULL) {
        for (size_t i = 0; i < g_tb_n; ++i) {
            const tb_rec_t *r = &g_tb_chunks[i / TB_CHUNK][i % TB_CHUNK];
            if (r->execs) {
                fprintf(pf, "0x%" PRIx64 " %" PRIu64 " %" PRIu64 " %" PRIu64 " %" PRIu64 "\n",
                        r->vaddr, r->n_insns, r->execs, r->in_ticks, r->in_epochs);
            }
        }
        fclose(pf);
    }
}

static int parse_addr(const char *arg, const char *key, uint64_t *v)
{
    const size_t k = strlen(key);
    if (strncmp(arg, key, k) != 0 || arg[k] != '=') {
        return 0;
    }
    /* empty: the symbol is absent from this image, the marker unused */
    *v = arg[k + 1] ? strtoull(arg + k + 1, NULL, 0) & ~(uint64_t)1 : UINT64_MAX; /* Thumb bit off */
    return 1;
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc,
                                           char **argv)
{
    (void)info;
    for (int i = 0; i < argc; ++i) {
        if (parse_addr(argv[i], "begin", &g_addr_begin) || parse_addr(argv[i], "end", &g_addr_end) ||
            parse_addr(argv[i], "epoch", &g_addr_epoch) ||
            parse_addr(argv[i], "calib_begin", &g_addr_cbegin) ||
            parse_addr(argv[i], "calib_end", &g_addr_cend) ||
            parse_addr(argv[i], "task_begin", &g_addr_tbegin) ||
            parse_addr(argv[i], "task_end", &g_addr_tend) ||
            parse_addr(argv[i], "isr_begin", &g_addr_ibegin) ||
            parse_addr(argv[i], "isr_end", &g_addr_iend)) {
            continue;
        }
        if (strncmp(argv[i], "ticks=", 6) == 0) {
            snprintf(g_ticks_out, sizeof g_ticks_out, "%s", argv[i] + 6);
            continue;
        }
        if (strncmp(argv[i], "profile=", 8) == 0) {
            snprintf(g_profile, sizeof g_profile, "%s", argv[i] + 8);
            continue;
        }
        if (strncmp(argv[i], "out=", 4) == 0) {
            snprintf(g_out, sizeof g_out, "%s", argv[i] + 4);
            continue;
        }
        fprintf(stderr, "insn_plugin: unknown argument %s\n", argv[i]);
        return 1;
    }
    if (g_addr_begin == UINT64_MAX || g_addr_end == UINT64_MAX) {
        fprintf(stderr, "insn_plugin: begin= and end= addresses needed\n");
        return 1;
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, on_trans);
    qemu_plugin_register_atexit_cb(id, on_exit, NULL);
    return 0;
}
