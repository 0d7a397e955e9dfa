/* Monte Carlo driver: scenario -> HAL (tools/sim/sim_port) -> library -> statistics. */
#include "sim/run.h"

#include <math.h>
#include <string.h>

#include "sim/cli.h"
#include "sim/sim_port.h"
#include "vpms/config_table.h"
#include "vpms/hal.h"
#include "vpms/version.h"

/* The commit the tools were built from: -DVPMS_GIT_COMMIT="..." (mk/host.mk). */
#ifndef VPMS_GIT_COMMIT
#define VPMS_GIT_COMMIT "unknown"
#endif
#include "vpms/vmath.h"

#define PI 3.14159265358979323846
#define RAD2DEGPH (180.0 / PI * 3600.0)

/* Host driver state: large, so static (sim_run is not reentrant). */
static vpms_t g_sys;
static sim_scenario_t g_sc;
static sim_port_t g_port;
static sim_fault_hal_t g_fault;
static vpms_modal_t g_modal;

int sim_modal_truth(const sim_preset_t *p, double f_hz)
{
    int best = -1;
    double bd = 0.1;
    for (unsigned i = 0; p != NULL && i < p->wing.n_modes && i < SIM_WING_MODES; ++i) {
        const double d = fabs(f_hz - p->wing.mode[i].freq_hz) / p->wing.mode[i].freq_hz;
        if (d < bd) {
            bd = d;
            best = (int)i;
        }
    }
    return best;
}

void sim_modes_csv_header(FILE *f)
{
    fprintf(f, "t_s,slot,flags,freq_hz,freq_sigma_hz,damping,damping_sigma,"
               "trend_per_s,projected_damping,freq_true_hz,damping_true\n");
}

void sim_modes_csv_rows(FILE *f, const sim_preset_t *p, int64_t t_us, const vpms_modal_output_t *mo)
{
    for (int i = 0; i < VPMS_MODES; ++i) {
        const vpms_modal_brief_t *b = &mo->mode[i];
        if (!(b->flags & VPMS_MODAL_F_VALID)) {
            continue;
        }
        const int j = sim_modal_truth(p, b->freq_hz);
        fprintf(f, "%.3f,%d,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", (double)t_us * 1e-6, i,
                b->flags, b->freq_hz, b->freq_sigma_hz, b->damping, b->damping_sigma, b->trend_per_s,
                b->projected_damping, j >= 0 ? p->wing.mode[j].freq_hz : (double)NAN,
                j >= 0 ? p->wing.mode[j].zeta : (double)NAN);
    }
}

void sim_run_config_default(sim_run_config_t *rc)
{
    if (rc == NULL) {
        return;
    }
    memset(rc, 0, sizeof *rc);
    rc->preset = &sim_preset_paper;
    rc->seed = 1u;
    rc->runs = 1u;
    rc->duration_s = 300.0;
    rc->correction = VPMS_CLOSED_LOOP;
    rc->hp_corner_hz = 0.1;
    rc->stat_window_s = 50.0;
    rc->progress = 0;
}

int sim_nees6(const double e[6], const double p[6][6], double *out)
{
    double l[6][6] = {{0}};
    for (int i = 0; i < 6; ++i) {
        for (int j = 0; j <= i; ++j) {
            double s = p[i][j];
            for (int k = 0; k < j; ++k) {
                s -= l[i][k] * l[j][k];
            }
            if (i == j) {
                if (!(s > 0.0) || !isfinite(s)) {
                    return 0;
                }
                l[i][i] = sqrt(s);
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    double y[6], q = 0.0;
    for (int i = 0; i < 6; ++i) {
        double s = e[i];
        for (int k = 0; k < i; ++k) {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
        q += y[i] * y[i];
    }
    *out = q;
    return 1;
}

static void csv_header(const sim_run_config_t *rc)
{
    if (rc->errors_csv != NULL) {
        fprintf(rc->errors_csv,
                "t_s,disp_err_x_m,disp_err_y_m,disp_err_z_m,"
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
    }
    if (rc->estimates_csv != NULL) {
        fprintf(rc->estimates_csv, "t_s");
        for (int i = 1; i <= 2; ++i) {
            const char *ax = "xyz";
            for (int k = 0; k < 3; ++k) fprintf(rc->estimates_csv, ",imu%d_gyro_est_%c_degph", i, ax[k]);
            for (int k = 0; k < 3; ++k) fprintf(rc->estimates_csv, ",imu%d_gyro_true_%c_degph", i, ax[k]);
            for (int k = 0; k < 3; ++k) fprintf(rc->estimates_csv, ",imu%d_gyro_sigma_%c_degph", i, ax[k]);
            for (int k = 0; k < 3; ++k) fprintf(rc->estimates_csv, ",imu%d_acc_est_%c_mps2", i, ax[k]);
            for (int k = 0; k < 3; ++k) fprintf(rc->estimates_csv, ",imu%d_acc_true_%c_mps2", i, ax[k]);
            for (int k = 0; k < 3; ++k) fprintf(rc->estimates_csv, ",imu%d_acc_sigma_%c_mps2", i, ax[k]);
        }
        fprintf(rc->estimates_csv, "\n");
    }
}

static void csv_v3(FILE *f, const double v[3], double scale)
{
    fprintf(f, ",%.9g,%.9g,%.9g", v[0] * scale, v[1] * scale, v[2] * scale);
}

vpms_status_t sim_run(const sim_run_config_t *rc, sim_run_result_t *res)
{
    if (rc == NULL || res == NULL || rc->preset == NULL) {
        return VPMS_E_NULL;
    }
    const sim_preset_t *p = rc->preset;
    if (rc->runs < 1u || !(rc->duration_s >= 1.0 && rc->duration_s <= 1e6) ||
        !(rc->stat_window_s > 0.0 && rc->stat_window_s <= rc->duration_s) ||
        p->imu_rate_hz == 0u || 1000000u % p->imu_rate_hz != 0u || p->filter_divisor == 0u) {
        return VPMS_E_CONFIG;
    }
    memset(res, 0, sizeof *res);
    res->first_error = VPMS_OK;
    const int64_t period_us = (int64_t)(1000000u / p->imu_rate_hz);
    const int64_t n_ticks = (int64_t)llround(rc->duration_s * (double)p->imu_rate_hz);
    const int64_t end_us = n_ticks * period_us;
    const double win_start_s = rc->duration_s - rc->stat_window_s;
    const int64_t est_every = (p->imu_rate_hz >= 10u) ? (int64_t)(p->imu_rate_hz / 10u) : 1;
    res->n_growth = 0;
    for (unsigned g = 1; g <= SIM_MAX_GROWTH && 60.0 * g <= rc->duration_s + 1e-9; ++g) {
        res->growth_t_s[res->n_growth++] = 60.0 * g;
    }
    double nees_sum = 0.0;
    long nees_n = 0;
    csv_header(rc);
    if (rc->modes_csv != NULL) {
        sim_modes_csv_header(rc->modes_csv);
    }

    for (unsigned run = 0; run < rc->runs; ++run) {
        const uint64_t seed = sim_run_seed(rc->seed, run);
        vpms_config_t cfg;
        vpms_status_t st = sim_scenario_setup(&g_sc, p, seed, rc->hp_corner_hz, rc->correction,
                                              &cfg, &g_sys);
        if (st != VPMS_OK) {
            return st;
        }
        if (run == 0u) {
            res->config0 = cfg;
        }
        if (rc->modal) {
            vpms_modal_config_t mc;
            (void)vpms_modal_default_config(&mc);
            mc.rate_hz = (double)p->imu_rate_hz;
            mc.solve_in_push = 0u; /* vpms_step solves at the tick's end, vpms_epoch in split */
            mc.skip_s = 20.0;      /* the outputs' start-up transient (filter convergence) */
            st = vpms_modal_init(&g_modal, &mc);
            if (st == VPMS_OK) {
                st = vpms_attach_modal(&g_sys, &g_modal);
            }
            if (st != VPMS_OK) {
                return st;
            }
        }
        vpms_hal_t hal;
        st = sim_port_init(&g_port, &g_sc, end_us, &hal);
        if (st != VPMS_OK) {
            return st;
        }
        if (rc->n_faults > 0u) {
            const vpms_hal_t port_hal = hal;
            st = sim_fault_hal_init(&g_fault, &port_hal, p, rc->faults, rc->n_faults, seed, &hal);
            if (st != VPMS_OK) {
                return st;
            }
        }
        /* per-run accumulators */
        double s_disp[3] = {0}, s_dyn[3] = {0}, s_vel[3] = {0}, s_acc[3] = {0};
        double s_dsig[3] = {0}, s_vsig[3] = {0};
        double s_vrel[3] = {0}, s_arel[3] = {0}, s_gap[3] = {0}, s_agap[3] = {0};
        long n_win = 0;
        double g_disp[SIM_MAX_GROWTH][3], g_dyn[SIM_MAX_GROWTH][3], g_vel[SIM_MAX_GROWTH][3];
        long g_n[SIM_MAX_GROWTH];
        memset(g_disp, 0, sizeof g_disp);
        memset(g_dyn, 0, sizeof g_dyn);
        memset(g_vel, 0, sizeof g_vel);
        memset(g_n, 0, sizeof g_n);
        vpms_output_t out;
        memset(&out, 0, sizeof out);

        for (int64_t k = 0; k <= n_ticks; ++k) {
            const int64_t t_us = k * period_us;
            sim_port_set_time(&g_port, t_us);
            if (rc->split) {
                st = vpms_run_tick_split(&g_sys, &hal, &out);
                const vpms_status_t se = vpms_epoch(&g_sys);
                if (st == VPMS_OK) {
                    st = se;
                }
            } else {
                st = vpms_run_tick(&g_sys, &hal, &out);
            }
            const vpms_status_t step_st = st;
            if (st != VPMS_OK) {
                ++res->step_errors;
                if (res->first_error == VPMS_OK) {
                    res->first_error = st;
                }
            }
            sim_truth_t tr;
            st = sim_truth_tick(&g_sc, t_us, &tr);
            if (st != VPMS_OK) {
                return st;
            }
            if (g_port.last_error != VPMS_OK) {
                return g_port.last_error;
            }
            ++res->ticks;
            if (run == 0u) {
                if (rc->modes_csv != NULL && out.modal.fresh) {
                    sim_modes_csv_rows(rc->modes_csv, p, t_us, &out.modal);
                }
                if (k == n_ticks) {
                    res->modal0 = out.modal;
                }
            }
            const double t_s = (double)t_us * 1e-6;
            if (rc->progress == 1 && k % (int64_t)p->imu_rate_hz == 0) {
                /* the progress style of tools/sim/cli.c, redrawn on a terminal */
                fprintf(stderr, "\rvpms-sim: run %u/%u, t %.0f/%.0f s", run + 1u, rc->runs, t_s,
                        rc->duration_s);
                fflush(stderr);
            } else if (rc->progress == 2 && k % (30 * (int64_t)p->imu_rate_hz) == 0) {
                char what[48];
                snprintf(what, sizeof what, "run %u/%u, t", run + 1u, rc->runs);
                cli_progress("vpms-sim", what, t_s, rc->duration_s, "s");
            }
            if (rc->estimates_csv != NULL && run == 0u && k % est_every == 0) {
                FILE *f = rc->estimates_csv;
                fprintf(f, "%.9g", t_s);
                for (int i = 0; i < VPMS_N_IMU; ++i) {
                    const vpms_filter_report_t *fr = &out.filter[i];
                    csv_v3(f, fr->gyro_sys_rad_s, RAD2DEGPH);
                    csv_v3(f, g_sc.imu_err[i].gyro_sys, RAD2DEGPH);
                    csv_v3(f, fr->gyro_sys_sigma, RAD2DEGPH);
                    csv_v3(f, fr->acc_sys_mps2, 1.0);
                    csv_v3(f, g_sc.imu_err[i].acc_sys, 1.0);
                    csv_v3(f, fr->acc_sys_sigma, 1.0);
                }
                fprintf(f, "\n");
            }
            if (k % (int64_t)p->filter_divisor != 0) {
                continue;
            }
            if (rc->update_hook != NULL) {
                rc->update_hook(rc->hook_ctx, run, &out, &tr, step_st);
            }
            double ed[3], ey[3], ev[3], ea[3], evr[3], ear[3];
            vpms_v3_sub(out.disp_body1_m, tr.disp_body1_m, ed);
            vpms_v3_sub(out.dyn_disp_body1_m, tr.dyn_disp_body1_m, ey);
            vpms_v3_sub(out.vel_body1_mps, tr.vel_body1_mps, ev);
            vpms_v3_sub(out.acc_body1_mps2, tr.acc_body1_mps2, ea);
            vpms_v3_sub(out.vel_rel_body1_mps, tr.vel_rel_body1_mps, evr);
            vpms_v3_sub(out.acc_rel_body1_mps2, tr.acc_rel_body1_mps2, ear);
            const double e6[6] = {ed[0], ed[1], ed[2], ev[0], ev[1], ev[2]};
            double nees = NAN;
            const int nees_ok = sim_nees6(e6, out.dispvel_cov, &nees);
            if (rc->errors_csv != NULL && run == 0u) {
                FILE *f = rc->errors_csv;
                fprintf(f, "%.9g", t_s);
                csv_v3(f, ed, 1.0);
                csv_v3(f, ey, 1.0);
                csv_v3(f, ev, 1.0);
                csv_v3(f, ea, 1.0);
                csv_v3(f, out.disp_sigma_m, 1.0);
                csv_v3(f, out.vel_sigma_mps, 1.0);
                csv_v3(f, out.acc_sigma_mps2, 1.0);
                csv_v3(f, tr.disp_body1_m, 1.0);
                fprintf(f, ",%.9g", nees_ok ? nees : -1.0);
                csv_v3(f, evr, 1.0);
                csv_v3(f, ear, 1.0);
                csv_v3(f, tr.vel_rel_body1_mps, 1.0);
                fprintf(f, "\n");
            }
            if (t_s > win_start_s + 1e-9) {
                for (int i = 0; i < 3; ++i) {
                    s_disp[i] += ed[i] * ed[i];
                    s_dyn[i] += ey[i] * ey[i];
                    s_vel[i] += ev[i] * ev[i];
                    s_acc[i] += ea[i] * ea[i];
                    s_dsig[i] += out.disp_sigma_m[i];
                    s_vrel[i] += evr[i] * evr[i];
                    s_arel[i] += ear[i] * ear[i];
                    const double gp = tr.vel_body1_mps[i] - tr.vel_rel_body1_mps[i];
                    s_gap[i] += gp * gp;
                    const double ag = tr.acc_body1_mps2[i] - tr.acc_rel_body1_mps2[i];
                    s_agap[i] += ag * ag;
                    s_vsig[i] += out.vel_sigma_mps[i];
                }
                ++n_win;
                if (nees_ok) {
                    nees_sum += nees;
                    ++nees_n;
                }
            }
            for (unsigned g = 0; g < res->n_growth; ++g) {
                if (t_s > res->growth_t_s[g] - 10.0 + 1e-9 && t_s <= res->growth_t_s[g] + 1e-9) {
                    for (int i = 0; i < 3; ++i) {
                        g_disp[g][i] += ed[i] * ed[i];
                        g_dyn[g][i] += ey[i] * ey[i];
                        g_vel[g][i] += ev[i] * ev[i];
                    }
                    ++g_n[g];
                }
            }
        }
        if (rc->progress == 1) {
            fprintf(stderr, "\n");
        }
        /* per-run figures -> means over runs */
        const double nw = (n_win > 0) ? (double)n_win : 1.0;
        for (int i = 0; i < 3; ++i) {
            res->disp_rms_m[i] += sqrt(s_disp[i] / nw);
            res->dyn_disp_rms_m[i] += sqrt(s_dyn[i] / nw);
            res->vel_rms_mps[i] += sqrt(s_vel[i] / nw);
            res->acc_rms_mps2[i] += sqrt(s_acc[i] / nw);
            res->vel_rel_rms_mps[i] += sqrt(s_vrel[i] / nw);
            res->acc_rel_rms_mps2[i] += sqrt(s_arel[i] / nw);
            res->vel_rel_gap_rms_mps[i] += sqrt(s_gap[i] / nw);
            res->acc_rel_gap_rms_mps2[i] += sqrt(s_agap[i] / nw);
            res->disp_sigma_m[i] += s_dsig[i] / nw;
            res->vel_sigma_mps[i] += s_vsig[i] / nw;
        }
        for (unsigned g = 0; g < res->n_growth; ++g) {
            const double ng = (g_n[g] > 0) ? (double)g_n[g] : 1.0;
            for (int i = 0; i < 3; ++i) {
                res->growth_disp_m[g][i] += sqrt(g_disp[g][i] / ng);
                res->growth_dyn_m[g][i] += sqrt(g_dyn[g][i] / ng);
                res->growth_vel_mps[g][i] += sqrt(g_vel[g][i] / ng);
            }
        }
        /* DS floor: the DS systematic error in IMU1 axes at the end */
        {
            const vpms_traj_sample_t *m1;
            if (sim_motion(&g_sc, VPMS_IMU1, end_us, &m1) == VPMS_OK) {
                double b_ecef[3], b1[3];
                vpms_m3_mul_v(g_sc.a_base, g_sc.ds_err.sys, b_ecef);
                vpms_m3_tmul_v(m1->a_body_to_ecef, b_ecef, b1);
                for (int i = 0; i < 3; ++i) {
                    res->ds_floor_m[i] += fabs(b1[i]);
                }
            }
        }
        for (int w = 0; w < VPMS_N_IMU; ++w) {
            const vpms_filter_report_t *fr = &out.filter[w];
            for (int i = 0; i < 3; ++i) {
                const double ga = (fr->gyro_sys_rad_s[i] - g_sc.imu_err[w].gyro_sys[i]) * RAD2DEGPH;
                const double aa = fr->acc_sys_mps2[i] - g_sc.imu_err[w].acc_sys[i];
                res->gyro_bias_err_degph[w][i] += ga * ga;
                res->acc_bias_err_mps2[w][i] += aa * aa;
                res->gyro_bias_sigma_degph[w][i] += fr->gyro_sys_sigma[i] * RAD2DEGPH;
                res->acc_bias_sigma_mps2[w][i] += fr->acc_sys_sigma[i];
            }
        }
        if (run == 0u) {
            memcpy(res->health, out.health, sizeof res->health);
            for (unsigned j = 0; j < rc->n_faults && j < SIM_MAX_FAULTS; ++j) {
                res->fault_injected[j] = g_fault.injected[j];
            }
        }
    }
    const double nr = (double)rc->runs;
    for (int i = 0; i < 3; ++i) {
        res->disp_rms_m[i] /= nr;
        res->dyn_disp_rms_m[i] /= nr;
        res->vel_rms_mps[i] /= nr;
        res->acc_rms_mps2[i] /= nr;
        res->vel_rel_rms_mps[i] /= nr;
        res->acc_rel_rms_mps2[i] /= nr;
        res->vel_rel_gap_rms_mps[i] /= nr;
        res->acc_rel_gap_rms_mps2[i] /= nr;
        res->disp_sigma_m[i] /= nr;
        res->vel_sigma_mps[i] /= nr;
        res->ds_floor_m[i] /= nr;
        for (int w = 0; w < VPMS_N_IMU; ++w) {
            res->gyro_bias_err_degph[w][i] = sqrt(res->gyro_bias_err_degph[w][i] / nr);
            res->acc_bias_err_mps2[w][i] = sqrt(res->acc_bias_err_mps2[w][i] / nr);
            res->gyro_bias_sigma_degph[w][i] /= nr;
            res->acc_bias_sigma_mps2[w][i] /= nr;
        }
        for (unsigned g = 0; g < res->n_growth; ++g) {
            res->growth_disp_m[g][i] /= nr;
            res->growth_dyn_m[g][i] /= nr;
            res->growth_vel_mps[g][i] /= nr;
        }
    }
    res->nees_mean = (nees_n > 0) ? nees_sum / (double)nees_n : NAN;
    return VPMS_OK;
}

static void json_v3(FILE *f, const char *key, const double v[3], int last)
{
    fprintf(f, "  \"%s\": [%.9g, %.9g, %.9g]%s\n", key, v[0], v[1], v[2], last ? "" : ",");
}

int sim_write_summary(FILE *f, const sim_run_config_t *rc, const sim_run_result_t *r)
{
    if (f == NULL || rc == NULL || r == NULL) {
        return 0;
    }
    fprintf(f, "{\n");
    fprintf(f, "  \"vpms_version\": \"%s\",\n", vpms_version());
    fprintf(f, "  \"git_commit\": \"%s\",\n", VPMS_GIT_COMMIT);
    fprintf(f, "  \"scenario\": \"%s\",\n", rc->preset->name);
    fprintf(f, "  \"seed\": %llu,\n", (unsigned long long)rc->seed);
    fprintf(f, "  \"runs\": %u,\n", rc->runs);
    fprintf(f, "  \"duration_s\": %.9g,\n", rc->duration_s);
    fprintf(f, "  \"correction\": \"%s\",\n", rc->correction == VPMS_OPEN_LOOP ? "open" : "closed");
    fprintf(f, "  \"sched\": \"%s\",\n", rc->split ? "split" : "step");
    fprintf(f, "  \"stat_window_s\": %.9g,\n", rc->stat_window_s);
    fprintf(f, "  \"hp_corner_hz\": %.9g,\n", rc->hp_corner_hz);
    json_v3(f, "disp_rms_m", r->disp_rms_m, 0);
    json_v3(f, "dyn_disp_rms_m", r->dyn_disp_rms_m, 0);
    json_v3(f, "vel_rms_mps", r->vel_rms_mps, 0);
    json_v3(f, "acc_rms_mps2", r->acc_rms_mps2, 0);
    json_v3(f, "vel_rel_rms_mps", r->vel_rel_rms_mps, 0);
    json_v3(f, "acc_rel_rms_mps2", r->acc_rel_rms_mps2, 0);
    json_v3(f, "vel_rel_gap_rms_mps", r->vel_rel_gap_rms_mps, 0);
    json_v3(f, "acc_rel_gap_rms_mps2", r->acc_rel_gap_rms_mps2, 0);
    json_v3(f, "disp_sigma_m", r->disp_sigma_m, 0);
    json_v3(f, "vel_sigma_mps", r->vel_sigma_mps, 0);
    json_v3(f, "ds_floor_m", r->ds_floor_m, 0);
    json_v3(f, "acc_bias_err_mps2", r->acc_bias_err_mps2[1], 0);
    json_v3(f, "gyro_bias_err_degph", r->gyro_bias_err_degph[1], 0);
    json_v3(f, "acc_bias_sigma_mps2", r->acc_bias_sigma_mps2[1], 0);
    json_v3(f, "gyro_bias_sigma_degph", r->gyro_bias_sigma_degph[1], 0);
    json_v3(f, "imu1_acc_bias_err_mps2", r->acc_bias_err_mps2[0], 0);
    json_v3(f, "imu1_gyro_bias_err_degph", r->gyro_bias_err_degph[0], 0);
    fprintf(f, "  \"nees_mean\": %.9g,\n", r->nees_mean);
    fprintf(f, "  \"nees_dof\": 6,\n");
    fprintf(f, "  \"growth\": [\n");
    for (unsigned g = 0; g < r->n_growth; ++g) {
        fprintf(f,
                "    {\"t_s\": %.9g, \"disp_rms_m\": [%.9g, %.9g, %.9g], "
                "\"dyn_disp_rms_m\": [%.9g, %.9g, %.9g], \"vel_rms_mps\": [%.9g, %.9g, %.9g]}%s\n",
                r->growth_t_s[g], r->growth_disp_m[g][0], r->growth_disp_m[g][1],
                r->growth_disp_m[g][2], r->growth_dyn_m[g][0], r->growth_dyn_m[g][1],
                r->growth_dyn_m[g][2], r->growth_vel_mps[g][0], r->growth_vel_mps[g][1],
                r->growth_vel_mps[g][2], g + 1 < r->n_growth ? "," : "");
    }
    fprintf(f, "  ],\n");
    /* run 0's modal tracker at the end (empty when none was attached); the
     * truth is the preset's nearest wing mode within 10 % (null if none) */
    fprintf(f, "  \"modes\": [");
    unsigned nm = 0;
    for (int i = 0; r->modal0.attached && i < VPMS_MODES; ++i) {
        const vpms_modal_brief_t *b = &r->modal0.mode[i];
        if (!(b->flags & VPMS_MODAL_F_VALID)) {
            continue;
        }
        const int j = sim_modal_truth(rc->preset, b->freq_hz);
        /* JSON has no NaN: a sigma that could not be computed is null */
        const double v[7] = {b->freq_hz, b->damping, b->freq_sigma_hz, b->damping_sigma,
                             j >= 0 ? rc->preset->wing.mode[j].freq_hz : (double)NAN,
                             j >= 0 ? rc->preset->wing.mode[j].zeta : (double)NAN, b->trend_per_s};
        char t[7][32];
        for (int q = 0; q < 7; ++q) {
            if (isfinite(v[q])) {
                snprintf(t[q], sizeof t[q], "%.9g", v[q]);
            } else {
                snprintf(t[q], sizeof t[q], "null");
            }
        }
        fprintf(f,
                "%s\n    {\"freq_hz\": %s, \"damping\": %s, \"freq_sigma_hz\": %s, "
                "\"damping_sigma\": %s, \"freq_true_hz\": %s, \"damping_true\": %s, "
                "\"trend_per_s\": %s, \"flags\": %u}",
                nm > 0 ? "," : "", t[0], t[1], t[2], t[3], t[4], t[5], t[6], b->flags);
        ++nm;
    }
    fprintf(f, "%s],\n", nm > 0 ? "\n  " : "");
    fprintf(f, "  \"step_errors\": %u,\n", r->step_errors);
    /* the configuration of run 0, every field, by the sections and keys of the
     * configuration file (vpms-config) */
    size_t n = 0;
    const vpms_config_field_t *rows = vpms_config_fields(&n);
    fprintf(f, "  \"config\": {");
    const char *sec = "";
    for (size_t k = 0; k < n; ++k) {
        double v = 0.0;
        vpms_config_get(&r->config0, &rows[k], &v);
        if (strcmp(sec, rows[k].section) != 0) {
            fprintf(f, "%s\n    \"%s\": {", k > 0 ? "}," : "", rows[k].section);
            sec = rows[k].section;
        } else {
            fprintf(f, ",");
        }
        fprintf(f, "\"%s\": %.17g", rows[k].key, v);
    }
    fprintf(f, "}\n  }\n");
    return fprintf(f, "}\n") > 0 && !ferror(f);
}
