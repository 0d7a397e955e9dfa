/* Error models of the two Kalman filters (see include/vpms/errmodel.h). */
#include "vpms/errmodel.h"

#include <math.h>
#include <stddef.h>

#include "vpms/geodesy.h"

/* Misalignment (row, column) pairs of dK, paper order (states.h). */
static const int k_gyro_mis[6][2] = { { 0, 1 }, { 0, 2 }, { 1, 0 }, { 1, 2 }, { 2, 0 }, { 2, 1 } };
static const int k_acc_mis[3][2] = { { 0, 1 }, { 2, 0 }, { 2, 1 } };

/* Offsets inside the 21 coupling constants (last in b). */
enum {
    C_GYRO_SYS = 0,
    C_ACC_SYS = 3,
    C_GYRO_SCALE = 6,
    C_ACC_SCALE = 9,
    C_GYRO_MIS = 12,
    C_ACC_MIS = 18
};

/* Offsets of the 6 coupling Markov states (last in m) and of the 15 states
 * x = [a, gyro Markov, accel Markov] over which Psi is formed. */
enum { X_GM = 9, X_AM = 12, NXC = 15 };

/* ---- permutation ---------------------------------------------------------- */

typedef struct {
    int paper, internal, len;
} em_block_t;

static const em_block_t k_blocks2[] = {
    { VPMS_X_THETA, VPMS_EM_THETA, 3 },          { VPMS_X_DU, VPMS_EM_DU, 3 },
    { VPMS_X_DR, VPMS_EM_DR, 3 },                { VPMS_X_GYRO_SYS, VPMS_EM2_GYRO_SYS, 3 },
    { VPMS_X_ACC_SYS, VPMS_EM2_ACC_SYS, 3 },     { VPMS_X_GYRO_STOC, VPMS_EM2_GYRO_STOC, 3 },
    { VPMS_X_ACC_STOC, VPMS_EM2_ACC_STOC, 3 },   { VPMS_X_GYRO_SCALE, VPMS_EM2_GYRO_SCALE, 3 },
    { VPMS_X_ACC_SCALE, VPMS_EM2_ACC_SCALE, 3 }, { VPMS_X_GYRO_MIS, VPMS_EM2_GYRO_MIS, 6 },
    { VPMS_X_ACC_MIS, VPMS_EM2_ACC_MIS, 3 },     { VPMS_X_DS_SYS, VPMS_EM2_DS_SYS, 3 },
    { VPMS_X_DS_STOC, VPMS_EM2_DS_STOC, 3 },     { VPMS_X_DS_SCALE, VPMS_EM2_DS_SCALE, 3 },
    { VPMS_X_DS_MIS, VPMS_EM2_DS_MIS, 6 },
};

static const em_block_t k_blocks1[] = {
    { VPMS_X_THETA, VPMS_EM_THETA, 3 },          { VPMS_X_DU, VPMS_EM_DU, 3 },
    { VPMS_X_DR, VPMS_EM_DR, 3 },                { VPMS_X_GYRO_SYS, VPMS_EM1_GYRO_SYS, 3 },
    { VPMS_X_ACC_SYS, VPMS_EM1_ACC_SYS, 3 },     { VPMS_X_GYRO_STOC, VPMS_EM1_GYRO_STOC, 3 },
    { VPMS_X_ACC_STOC, VPMS_EM1_ACC_STOC, 3 },   { VPMS_X_GYRO_SCALE, VPMS_EM1_GYRO_SCALE, 3 },
    { VPMS_X_ACC_SCALE, VPMS_EM1_ACC_SCALE, 3 }, { VPMS_X_GYRO_MIS, VPMS_EM1_GYRO_MIS, 6 },
    { VPMS_X_ACC_MIS, VPMS_EM1_ACC_MIS, 3 },     { VPMS_X_IS_SYS, VPMS_EM1_IS, 3 },
};

static int kind_n(vpms_em_kind_t kind)
{
    return kind == VPMS_EM_IMU2 ? VPMS_X2_N : (kind == VPMS_EM_IMU1 ? VPMS_X1_N : 0);
}

static const em_block_t *kind_blocks(vpms_em_kind_t kind, int *count)
{
    if (kind == VPMS_EM_IMU2) {
        *count = (int)(sizeof k_blocks2 / sizeof k_blocks2[0]);
        return k_blocks2;
    }
    *count = (int)(sizeof k_blocks1 / sizeof k_blocks1[0]);
    return k_blocks1;
}

int vpms_em_internal_index(vpms_em_kind_t kind, int paper_index)
{
    const int n = kind_n(kind);
    int count = 0;
    const em_block_t *b;
    if (n == 0 || paper_index < 0 || paper_index >= n) {
        return -1;
    }
    b = kind_blocks(kind, &count);
    for (int i = 0; i < count; ++i) {
        if (paper_index >= b[i].paper && paper_index < b[i].paper + b[i].len) {
            return b[i].internal + (paper_index - b[i].paper);
        }
    }
    return -1; /* unreachable: the blocks tile [0, n) */
}

int vpms_em_paper_index(vpms_em_kind_t kind, int internal_index)
{
    const int n = kind_n(kind);
    int count = 0;
    const em_block_t *b;
    if (n == 0 || internal_index < 0 || internal_index >= n) {
        return -1;
    }
    b = kind_blocks(kind, &count);
    for (int i = 0; i < count; ++i) {
        if (internal_index >= b[i].internal && internal_index < b[i].internal + b[i].len) {
            return b[i].paper + (internal_index - b[i].internal);
        }
    }
    return -1;
}

/* Internal index of the first state of each estimate group, per kind. */
typedef struct {
    int gyro_stoc, acc_stoc, ds_stoc;   /* ds_stoc < 0: none */
    int coupling;                       /* first of the 21 IMU constants */
    int ds_sys, ds_scale, ds_mis, is;   /* < 0: none */
} em_layout_t;

static em_layout_t kind_layout(vpms_em_kind_t kind)
{
    em_layout_t l;
    if (kind == VPMS_EM_IMU2) {
        l.gyro_stoc = VPMS_EM2_GYRO_STOC;
        l.acc_stoc = VPMS_EM2_ACC_STOC;
        l.ds_stoc = VPMS_EM2_DS_STOC;
        l.coupling = VPMS_EM2_GYRO_SYS;
        l.ds_sys = VPMS_EM2_DS_SYS;
        l.ds_scale = VPMS_EM2_DS_SCALE;
        l.ds_mis = VPMS_EM2_DS_MIS;
        l.is = -1;
    } else {
        l.gyro_stoc = VPMS_EM1_GYRO_STOC;
        l.acc_stoc = VPMS_EM1_ACC_STOC;
        l.ds_stoc = -1;
        l.coupling = VPMS_EM1_GYRO_SYS;
        l.ds_sys = -1;
        l.ds_scale = -1;
        l.ds_mis = -1;
        l.is = VPMS_EM1_IS;
    }
    return l;
}

/* ---- small helpers ------------------------------------------------------- */

static int finite_n(const double *x, int len)
{
    for (int i = 0; i < len; ++i) {
        if (!isfinite(x[i])) {
            return 0;
        }
    }
    return 1;
}

static int finite3(const double v[3])
{
    return finite_n(v, 3);
}

static int finite33(const double a[3][3])
{
    return finite3(a[0]) && finite3(a[1]) && finite3(a[2]);
}

/* A figure of a spec: NaN/Inf -> NONFINITE, negative -> RANGE. */
static vpms_status_t check_sigma(double s)
{
    if (!isfinite(s)) {
        return VPMS_E_NONFINITE;
    }
    return s < 0.0 ? VPMS_E_RANGE : VPMS_OK;
}

static vpms_status_t check_tau(double tau)
{
    if (!isfinite(tau)) {
        return VPMS_E_NONFINITE;
    }
    return tau > 0.0 ? VPMS_OK : VPMS_E_RANGE;
}

static int model_ok(const vpms_em_model_t *m)
{
    if (m->kind == VPMS_EM_IMU2) {
        return m->n == VPMS_X2_N && m->nm == VPMS_EM2_NM && m->nb == VPMS_EM2_NB
               && m->q == VPMS_EM2_Q;
    }
    if (m->kind == VPMS_EM_IMU1) {
        return m->n == VPMS_X1_N && m->nm == VPMS_EM1_NM && m->nb == VPMS_EM1_NB
               && m->q == VPMS_EM1_Q;
    }
    return 0;
}

static int est_kind_ok(const vpms_em_estimates_t *e)
{
    return e->kind == VPMS_EM_IMU1 || e->kind == VPMS_EM_IMU2;
}

/* ---- model parameters ------------------------------------------------------ */

vpms_status_t vpms_em_model_init(vpms_em_model_t *m, vpms_em_kind_t kind,
                                 const vpms_imu_spec_t *imu, const vpms_ds_spec_t *ds,
                                 const vpms_ns_spec_t *ns, const vpms_init_sigma_t *init)
{
    em_layout_t l;
    int is2;
    if (m == NULL || imu == NULL || ns == NULL || init == NULL) {
        return VPMS_E_NULL;
    }
    if (kind != VPMS_EM_IMU1 && kind != VPMS_EM_IMU2) {
        return VPMS_E_CONFIG;
    }
    is2 = kind == VPMS_EM_IMU2;
    if (is2 && ds == NULL) {
        return VPMS_E_NULL;
    }
    {
        /* Every figure the model uses, in struct order; the first bad one wins. */
        const double sig[] = {
            imu->gyro_bias_sigma_rad_s, imu->gyro_arw_rad_s_rthz, imu->gyro_markov_sigma_rad_s,
            imu->gyro_scale_sigma,      imu->gyro_mis_sigma_rad,  imu->acc_bias_sigma_mps2,
            imu->acc_vrw_mps2_rthz,     imu->acc_markov_sigma_mps2, imu->acc_scale_sigma,
            imu->acc_mis_sigma_rad,     init->theta_sigma_rad,    init->du_sigma_mps,
            init->dr_sigma_m,           ns->position_sigma_m,
            is2 ? ds->bias_sigma_m : ns->lever_sigma_m,
            is2 ? ds->white_sigma_m : ns->virtual_sigma_m,
            is2 ? ds->markov_sigma_m : 0.0, is2 ? ds->scale_sigma : 0.0,
            is2 ? ds->mis_sigma_rad : 0.0,
        };
        const double tau[] = { imu->gyro_markov_tau_s, imu->acc_markov_tau_s,
                               is2 ? ds->markov_tau_s : 1.0 };
        for (size_t i = 0; i < sizeof sig / sizeof sig[0]; ++i) {
            const vpms_status_t st = check_sigma(sig[i]);
            if (st != VPMS_OK) {
                return st;
            }
        }
        for (size_t i = 0; i < sizeof tau / sizeof tau[0]; ++i) {
            const vpms_status_t st = check_tau(tau[i]);
            if (st != VPMS_OK) {
                return st;
            }
        }
    }

    /* every check is done: written in place (no copy on the stack) */
    m->kind = kind;
    m->n = is2 ? VPMS_X2_N : VPMS_X1_N;
    m->nm = is2 ? VPMS_EM2_NM : VPMS_EM1_NM;
    m->nb = is2 ? VPMS_EM2_NB : VPMS_EM1_NB;
    m->q = is2 ? VPMS_EM2_Q : VPMS_EM1_Q;
    for (int k = 0; k < 3; ++k) {
        m->mu[k] = 1.0 / imu->gyro_markov_tau_s;
        m->mu[3 + k] = 1.0 / imu->acc_markov_tau_s;
        m->mu[6 + k] = is2 ? 1.0 / ds->markov_tau_s : 0.0;
        m->markov_gain[k] = imu->gyro_markov_sigma_rad_s * sqrt(2.0 * m->mu[k]);
        m->markov_gain[3 + k] = imu->acc_markov_sigma_mps2 * sqrt(2.0 * m->mu[3 + k]);
        m->markov_gain[6 + k] = is2 ? ds->markov_sigma_m * sqrt(2.0 * m->mu[6 + k]) : 0.0;
    }
    for (int k = 0; k < VPMS_EM_Q_MAX; ++k) {
        m->q_cont[k] = k < m->q ? 1.0 : 0.0;
    }
    for (int k = 0; k < 3; ++k) {
        m->q_cont[VPMS_EM_W_GYRO + k] = imu->gyro_arw_rad_s_rthz * imu->gyro_arw_rad_s_rthz;
        m->q_cont[VPMS_EM_W_ACC + k] = imu->acc_vrw_mps2_rthz * imu->acc_vrw_mps2_rthz;
    }

    l = kind_layout(kind);
    for (int k = 0; k < VPMS_EM_N_MAX; ++k) {
        m->p0[k] = 0.0;
    }
    for (int k = 0; k < 3; ++k) {
        const double gs = imu->gyro_scale_sigma, as = imu->acc_scale_sigma;
        m->p0[VPMS_EM_THETA + k] = init->theta_sigma_rad * init->theta_sigma_rad;
        m->p0[VPMS_EM_DU + k] = init->du_sigma_mps * init->du_sigma_mps;
        m->p0[VPMS_EM_DR + k] = init->dr_sigma_m * init->dr_sigma_m;
        m->p0[l.gyro_stoc + k] = imu->gyro_markov_sigma_rad_s * imu->gyro_markov_sigma_rad_s;
        m->p0[l.acc_stoc + k] = imu->acc_markov_sigma_mps2 * imu->acc_markov_sigma_mps2;
        m->p0[l.coupling + C_GYRO_SYS + k] = imu->gyro_bias_sigma_rad_s * imu->gyro_bias_sigma_rad_s;
        m->p0[l.coupling + C_ACC_SYS + k] = imu->acc_bias_sigma_mps2 * imu->acc_bias_sigma_mps2;
        m->p0[l.coupling + C_GYRO_SCALE + k] = gs * gs;
        m->p0[l.coupling + C_ACC_SCALE + k] = as * as;
        m->p0[l.coupling + C_ACC_MIS + k] = imu->acc_mis_sigma_rad * imu->acc_mis_sigma_rad;
        if (is2) {
            m->p0[l.ds_stoc + k] = ds->markov_sigma_m * ds->markov_sigma_m;
            m->p0[l.ds_sys + k] = ds->bias_sigma_m * ds->bias_sigma_m;
            m->p0[l.ds_scale + k] = ds->scale_sigma * ds->scale_sigma;
        } else {
            m->p0[l.is + k] = ns->lever_sigma_m * ns->lever_sigma_m;
        }
    }
    for (int k = 0; k < 6; ++k) {
        m->p0[l.coupling + C_GYRO_MIS + k] = imu->gyro_mis_sigma_rad * imu->gyro_mis_sigma_rad;
        if (is2) {
            m->p0[l.ds_mis + k] = ds->mis_sigma_rad * ds->mis_sigma_rad;
        }
    }
    m->meas_var_m2 = is2 ? ds->white_sigma_m * ds->white_sigma_m
                        : ns->virtual_sigma_m * ns->virtual_sigma_m;
    m->ns_var_m2 = ns->position_sigma_m * ns->position_sigma_m;
    return VPMS_OK;
}

/* ---- linearisation point -------------------------------------------------- */

void vpms_em_accum_reset(vpms_em_accum_t *acc)
{
    if (acc == NULL) {
        return;
    }
    acc->count = 0u;
    for (int i = 0; i < 3; ++i) {
        acc->r_ecef_m[i] = 0.0;
        for (int j = 0; j < 3; ++j) {
            acc->sum_a[i][j] = 0.0;
            for (int r = 0; r < 3; ++r) {
                acc->sum_aw[i][j][r] = 0.0;
                acc->sum_af[i][j][r] = 0.0;
            }
        }
    }
}

vpms_status_t vpms_em_accum_add(vpms_em_accum_t *acc, const double a_body_to_ecef[3][3],
                                const double w_body_rad_s[3], const double f_body_mps2[3],
                                const double r_ecef_m[3])
{
    if (acc == NULL || a_body_to_ecef == NULL || w_body_rad_s == NULL || f_body_mps2 == NULL
        || r_ecef_m == NULL) {
        return VPMS_E_NULL;
    }
    if (!finite33(a_body_to_ecef) || !finite3(w_body_rad_s) || !finite3(f_body_mps2)
        || !finite3(r_ecef_m)) {
        return VPMS_E_NONFINITE;
    }
    if (acc->count >= VPMS_EM_ACCUM_MAX) {
        return VPMS_E_FULL;
    }
    for (int r = 0; r < 3; ++r) {
        for (int i = 0; i < 3; ++i) {
            const double a = a_body_to_ecef[r][i];
            acc->sum_a[r][i] += a;
            for (int j = 0; j < 3; ++j) {
                acc->sum_aw[i][j][r] += a * w_body_rad_s[j];
                acc->sum_af[i][j][r] += a * f_body_mps2[j];
            }
        }
        acc->r_ecef_m[r] = r_ecef_m[r];
    }
    acc->count++;
    return VPMS_OK;
}

vpms_status_t vpms_em_accum_mean(const vpms_em_accum_t *acc, vpms_em_lin_t *lin)
{
    double inv;
    if (acc == NULL || lin == NULL) {
        return VPMS_E_NULL;
    }
    if (acc->count == 0u) {
        return VPMS_E_EMPTY;
    }
    inv = 1.0 / (double)acc->count;
    for (int r = 0; r < 3; ++r) {
        lin->r_ecef_m[r] = acc->r_ecef_m[r];
        lin->f_ecef_mps2[r] = 0.0;
        for (int i = 0; i < 3; ++i) {
            lin->a_body_to_ecef[r][i] = acc->sum_a[r][i] * inv;
            for (int j = 0; j < 3; ++j) {
                lin->a_w[i][j][r] = acc->sum_aw[i][j][r] * inv;
                lin->a_f[i][j][r] = acc->sum_af[i][j][r] * inv;
            }
        }
    }
    /* A n = sum_i A[:,i] n_i */
    for (int i = 0; i < 3; ++i) {
        for (int r = 0; r < 3; ++r) {
            lin->f_ecef_mps2[r] += lin->a_f[i][i][r];
        }
    }
    return VPMS_OK;
}

/* ---- the blocks of F at a linearisation point ------------------------------ */

typedef struct {
    double a[3][3];      /* mean A_O/E */
    double f[3];         /* mean A n, ECS */
    double gg[3][3];     /* gravity gradient -w0^2 (E - 3 I I^T) */
    double u0;           /* Earth rate, about the ECS zeta axis */
    double fg[3][12];    /* theta rows, gyro constants [sys, scale, mis] */
    double fa[3][9];     /* dU rows, accel constants [sys, scale, mis] */
} em_blocks_t;

static vpms_status_t check_lin(const vpms_em_lin_t *lin)
{
    double rr, defect = 0.0;
    if (!finite33(lin->a_body_to_ecef) || !finite3(lin->f_ecef_mps2) || !finite3(lin->r_ecef_m)
        || !finite_n(&lin->a_w[0][0][0], 27) || !finite_n(&lin->a_f[0][0][0], 27)) {
        return VPMS_E_NONFINITE;
    }
    rr = sqrt(lin->r_ecef_m[0] * lin->r_ecef_m[0] + lin->r_ecef_m[1] * lin->r_ecef_m[1]
              + lin->r_ecef_m[2] * lin->r_ecef_m[2]);
    if (!(rr >= VPMS_GEO_MIN_RADIUS_M && rr <= VPMS_GEO_MAX_RADIUS_M)) {
        return VPMS_E_RANGE;
    }
    /* A mean of rotations over a short interval stays within O((w T)^2) of a
     * rotation; a far-off matrix means garbage upstream. */
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            double s = (i == j) ? -1.0 : 0.0;
            for (int k = 0; k < 3; ++k) {
                s += lin->a_body_to_ecef[k][i] * lin->a_body_to_ecef[k][j];
            }
            defect = fmax(defect, fabs(s));
        }
    }
    return defect <= 0.05 ? VPMS_OK : VPMS_E_RANGE;
}

static void make_blocks(const vpms_em_lin_t *lin, em_blocks_t *b)
{
    const double *r = lin->r_ecef_m;
    const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    const double w02 = VPMS_WGS84_GM / (r2 * sqrt(r2));
    for (int i = 0; i < 3; ++i) {
        b->f[i] = lin->f_ecef_mps2[i];
        for (int j = 0; j < 3; ++j) {
            b->a[i][j] = lin->a_body_to_ecef[i][j];
            b->gg[i][j] = -w02 * ((i == j ? 1.0 : 0.0) - 3.0 * r[i] * r[j] / r2);
        }
    }
    b->u0 = VPMS_EARTH_RATE_RAD_S;
    for (int row = 0; row < 3; ++row) {
        for (int k = 0; k < 3; ++k) {
            b->fg[row][k] = -lin->a_body_to_ecef[row][k];
            b->fg[row][3 + k] = -lin->a_w[k][k][row];
            b->fa[row][k] = lin->a_body_to_ecef[row][k];
            b->fa[row][3 + k] = lin->a_f[k][k][row];
            b->fa[row][6 + k] = lin->a_f[k_acc_mis[k][0]][k_acc_mis[k][1]][row];
        }
        for (int k = 0; k < 6; ++k) {
            b->fg[row][6 + k] = -lin->a_w[k_gyro_mis[k][0]][k_gyro_mis[k][1]][row];
        }
    }
}

/* Coupling-constant column (0..20) of gyro constant k (0..11) and accel constant k (0..8). */
static int gyro_col(int k)
{
    return k < 3 ? C_GYRO_SYS + k : (k < 6 ? C_GYRO_SCALE + k - 3 : C_GYRO_MIS + k - 6);
}

static int acc_col(int k)
{
    return k < 3 ? C_ACC_SYS + k : (k < 6 ? C_ACC_SCALE + k - 3 : C_ACC_MIS + k - 6);
}

/* ---- continuous model, dense --------------------------------------------- */

vpms_status_t vpms_em_continuous(const vpms_em_model_t *m, const vpms_em_lin_t *lin,
                                 double f[VPMS_EM_N_MAX][VPMS_EM_N_MAX],
                                 double g[VPMS_EM_N_MAX][VPMS_EM_Q_MAX])
{
    em_blocks_t b;
    em_layout_t l;
    int p[VPMS_EM_N_MAX]; /* paper index of each internal index */
    vpms_status_t st;
    if (m == NULL || lin == NULL || f == NULL || g == NULL) {
        return VPMS_E_NULL;
    }
    if (!model_ok(m)) {
        return VPMS_E_CONFIG;
    }
    st = check_lin(lin);
    if (st != VPMS_OK) {
        return st;
    }
    make_blocks(lin, &b);
    l = kind_layout(m->kind);
    for (int i = 0; i < VPMS_EM_N_MAX; ++i) {
        p[i] = i < m->n ? vpms_em_paper_index(m->kind, i) : 0;
        for (int j = 0; j < VPMS_EM_N_MAX; ++j) {
            f[i][j] = 0.0;
        }
        for (int j = 0; j < VPMS_EM_Q_MAX; ++j) {
            g[i][j] = 0.0;
        }
    }
    /* Rows in paper order, columns placed through the permutation. */
#define F_(ri, ci) f[p[(ri)]][p[(ci)]]
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            F_(VPMS_EM_THETA + r, l.gyro_stoc + c) = -b.a[r][c];
            F_(VPMS_EM_DU + r, l.acc_stoc + c) = b.a[r][c];
            F_(VPMS_EM_DU + r, VPMS_EM_DR + c) = b.gg[r][c];
            g[p[VPMS_EM_THETA + r]][VPMS_EM_W_GYRO + c] = -b.a[r][c];
            g[p[VPMS_EM_DU + r]][VPMS_EM_W_ACC + c] = b.a[r][c];
        }
        F_(VPMS_EM_DR + r, VPMS_EM_DU + r) = 1.0;
        for (int k = 0; k < 12; ++k) {
            F_(VPMS_EM_THETA + r, l.coupling + gyro_col(k)) = b.fg[r][k];
        }
        for (int k = 0; k < 9; ++k) {
            F_(VPMS_EM_DU + r, l.coupling + acc_col(k)) = b.fa[r][k];
        }
    }
    /* -u x theta, -2 u x dU with u = (0, 0, u0); [f x] theta */
    F_(VPMS_EM_THETA + 0, VPMS_EM_THETA + 1) = b.u0;
    F_(VPMS_EM_THETA + 1, VPMS_EM_THETA + 0) = -b.u0;
    F_(VPMS_EM_DU + 0, VPMS_EM_DU + 1) = 2.0 * b.u0;
    F_(VPMS_EM_DU + 1, VPMS_EM_DU + 0) = -2.0 * b.u0;
    F_(VPMS_EM_DU + 0, VPMS_EM_THETA + 1) = -b.f[2];
    F_(VPMS_EM_DU + 0, VPMS_EM_THETA + 2) = b.f[1];
    F_(VPMS_EM_DU + 1, VPMS_EM_THETA + 0) = b.f[2];
    F_(VPMS_EM_DU + 1, VPMS_EM_THETA + 2) = -b.f[0];
    F_(VPMS_EM_DU + 2, VPMS_EM_THETA + 0) = -b.f[1];
    F_(VPMS_EM_DU + 2, VPMS_EM_THETA + 1) = b.f[0];
    for (int k = 0; k < 3; ++k) {
        F_(l.gyro_stoc + k, l.gyro_stoc + k) = -m->mu[k];
        F_(l.acc_stoc + k, l.acc_stoc + k) = -m->mu[3 + k];
        g[p[l.gyro_stoc + k]][VPMS_EM_W_GYRO_MARKOV + k] = m->markov_gain[k];
        g[p[l.acc_stoc + k]][VPMS_EM_W_ACC_MARKOV + k] = m->markov_gain[3 + k];
        if (l.ds_stoc >= 0) {
            F_(l.ds_stoc + k, l.ds_stoc + k) = -m->mu[6 + k];
            g[p[l.ds_stoc + k]][VPMS_EM_W_DS_MARKOV + k] = m->markov_gain[6 + k];
        }
    }
#undef F_
    return VPMS_OK;
}

/* ---- discrete structured model ------------------------------------------- */

/* Psi (or a Horner partial) over x = [a(9), gyro Markov(3), accel Markov(3)]:
 * rows of a are dense (15 columns); the Markov rows are diagonal, since no
 * Markov state depends on anything but itself. */
typedef vpms_em_psi_t em_psi_t; /* a: VPMS_EM_NA x NXC */

/* Fxx T scaled blocks. */
typedef struct {
    double ut;           /* u0 T */
    double ft[3];        /* (A n) T */
    double ggt[3][3];    /* Gg T */
    double at[3][3];     /* A T */
    double t;            /* T */
    double mut[6];       /* mu T, gyro then accel Markov */
} em_y_t;

/* out = (Fxx T) B: 354 multiply-adds. out must not alias b. */
static void y_times(const em_y_t *y, const em_psi_t *b, em_psi_t *out)
{
    const double ut = y->ut, ut2 = 2.0 * y->ut, t = y->t;
    const double f0 = y->ft[0], f1 = y->ft[1], f2 = y->ft[2];
    const double(*g)[3] = y->ggt;
    for (int c = 0; c < NXC; ++c) {
        const double t0 = b->a[0][c], t1 = b->a[1][c], t2 = b->a[2][c];
        const double u0 = b->a[3][c], u1 = b->a[4][c], u2 = b->a[5][c];
        const double r0 = b->a[6][c], r1 = b->a[7][c], r2 = b->a[8][c];
        /* theta' = -u x theta: (u0 T theta_y, -u0 T theta_x, 0) */
        out->a[0][c] = ut * t1;
        out->a[1][c] = -ut * t0;
        out->a[2][c] = 0.0;
        /* dU' = [f x] theta - 2 u x dU + Gg dR */
        out->a[3][c] = (f1 * t2 - f2 * t1 + ut2 * u1) + (g[0][0] * r0 + g[0][1] * r1 + g[0][2] * r2);
        out->a[4][c] = (f2 * t0 - f0 * t2 - ut2 * u0) + (g[1][0] * r0 + g[1][1] * r1 + g[1][2] * r2);
        out->a[5][c] = (f0 * t1 - f1 * t0) + (g[2][0] * r0 + g[2][1] * r1 + g[2][2] * r2);
        /* dR' = dU */
        out->a[6][c] = t * u0;
        out->a[7][c] = t * u1;
        out->a[8][c] = t * u2;
    }
    /* -A gyro Markov, +A accel Markov: the Markov rows of B are diagonal. */
    for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) {
            out->a[r][X_GM + k] -= y->at[r][k] * b->m[k];
            out->a[3 + r][X_AM + k] += y->at[r][k] * b->m[3 + k];
        }
    }
    for (int k = 0; k < VPMS_EM_NMC; ++k) {
        out->m[k] = -y->mut[k] * b->m[k];
    }
}

vpms_status_t vpms_em_discretize_ws(const vpms_em_model_t *m, const vpms_em_lin_t *lin,
                                    double t_s, int order, vpms_em_disc_t *out,
                                    vpms_em_disc_work_t *work)
{
    em_blocks_t b;
    em_y_t y;
    vpms_status_t st;
    int is2;
    if (m == NULL || lin == NULL || out == NULL || work == NULL) {
        return VPMS_E_NULL;
    }
    if (!model_ok(m)) {
        return VPMS_E_CONFIG;
    }
    if (!isfinite(t_s)) {
        return VPMS_E_NONFINITE;
    }
    st = check_lin(lin);
    if (st != VPMS_OK) {
        return st;
    }
    if (!(t_s > 0.0 && t_s <= VPMS_EM_T_MAX_S) || order < VPMS_EM_ORDER_MIN
        || order > VPMS_EM_ORDER_MAX) {
        return VPMS_E_RANGE;
    }
    em_psi_t *psi = &work->psi, *tmp = &work->tmp;
    is2 = m->kind == VPMS_EM_IMU2;
    make_blocks(lin, &b);
    y.t = t_s;
    y.ut = b.u0 * t_s;
    for (int i = 0; i < 3; ++i) {
        y.ft[i] = b.f[i] * t_s;
        for (int j = 0; j < 3; ++j) {
            y.ggt[i][j] = b.gg[i][j] * t_s;
            y.at[i][j] = b.a[i][j] * t_s;
        }
    }
    for (int k = 0; k < VPMS_EM_NMC; ++k) {
        y.mut[k] = m->mu[k] * t_s;
    }

    /* Psi = sum_{i=0}^{N} Y^i / (i+1)! by Horner: B_N = E,
     * B_{j-1} = E + Y B_j / (j+1), Psi = B_0. The first step is Y itself. */
    for (int r = 0; r < VPMS_EM_NA; ++r) {
        for (int c = 0; c < NXC; ++c) {
            psi->a[r][c] = (r == c) ? 1.0 : 0.0;
        }
    }
    for (int k = 0; k < VPMS_EM_NMC; ++k) {
        psi->m[k] = 1.0;
    }
    for (int j = order; j >= 1; --j) {
        const double s = 1.0 / (double)(j + 1);
        y_times(&y, psi, tmp);
        for (int r = 0; r < VPMS_EM_NA; ++r) {
            /* E + s tmp: off the diagonal 0 + s t (the + 0.0 keeps the sign of
             * zero that 0.0 + s t gives), one pass, no test per element */
            for (int c = 0; c < NXC; ++c) {
                psi->a[r][c] = s * tmp->a[r][c] + 0.0;
            }
            psi->a[r][r] = 1.0 + s * tmp->a[r][r];
        }
        for (int k = 0; k < VPMS_EM_NMC; ++k) {
            psi->m[k] = 1.0 + s * tmp->m[k];
        }
    }

    /* Phi_x = E + Y Psi (rows of a; the Markov diagonal). */
    y_times(&y, psi, tmp);
    for (int r = 0; r < VPMS_EM_NA; ++r) {
        for (int c = 0; c < VPMS_EM_NA; ++c) {
            out->phi_aa[r][c] = ((r == c) ? 1.0 : 0.0) + tmp->a[r][c];
        }
        for (int c = 0; c < VPMS_EM_NMC; ++c) {
            out->phi_am[r][c] = tmp->a[r][X_GM + c];
        }
    }

    /* Phi_ab = T Psi_a Fxb: Fxb has gyro constants in the theta rows and accel
     * constants in the dU rows only. Gamma_a = T Psi_a Gx. */
    int gcol[12], acol[9];
    for (int k = 0; k < 12; ++k) {
        gcol[k] = gyro_col(k);
    }
    for (int k = 0; k < 9; ++k) {
        acol[k] = acc_col(k);
    }
    for (int r = 0; r < VPMS_EM_NA; ++r) {
        const double *pr = psi->a[r];
        for (int k = 0; k < 12; ++k) {
            out->phi_ab[r][gcol[k]] =
                t_s * (pr[0] * b.fg[0][k] + pr[1] * b.fg[1][k] + pr[2] * b.fg[2][k]);
        }
        for (int k = 0; k < 9; ++k) {
            out->phi_ab[r][acol[k]] =
                t_s * (pr[3] * b.fa[0][k] + pr[4] * b.fa[1][k] + pr[5] * b.fa[2][k]);
        }
        for (int c = 0; c < 3; ++c) {
            out->gamma_a[r][VPMS_EM_W_GYRO + c] =
                -t_s * (pr[0] * b.a[0][c] + pr[1] * b.a[1][c] + pr[2] * b.a[2][c]);
            out->gamma_a[r][VPMS_EM_W_ACC + c] =
                t_s * (pr[3] * b.a[0][c] + pr[4] * b.a[1][c] + pr[5] * b.a[2][c]);
        }
        for (int c = 0; c < VPMS_EM_NMC; ++c) {
            out->gamma_a_markov[r][c] = t_s * pr[X_GM + c] * m->markov_gain[c];
        }
    }
    for (int c = 0; c < VPMS_EM_QW; ++c) {
        out->q1[c] = m->q_cont[c] / t_s;
    }

    /* Markov diagonal, m order: (IMU2: DS first), then gyro, accel. */
    {
        const int off = is2 ? 3 : 0;
        for (int k = 0; k < VPMS_EM_NMC; ++k) {
            out->markov_phi[off + k] = 1.0 + tmp->m[k];
            out->markov_gamma[off + k] = t_s * psi->m[k] * m->markov_gain[k];
        }
        if (is2) {
            for (int k = 0; k < 3; ++k) {
                /* scalar Horner of sum (-mu T)^i / (i+1)! */
                const double x = -m->mu[6 + k] * t_s;
                double p = 1.0;
                for (int j = order; j >= 1; --j) {
                    p = 1.0 + x * p / (double)(j + 1);
                }
                out->markov_phi[k] = 1.0 + x * p;
                out->markov_gamma[k] = t_s * p * m->markov_gain[6 + k];
            }
        }
        for (int k = 0; k < VPMS_EM_NM_MAX; ++k) {
            out->markov_q1[k] = k < m->nm ? 1.0 / t_s : 0.0;
            if (k >= m->nm) {
                out->markov_phi[k] = 0.0;
                out->markov_gamma[k] = 0.0;
            }
        }
    }
    out->n = m->n;
    out->nm = m->nm;
    out->nb = m->nb;
    return VPMS_OK;
}

vpms_status_t vpms_em_discretize(const vpms_em_model_t *m, const vpms_em_lin_t *lin,
                                 double t_s, int order, vpms_em_disc_t *out)
{
    vpms_em_disc_work_t work;
    return vpms_em_discretize_ws(m, lin, t_s, order, out, &work);
}

vpms_status_t vpms_em_ud_model(const vpms_em_disc_t *d, vpms_ud_model_t *um)
{
    if (d == NULL || um == NULL) {
        return VPMS_E_NULL;
    }
    if (!((d->n == VPMS_X2_N && d->nm == VPMS_EM2_NM && d->nb == VPMS_EM2_NB)
          || (d->n == VPMS_X1_N && d->nm == VPMS_EM1_NM && d->nb == VPMS_EM1_NB))) {
        return VPMS_E_CONFIG;
    }
    um->nx = (size_t)VPMS_EM_NA;
    um->nm = (size_t)d->nm;
    um->nb = (size_t)d->nb;
    um->q = (size_t)VPMS_EM_QW;
    um->nmc = (size_t)VPMS_EM_NMC;
    um->nbc = (size_t)VPMS_EM_NBC;
    um->phi_aa = &d->phi_aa[0][0];
    um->phi_am = &d->phi_am[0][0];
    um->phi_ab = &d->phi_ab[0][0];
    um->gamma_a = &d->gamma_a[0][0];
    um->q1 = d->q1;
    um->markov_phi = d->markov_phi;
    um->markov_gamma = d->markov_gamma;
    um->markov_q1 = d->markov_q1;
    return VPMS_OK;
}

/* ---- closed-loop sensor-error estimates ----------------------------------- */

vpms_status_t vpms_em_estimates_init(vpms_em_estimates_t *est, const vpms_em_model_t *m)
{
    if (est == NULL || m == NULL) {
        return VPMS_E_NULL;
    }
    if (!model_ok(m)) {
        return VPMS_E_CONFIG;
    }
    est->kind = m->kind;
    for (int i = 0; i < 3; ++i) {
        est->gyro_sys_rad_s[i] = 0.0;
        est->gyro_stoc_rad_s[i] = 0.0;
        est->acc_sys_mps2[i] = 0.0;
        est->acc_stoc_mps2[i] = 0.0;
        est->ds_sys_m[i] = 0.0;
        est->ds_stoc_m[i] = 0.0;
        est->is_sys_m[i] = 0.0;
        for (int j = 0; j < 3; ++j) {
            est->gyro_dk[i][j] = 0.0;
            est->acc_dk[i][j] = 0.0;
            est->ds_dk[i][j] = 0.0;
        }
    }
    for (int k = 0; k < 9; ++k) {
        est->mu[k] = m->mu[k];
    }
    return VPMS_OK;
}

/* out = raw - (sys + stoc + dk raw); out may alias raw. */
static void correct3(const double sys[3], const double stoc[3], const double dk[3][3],
                     const double raw[3], double out[3])
{
    double o[3];
    for (int i = 0; i < 3; ++i) {
        o[i] = raw[i] - (sys[i] + stoc[i] + dk[i][0] * raw[0] + dk[i][1] * raw[1]
                         + dk[i][2] * raw[2]);
    }
    out[0] = o[0];
    out[1] = o[1];
    out[2] = o[2];
}

vpms_status_t vpms_em_correct_imu(const vpms_em_estimates_t *est,
                                  const double w_raw_rad_s[3], const double f_raw_mps2[3],
                                  double w_out_rad_s[3], double f_out_mps2[3])
{
    if (est == NULL || w_raw_rad_s == NULL || f_raw_mps2 == NULL || w_out_rad_s == NULL
        || f_out_mps2 == NULL) {
        return VPMS_E_NULL;
    }
    if (!finite3(w_raw_rad_s) || !finite3(f_raw_mps2)) {
        return VPMS_E_NONFINITE;
    }
    correct3(est->gyro_sys_rad_s, est->gyro_stoc_rad_s, est->gyro_dk, w_raw_rad_s, w_out_rad_s);
    correct3(est->acc_sys_mps2, est->acc_stoc_mps2, est->acc_dk, f_raw_mps2, f_out_mps2);
    return VPMS_OK;
}

vpms_status_t vpms_em_correct_ds(const vpms_em_estimates_t *est, const double r_raw_ns_m[3],
                                 double r_out_ns_m[3])
{
    if (est == NULL || r_raw_ns_m == NULL || r_out_ns_m == NULL) {
        return VPMS_E_NULL;
    }
    if (!finite3(r_raw_ns_m)) {
        return VPMS_E_NONFINITE;
    }
    correct3(est->ds_sys_m, est->ds_stoc_m, est->ds_dk, r_raw_ns_m, r_out_ns_m);
    return VPMS_OK;
}

vpms_status_t vpms_em_correct_lever(const vpms_em_estimates_t *est,
                                    const double r_k1_stored_ns_m[3], double r_out_ns_m[3])
{
    if (est == NULL || r_k1_stored_ns_m == NULL || r_out_ns_m == NULL) {
        return VPMS_E_NULL;
    }
    if (!finite3(r_k1_stored_ns_m)) {
        return VPMS_E_NONFINITE;
    }
    for (int i = 0; i < 3; ++i) {
        r_out_ns_m[i] = r_k1_stored_ns_m[i] - est->is_sys_m[i];
    }
    return VPMS_OK;
}

vpms_status_t vpms_em_apply_correction(vpms_em_estimates_t *est,
                                       const double dx_internal[VPMS_EM_N_MAX])
{
    em_layout_t l;
    const double *d = dx_internal;
    int c;
    if (est == NULL || dx_internal == NULL) {
        return VPMS_E_NULL;
    }
    if (!est_kind_ok(est)) {
        return VPMS_E_CONFIG;
    }
    if (!finite_n(dx_internal, kind_n(est->kind))) {
        return VPMS_E_NONFINITE;
    }
    l = kind_layout(est->kind);
    c = l.coupling;
    for (int k = 0; k < 3; ++k) {
        est->gyro_sys_rad_s[k] += d[c + C_GYRO_SYS + k];
        est->acc_sys_mps2[k] += d[c + C_ACC_SYS + k];
        est->gyro_stoc_rad_s[k] += d[l.gyro_stoc + k];
        est->acc_stoc_mps2[k] += d[l.acc_stoc + k];
        est->gyro_dk[k][k] += d[c + C_GYRO_SCALE + k];
        est->acc_dk[k][k] += d[c + C_ACC_SCALE + k];
        est->acc_dk[k_acc_mis[k][0]][k_acc_mis[k][1]] += d[c + C_ACC_MIS + k];
        if (l.ds_sys >= 0) {
            est->ds_sys_m[k] += d[l.ds_sys + k];
            est->ds_stoc_m[k] += d[l.ds_stoc + k];
            est->ds_dk[k][k] += d[l.ds_scale + k];
        }
        if (l.is >= 0) {
            est->is_sys_m[k] += d[l.is + k];
        }
    }
    for (int k = 0; k < 6; ++k) {
        est->gyro_dk[k_gyro_mis[k][0]][k_gyro_mis[k][1]] += d[c + C_GYRO_MIS + k];
        if (l.ds_mis >= 0) {
            est->ds_dk[k_gyro_mis[k][0]][k_gyro_mis[k][1]] += d[l.ds_mis + k];
        }
    }
    return VPMS_OK;
}

vpms_status_t vpms_em_propagate_estimates(vpms_em_estimates_t *est, double t_s)
{
    if (est == NULL) {
        return VPMS_E_NULL;
    }
    if (!isfinite(t_s)) {
        return VPMS_E_NONFINITE;
    }
    if (t_s < 0.0) {
        return VPMS_E_RANGE;
    }
    for (int k = 0; k < 3; ++k) {
        est->gyro_stoc_rad_s[k] *= exp(-est->mu[k] * t_s);
        est->acc_stoc_mps2[k] *= exp(-est->mu[3 + k] * t_s);
        est->ds_stoc_m[k] *= exp(-est->mu[6 + k] * t_s);
    }
    return VPMS_OK;
}

/* ---- measurement ---------------------------------------------------------- */

vpms_status_t vpms_em_innovation_imu2(const vpms_em_estimates_t *est,
                                      const double r_m2_ecef_m[3], const double r_n_ecef_m[3],
                                      const double a_ns_to_ecef[3][3],
                                      const double r_k2_raw_ns_m[3],
                                      const double r_k1_corr_ns_m[3], double z_ecef_m[3],
                                      double r_k2_corr_ns_m[3])
{
    double rk2[3], lever[3];
    if (est == NULL || r_m2_ecef_m == NULL || r_n_ecef_m == NULL || a_ns_to_ecef == NULL
        || r_k2_raw_ns_m == NULL || r_k1_corr_ns_m == NULL || z_ecef_m == NULL) {
        return VPMS_E_NULL;
    }
    if (est->kind != VPMS_EM_IMU2) {
        return VPMS_E_STATE;
    }
    if (!finite3(r_m2_ecef_m) || !finite3(r_n_ecef_m) || !finite33(a_ns_to_ecef)
        || !finite3(r_k2_raw_ns_m) || !finite3(r_k1_corr_ns_m)) {
        return VPMS_E_NONFINITE;
    }
    correct3(est->ds_sys_m, est->ds_stoc_m, est->ds_dk, r_k2_raw_ns_m, rk2);
    for (int i = 0; i < 3; ++i) {
        lever[i] = rk2[i] + r_k1_corr_ns_m[i];
    }
    for (int i = 0; i < 3; ++i) {
        z_ecef_m[i] = r_m2_ecef_m[i]
                      - (r_n_ecef_m[i] + a_ns_to_ecef[i][0] * lever[0]
                         + a_ns_to_ecef[i][1] * lever[1] + a_ns_to_ecef[i][2] * lever[2]);
    }
    if (r_k2_corr_ns_m != NULL) {
        for (int i = 0; i < 3; ++i) {
            r_k2_corr_ns_m[i] = rk2[i];
        }
    }
    return VPMS_OK;
}

vpms_status_t vpms_em_innovation_imu1(const vpms_em_estimates_t *est,
                                      const double r_m1_ecef_m[3], const double r_n_ecef_m[3],
                                      const double a_ns_to_ecef[3][3],
                                      const double r_k1_stored_ns_m[3], double z_ecef_m[3])
{
    double lever[3];
    if (est == NULL || r_m1_ecef_m == NULL || r_n_ecef_m == NULL || a_ns_to_ecef == NULL
        || r_k1_stored_ns_m == NULL || z_ecef_m == NULL) {
        return VPMS_E_NULL;
    }
    if (est->kind != VPMS_EM_IMU1) {
        return VPMS_E_STATE;
    }
    if (!finite3(r_m1_ecef_m) || !finite3(r_n_ecef_m) || !finite33(a_ns_to_ecef)
        || !finite3(r_k1_stored_ns_m)) {
        return VPMS_E_NONFINITE;
    }
    for (int i = 0; i < 3; ++i) {
        lever[i] = r_k1_stored_ns_m[i] - est->is_sys_m[i];
    }
    for (int i = 0; i < 3; ++i) {
        z_ecef_m[i] = r_m1_ecef_m[i]
                      - (r_n_ecef_m[i] + a_ns_to_ecef[i][0] * lever[0]
                         + a_ns_to_ecef[i][1] * lever[1] + a_ns_to_ecef[i][2] * lever[2]);
    }
    return VPMS_OK;
}

vpms_status_t vpms_em_measurement(const vpms_em_model_t *m, const double a_ns_to_ecef[3][3],
                                  const double r_k2_corr_ns_m[3],
                                  double h[3][VPMS_EM_N_MAX], double l1[3][3])
{
    int is2;
    if (m == NULL || a_ns_to_ecef == NULL || h == NULL || l1 == NULL) {
        return VPMS_E_NULL;
    }
    if (!model_ok(m)) {
        return VPMS_E_CONFIG;
    }
    is2 = m->kind == VPMS_EM_IMU2;
    if (is2 && r_k2_corr_ns_m == NULL) {
        return VPMS_E_NULL;
    }
    if (!finite33(a_ns_to_ecef) || (is2 && !finite3(r_k2_corr_ns_m))) {
        return VPMS_E_NONFINITE;
    }
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < VPMS_EM_N_MAX; ++c) {
            h[r][c] = 0.0;
        }
        h[r][VPMS_EM_DR + r] = 1.0;
        for (int c = 0; c < 3; ++c) {
            const double a = a_ns_to_ecef[r][c];
            if (is2) {
                h[r][VPMS_EM2_DS_SYS + c] = -a;
                h[r][VPMS_EM2_DS_STOC + c] = -a;
                h[r][VPMS_EM2_DS_SCALE + c] = -a * r_k2_corr_ns_m[c];
            } else {
                h[r][VPMS_EM1_IS + c] = -a;
            }
        }
        if (is2) {
            for (int k = 0; k < 6; ++k) {
                h[r][VPMS_EM2_DS_MIS + k] =
                    -a_ns_to_ecef[r][k_gyro_mis[k][0]] * r_k2_corr_ns_m[k_gyro_mis[k][1]];
            }
        }
    }
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            double s = 0.0;
            if (is2) {
                /* A diag(sigma^2) A^T with one DS sigma for all axes */
                for (int k = 0; k < 3; ++k) {
                    s += a_ns_to_ecef[r][k] * a_ns_to_ecef[c][k];
                }
                s *= m->meas_var_m2;
            } else if (r == c) {
                s = m->meas_var_m2;
            }
            l1[r][c] = s + (r == c ? m->ns_var_m2 : 0.0);
        }
    }
    return VPMS_OK;
}
