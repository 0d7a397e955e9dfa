/* Judging a fault run against its reference (issue 10): see judge.h. */
#include <math.h>

#include "sim/judge.h"

void sim_judge_record(const vpms_output_t *out, const double truth_disp_body1_m[3],
                      sim_judge_upd_t *u)
{
    u->t_s = (double)out->t_us * 1e-6;
    u->integrity = out->integrity;
    int fin = 1;
    for (int i = 0; i < 3; ++i) {
        u->e_m[i] = out->disp_body1_m[i] - truth_disp_body1_m[i];
        u->sigma_m[i] = out->disp_sigma_m[i];
        fin &= isfinite(out->disp_body1_m[i]) && isfinite(out->vel_body1_mps[i]) &&
               isfinite(out->acc_body1_mps2[i]) && isfinite(out->dyn_disp_body1_m[i]) &&
               isfinite(out->disp_sigma_m[i]) && isfinite(out->vel_sigma_mps[i]) &&
               isfinite(out->acc_sigma_mps2[i]);
        if (!isfinite(u->e_m[i])) {
            u->e_m[i] = INFINITY;
        }
    }
    u->finite = fin;
}

int sim_judge_wrong(const sim_judge_upd_t *u)
{
    int wrong = !u->finite;
    for (int i = 0; i < 3; ++i) {
        wrong |= !(fabs(u->e_m[i]) <= 5.0 * u->sigma_m[i]);
    }
    return wrong;
}

int sim_judge_valid(const sim_judge_upd_t *u) { return u->integrity == 0u; }

int sim_judge_available(const sim_judge_upd_t *u)
{
    return (u->integrity & ~(uint32_t)VPMS_INV_SUSPECT) == 0u;
}

double sim_judge_rms1s(const sim_judge_upd_t *u, size_t k, int i)
{
    double s = 0.0;
    size_t n = 0;
    for (size_t j = k + 1; j-- > 0 && u[j].t_s > u[k].t_s - 1.0 + 1e-9;) {
        s += u[j].e_m[i] * u[j].e_m[i];
        ++n;
    }
    return n ? sqrt(s / (double)n) : INFINITY;
}

void sim_judge_global_bound(const sim_judge_upd_t *ref, size_t n_ref, double t0_s, double g[3])
{
    double s2[3] = {0.0, 0.0, 0.0};
    size_t n = 0;
    for (size_t k = 0; k < n_ref; ++k) {
        if (ref[k].t_s >= t0_s - 1e-9) {
            for (int i = 0; i < 3; ++i) {
                s2[i] += ref[k].e_m[i] * ref[k].e_m[i];
            }
            ++n;
        }
    }
    for (int i = 0; i < 3; ++i) {
        g[i] = 2.0 * sqrt(s2[i] / (double)(n ? n : 1));
    }
}

double sim_judge_bound(const sim_judge_upd_t *ref, size_t n_ref, const double g[3], size_t k,
                       int i)
{
    return (k >= n_ref) ? g[i] : fmax(g[i], 2.0 * sim_judge_rms1s(ref, k, i));
}

double sim_judge_recovery_s(const sim_judge_upd_t *run, size_t n, const sim_judge_upd_t *ref,
                            size_t n_ref, const double g[3], double anchor_s)
{
    /* the last update after the anchor that is not recovered */
    for (size_t k = n; k-- > 0 && run[k].t_s >= anchor_s - 1e-9;) {
        int bad = !sim_judge_available(&run[k]);
        for (int i = 0; i < 3; ++i) {
            bad |= !(sim_judge_rms1s(run, k, i) <= sim_judge_bound(ref, n_ref, g, k, i));
        }
        if (bad) {
            return (k + 1 < n) ? run[k + 1].t_s - anchor_s : -1.0;
        }
    }
    return 0.0;
}
