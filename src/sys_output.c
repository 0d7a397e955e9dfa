/*
 * Outputs (eq. 8.2, IMU1 axes): the wing-tip displacement, velocity and
 * acceleration relative to the base, the dynamic displacement (causal
 * high-pass), their covariance from both filters, and the filter reports.
 */
#include <math.h>
#include <string.h>

#include "sys.h"
#include "vpms/geodesy.h"

/* Covariance block P[idx][idx] from U-D without forming P (telemetry):
 * P_block = sum_k D_k u_k u_k^T with u_k = (U(idx_a, k))_a, U_kk = 1 and
 * U(i, k) = 0 for k < i. idx ascending, so the nonzero part of u_k is a
 * prefix. Cost below n m (m + 1) / 2 multiply-adds, m <= COV_BLK. */
#define COV_BLK SYS_COV_BLK
static void cov_block(const vpms_ud_t *f, const int *idx, int m, double out[COV_BLK][COV_BLK])
{
    memset(out, 0, sizeof(double) * COV_BLK * COV_BLK);
    int active = 0;
    for (size_t k = 0; k < f->n; ++k) {
        double u[COV_BLK];
        const double d = f->ud[VPMS_UD_IDX(k, k)];
        while (active < m && (size_t)idx[active] <= k) {
            ++active;
        }
        for (int a = 0; a < active; ++a) {
            const size_t i = (size_t)idx[a];
            u[a] = (i < k) ? f->ud[VPMS_UD_IDX(i, k)] : 1.0;
        }
        for (int a = 0; a < active; ++a) {
            const double du = d * u[a];
            for (int b = a; b < active; ++b) {
                out[a][b] += du * u[b];
            }
        }
    }
    for (int a = 0; a < m; ++a) {
        for (int b = 0; b < a; ++b) {
            out[a][b] = out[b][a];
        }
    }
}

/* Base (IMU1) solution from mechanisation m1; without IMU1 the NS (sample ns,
 * attitude rate, have: one was taken) stands in (eq. 8.2 with A_NS).
 * @return 0 when there is no base yet (no IMU1 and no usable NS sample). */
static int base_of(const struct vpms_sys *s, const vpms_mech_t *m1, const vpms_ns_sample_t *ns,
                   const double ns_rate[3], int have_ns, int64_t t_us, nav_t *nv)
{
    if (s->cfg.use_imu1) {
        sys_nav_of(s, m1, VPMS_IMU1, nv);
        return 1;
    }
    memset(nv, 0, sizeof *nv);
    if (!sys_ns_usable(s, ns, have_ns, t_us)) {
        vpms_m3_identity(nv->a);
        return 0;
    }
    double r_n[3], lever[3];
    sys_ns_at(ns, ns_rate, t_us, r_n, nv->a);
    vpms_m3_mul_v(CM3(nv->a), s->cfg.r_k1_ns_m, lever);
    vpms_v3_add(r_n, lever, nv->r);
    vpms_v3_copy(ns->u_ecef_mps, nv->u);
    return 1;
}

/* Output covariances from both filters (treated as independent): one 15-state
 * block per filter (theta, dU, dR, accelerometer systematic and Markov). */
static void refresh_output_cov(struct vpms_sys *s, const nav_t *b, const nav_t *t)
{
    sys_epoch_t *ep = &s->ep;
    double (*p)[COV_BLK][COV_BLK] = s->scr.ocov.p; /* the arrays: off the stack */
    memset(p, 0, sizeof s->scr.ocov.p);
    for (int w = 0; w < VPMS_N_IMU; ++w) {
        if (w == VPMS_IMU1 && !s->cfg.use_imu1) {
            continue;
        }
        const int sys = (w == VPMS_IMU1) ? VPMS_EM1_ACC_SYS : VPMS_EM2_ACC_SYS;
        const int stoc = (w == VPMS_IMU1) ? VPMS_EM1_ACC_STOC : VPMS_EM2_ACC_STOC;
        /* ascending internal indices (cov_block): the Markov states precede
         * the constants */
        const int idx[COV_BLK] = {0, 1, 2, 3, 4, 5, 6, 7, 8,
                                  stoc, stoc + 1, stoc + 2, sys, sys + 1, sys + 2};
        cov_block(&s->filt[w].ud, idx, COV_BLK, p[w]);
    }
    if (!s->cfg.use_imu1) {
        /* the NS as base: its position noise and attitude sigma (its velocity
         * error is not specified, so the velocity sigma leaves it out) */
        const double va = s->cfg.ns.attitude_sigma_rad * s->cfg.ns.attitude_sigma_rad;
        const double vr = s->cfg.ns.position_sigma_m * s->cfg.ns.position_sigma_m;
        for (int k = 0; k < 3; ++k) {
            p[VPMS_IMU1][VPMS_EM_THETA + k][VPMS_EM_THETA + k] = va;
            p[VPMS_IMU1][VPMS_EM_DR + k][VPMS_EM_DR + k] = vr;
        }
    }
    /* d = A1^T (R2 - R1): dd = A1^T (dR2 - dR1 - [D x] theta1), D = R2 - R1
     * (A1_C^T = A1^T (E + K_theta1)); v likewise with U. J (6x9) in ECS over
     * the first 9 states of each filter, then rotated into body1. */
    double dpos[3], dvel[3], kd[3][3], kv[3][3];
    vpms_v3_sub(t->r, b->r, dpos);
    vpms_v3_sub(t->u, b->u, dvel);
    vpms_m3_skew(dpos, kd);
    vpms_m3_skew(dvel, kv);
    double (*j1)[9] = s->scr.ocov.j1, (*j2)[9] = s->scr.ocov.j2;
    memset(j1, 0, sizeof s->scr.ocov.j1);
    memset(j2, 0, sizeof s->scr.ocov.j2);
    for (int r = 0; r < 3; ++r) {
        j2[r][6 + r] = 1.0;
        j2[3 + r][3 + r] = 1.0;
        j1[r][6 + r] = -1.0;
        j1[3 + r][3 + r] = -1.0;
        for (int c = 0; c < 3; ++c) {
            j1[r][c] = -kd[r][c];
            j1[3 + r][c] = -kv[r][c];
        }
    }
    double (*cov_e)[6] = s->scr.ocov.cov_e, (*jp1)[9] = s->scr.ocov.jp1, (*jp2)[9] = s->scr.ocov.jp2;
    for (int a = 0; a < 6; ++a) {
        for (int j = 0; j < 9; ++j) {
            double s1 = 0.0, s2 = 0.0;
            for (int i = 0; i < 9; ++i) {
                s1 += j1[a][i] * p[VPMS_IMU1][i][j];
                s2 += j2[a][i] * p[VPMS_IMU2][i][j];
            }
            jp1[a][j] = s1;
            jp2[a][j] = s2;
        }
    }
    for (int a = 0; a < 6; ++a) {
        for (int bb = 0; bb < 6; ++bb) {
            double sum = 0.0;
            for (int j = 0; j < 9; ++j) {
                sum += jp1[a][j] * j1[bb][j] + jp2[a][j] * j2[bb][j];
            }
            cov_e[a][bb] = sum;
        }
    }
    /* rotate: C = blkdiag(A1^T, A1^T) cov_e blkdiag(A1, A1) */
    for (int a = 0; a < 6; ++a) {
        for (int bb = 0; bb < 6; ++bb) {
            double sum = 0.0;
            for (int i = 0; i < 3; ++i) {
                for (int j = 0; j < 3; ++j) {
                    sum += b->a[i][a % 3] * cov_e[(a / 3) * 3 + i][(bb / 3) * 3 + j] * b->a[j][bb % 3];
                }
            }
            ep->dispvel_cov[a][bb] = sum;
        }
    }
    /* acceleration: dU' = A dn + [f x] theta per IMU (accelerometer
     * systematic + Markov, tilt), rotated into body1; the diagonal only. */
    /* the accelerometers' white noise goes straight into U' (per-sample
     * variance = density^2 x rate), both IMUs, isotropic */
    double white = 0.0;
    for (int w = 0; w < VPMS_N_IMU; ++w) {
        if (w == VPMS_IMU2 || s->cfg.use_imu1) {
            const double d = s->cfg.imu[w].acc_vrw_mps2_rthz;
            white += d * d * (double)s->cfg.imu_rate_hz;
        }
    }
    for (int k = 0; k < 3; ++k) {
        ep->acc_var[k] = white;
    }
    for (int w = 0; w < VPMS_N_IMU; ++w) {
        if (w == VPMS_IMU1 && !s->cfg.use_imu1) {
            continue;
        }
        const vpms_mech_t *m = &ep->mech[w];
        double fe[3], kf[3][3];
        double (*jj)[COV_BLK] = s->scr.ocov.jj, (*jb)[COV_BLK] = s->scr.ocov.jb;
        vpms_m3_mul_v(CM3(m->a_body_to_ecef), m->n_body, fe);
        vpms_m3_skew(fe, kf);
        memset(jj, 0, sizeof s->scr.ocov.jj);
        for (int r = 0; r < 3; ++r) { /* columns: theta, (dU, dR: 0), Markov, systematic */
            for (int c = 0; c < 3; ++c) {
                jj[r][c] = kf[r][c];
                jj[r][9 + c] = m->a_body_to_ecef[r][c];
                jj[r][12 + c] = m->a_body_to_ecef[r][c];
            }
        }
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < COV_BLK; ++c) {
                jb[r][c] = b->a[0][r] * jj[0][c] + b->a[1][r] * jj[1][c] + b->a[2][r] * jj[2][c];
            }
        }
        for (int r = 0; r < 3; ++r) {
            double sum = 0.0;
            for (int i = 0; i < COV_BLK; ++i) {
                double pj = 0.0;
                for (int j = 0; j < COV_BLK; ++j) {
                    pj += p[w][i][j] * jb[r][j];
                }
                sum += jb[r][i] * pj;
            }
            ep->acc_var[r] += sum;
        }
    }
}

/* P(i, i) = D(i) + sum_{j > i} U(i, j)^2 D(j) for i = i0 .. i0 + 2, in
 * vpms_ud_cov_diag's order (bit-identical): the report needs 18 of the
 * diagonal's n entries, in runs of three (one pass over the columns each). */
static void ud_var3(const vpms_ud_t *f, int i0, double v[3])
{
    const size_t i = (size_t)i0;
    const double *ud = f->ud;
    double v0 = ud[VPMS_UD_IDX(i, i)];
    double v1 = ud[VPMS_UD_IDX(i + 1u, i + 1u)];
    double v2 = ud[VPMS_UD_IDX(i + 2u, i + 2u)];
    /* column i + 1 adds to v0 only, column i + 2 to v0 and v1 */
    {
        const double *c = &ud[VPMS_UD_IDX(0u, i + 1u)];
        v0 += c[i] * c[i] * c[i + 1u];
    }
    {
        const double *c = &ud[VPMS_UD_IDX(0u, i + 2u)];
        const double d = c[i + 2u];
        v0 += c[i] * c[i] * d;
        v1 += c[i + 1u] * c[i + 1u] * d;
    }
    const double *col = &ud[VPMS_UD_IDX(0u, i + 3u)];
    for (size_t j = i + 3u; j < f->n; ++j) {
        const double d = col[j], u0 = col[i], u1 = col[i + 1u], u2 = col[i + 2u];
        v0 += u0 * u0 * d;
        v1 += u1 * u1 * d;
        v2 += u2 * u2 * d;
        col += j + 1u;
    }
    v[0] = v0;
    v[1] = v1;
    v[2] = v2;
}

static void fill_report(const struct vpms_sys *s, int which, vpms_filter_report_t *rep)
{
    const filt_t *f = &s->filt[which];
    memset(rep, 0, sizeof *rep);
    if (which == VPMS_IMU1 && !s->cfg.use_imu1) {
        return;
    }
    const int i1 = (which == VPMS_IMU1);
    const int gs = i1 ? VPMS_EM1_GYRO_SYS : VPMS_EM2_GYRO_SYS;
    const int as = i1 ? VPMS_EM1_ACC_SYS : VPMS_EM2_ACC_SYS;
    const int gm = i1 ? VPMS_EM1_GYRO_STOC : VPMS_EM2_GYRO_STOC;
    const int am = i1 ? VPMS_EM1_ACC_STOC : VPMS_EM2_ACC_STOC;
    const int gk = i1 ? VPMS_EM1_GYRO_SCALE : VPMS_EM2_GYRO_SCALE;
    const int ak = i1 ? VPMS_EM1_ACC_SCALE : VPMS_EM2_ACC_SCALE;
    const int xs = i1 ? VPMS_EM1_IS : VPMS_EM2_DS_SYS;
    const int open = (s->cfg.correction == VPMS_OPEN_LOOP);
    double vg[3], va[3], vx[3], vt[3], vu[3], vr[3];
    ud_var3(&f->ud, gs, vg);
    ud_var3(&f->ud, as, va);
    ud_var3(&f->ud, xs, vx);
    ud_var3(&f->ud, VPMS_EM_THETA, vt);
    ud_var3(&f->ud, VPMS_EM_DU, vu);
    ud_var3(&f->ud, VPMS_EM_DR, vr);
    for (int k = 0; k < 3; ++k) {
        if (open) {
            rep->gyro_sys_rad_s[k] = f->dx[gs + k];
            rep->acc_sys_mps2[k] = f->dx[as + k];
            rep->gyro_stoc_rad_s[k] = f->dx[gm + k];
            rep->acc_stoc_mps2[k] = f->dx[am + k];
            rep->gyro_scale[k] = f->dx[gk + k];
            rep->acc_scale[k] = f->dx[ak + k];
            rep->extra_sys_m[k] = f->dx[xs + k];
        } else {
            rep->gyro_sys_rad_s[k] = f->est.gyro_sys_rad_s[k];
            rep->acc_sys_mps2[k] = f->est.acc_sys_mps2[k];
            rep->gyro_stoc_rad_s[k] = f->est.gyro_stoc_rad_s[k];
            rep->acc_stoc_mps2[k] = f->est.acc_stoc_mps2[k];
            rep->gyro_scale[k] = f->est.gyro_dk[k][k];
            rep->acc_scale[k] = f->est.acc_dk[k][k];
            rep->extra_sys_m[k] = i1 ? f->est.is_sys_m[k] : f->est.ds_sys_m[k];
        }
        rep->gyro_sys_sigma[k] = sqrt(vg[k]);
        rep->acc_sys_sigma[k] = sqrt(va[k]);
        rep->extra_sys_sigma[k] = sqrt(vx[k]);
        rep->theta_sigma_rad[k] = sqrt(vt[k]);
        rep->vel_sigma_mps[k] = sqrt(vu[k]);
        rep->pos_sigma_m[k] = sqrt(vr[k]);
        rep->innovation_m[k] = f->innov[k];
        rep->ins_pos_err_m[k] = open ? f->nav_dx[VPMS_EM_DR + k] : f->last_dr[k];
        rep->nis[k] = f->nis[k];
    }
}

void sys_epoch_outputs(struct vpms_sys *s)
{
    sys_epoch_t *ep = &s->ep;
    nav_t b, t;
    if (!base_of(s, &ep->mech[VPMS_IMU1], &ep->ns, ep->ns_rate_ecef, ep->have_ns, ep->t_us, &b)) {
        return;
    }
    sys_nav_of(s, &ep->mech[VPMS_IMU2], VPMS_IMU2, &t);
    /* the first refresh at the first epoch with a base, then every
     * output_cov_divisor epochs (ep keeps the last one for the hand-off) */
    if (s->epochs_run % s->cfg.output_cov_divisor == 0u) {
        refresh_output_cov(s, &b, &t);
    }
    s->epochs_run++;
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        fill_report(s, i, &ep->report[i]);
    }
    ep->have_cov = 1;
}

/* IMU1's rate relative to ECS (body1) and its backward difference over one
 * tick (the airframe-relative outputs, issue 12); kept every tick. */
static void base_rate(struct vpms_sys *s, const nav_t *b, int have_base, double w[3], double dw[3])
{
    double ue[3], ub[3];
    vpms_geo_earth_rate_ecef(ue);
    vpms_m3_tmul_v(CM3(b->a), ue, ub);
    if (s->cfg.use_imu1) {
        vpms_v3_sub(s->mech[VPMS_IMU1].omega_body, ub, w);
    } else {
        vpms_m3_tmul_v(CM3(b->a), s->ns_rate_ecef, w);
    }
    const double rate = (double)s->cfg.imu_rate_hz;
    /* second-order backward difference (the lag of a first-order one costs
     * w'' dt / 2: 0.2 m/s^2 at the tip for the paper preset's 12 Hz flex) */
    if (s->have_w1_prev >= 2 && have_base) {
        for (int i = 0; i < 3; ++i) {
            dw[i] = (3.0 * w[i] - 4.0 * s->w1_prev[0][i] + s->w1_prev[1][i]) * 0.5 * rate;
        }
    } else {
        vpms_v3_zero(dw);
    }
    vpms_v3_copy(s->w1_prev[0], s->w1_prev[1]);
    vpms_v3_copy(w, s->w1_prev[0]);
    s->have_w1_prev = have_base ? (s->have_w1_prev < 2 ? s->have_w1_prev + 1 : 2) : 0;
}

/* vel_rel, acc_rel and their sigmas (vpms_output_t) from eq. 8.2's outputs. */
static void rel_outputs(const struct vpms_sys *s, const double w[3], const double dw[3],
                        vpms_output_t *out)
{
    double x[3], y[3], z[3], q[3];
    const double *d = out->disp_body1_m, *v = out->vel_body1_mps;
    vpms_v3_cross(w, d, x);
    vpms_v3_cross(dw, d, y);
    vpms_v3_cross(w, v, z);
    vpms_v3_cross(w, x, q);
    const double rate = (double)s->cfg.imu_rate_hz;
    /* per-sample gyro white noise; the difference (3, -4, 1)/2 scales its
     * variance by 6.5 */
    const double sw = s->cfg.use_imu1 ? s->cfg.imu[VPMS_IMU1].gyro_arw_rad_s_rthz * sqrt(rate) : 0.0;
    const double d2 = vpms_v3_dot(d, d);
    double wx[3][3];
    vpms_m3_skew(w, wx);
    for (int i = 0; i < 3; ++i) {
        out->vel_rel_body1_mps[i] = v[i] - x[i];
        out->acc_rel_body1_mps2[i] = out->acc_body1_mps2[i] - y[i] - 2.0 * z[i] + q[i];
        const double perp = d2 - d[i] * d[i]; /* |e_i x d|^2 */
        /* e = dv - [w x] dd: P_vv - [w x] P_dv - P_vd [w x]^T + [w x] P_dd [w x]^T */
        double var = out->dispvel_cov[3 + i][3 + i];
        for (int a = 0; a < 3; ++a) {
            var -= 2.0 * wx[i][a] * out->dispvel_cov[a][3 + i];
            for (int c = 0; c < 3; ++c) {
                var += wx[i][a] * out->dispvel_cov[a][c] * wx[i][c];
            }
        }
        out->vel_rel_sigma_mps[i] = sqrt((var > 0.0 ? var : 0.0) + perp * sw * sw);
        out->acc_rel_sigma_mps2[i] = sqrt(out->acc_sigma_mps2[i] * out->acc_sigma_mps2[i] +
                                          perp * 6.5 * sw * sw * rate * rate);
    }
}

void sys_outputs(struct vpms_sys *s, uint64_t k, int64_t t_us, int updated, vpms_output_t *out,
                 double dyn_out[3], int *valid_out)
{
    nav_t b, t;
    const int have_base = base_of(s, &s->mech[VPMS_IMU1], &s->ns, s->ns_rate_ecef, s->have_ns, t_us, &b);
    sys_nav_of(s, &s->mech[VPMS_IMU2], VPMS_IMU2, &t);
    double d_e[3], disp[3], dyn[3];
    vpms_v3_sub(t.r, b.r, d_e);
    vpms_m3_tmul_v(CM3(b.a), d_e, disp);
    if (have_base) {
        (void)vpms_hp2_step(&s->hp, disp, dyn);
    } else {
        /* no base yet: nothing to report, and the high-pass must not take a
         * meaningless first sample as its steady state */
        memset(&b, 0, sizeof b);
        memset(&t, 0, sizeof t);
        vpms_m3_identity(b.a);
        vpms_v3_zero(disp);
        vpms_v3_zero(dyn);
    }
    double w1[3], dw1[3];
    base_rate(s, &b, have_base, w1, dw1);
    const uint32_t flags = sys_integrity_flags(s, t_us, have_base);
    vpms_v3_copy(dyn, dyn_out);
    *valid_out = flags == 0u;
    if (out == NULL) {
        return;
    }
    out->integrity = flags;
    out->valid = (flags == 0u);
    out->ds_age_s = (double)(t_us - s->last_ds_ok_rt_us) * 1e-6;
    out->counters = s->icnt;
    memcpy(out->counters.resets, s->resets_rt, sizeof out->counters.resets); /* the hand-off's */
    out->counters.ns_steps = s->ns_steps_rt;
    double v_e[3], a_e[3];
    out->t_us = t_us;
    out->tick = k;
    out->filter_updated = updated;
    vpms_v3_copy(disp, out->disp_body1_m);
    vpms_v3_copy(dyn, out->dyn_disp_body1_m);
    vpms_v3_sub(t.u, b.u, v_e);
    vpms_m3_tmul_v(CM3(b.a), v_e, out->vel_body1_mps);
    vpms_v3_sub(t.du, b.du, a_e);
    vpms_m3_tmul_v(CM3(b.a), a_e, out->acc_body1_mps2);
    memcpy(out->dispvel_cov, s->dispvel_cov, sizeof out->dispvel_cov);
    for (int i = 0; i < 3; ++i) {
        out->disp_sigma_m[i] = sqrt(s->dispvel_cov[i][i]);
        out->vel_sigma_mps[i] = sqrt(s->dispvel_cov[3 + i][3 + i]);
        out->acc_sigma_mps2[i] = sqrt(s->acc_var[i]);
    }
    rel_outputs(s, w1, dw1, out);
    memcpy(out->filter, s->report, sizeof out->filter);
    memcpy(out->health, s->health, sizeof out->health);
    out->sched = s->sched;
}
