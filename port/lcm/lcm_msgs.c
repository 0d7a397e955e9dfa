/* Conversions library struct <-> LCM message; bit-exact copies of every double. */
#include "lcm/lcm_msgs.h"

#include <math.h>
#include <string.h>

#define CP(dst, src) memcpy((dst), (src), sizeof(dst))

static int finite_n(const double *v, int n)
{
    for (int i = 0; i < n; ++i) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

void vlcm_imu_to_msg(const vpms_imu_sample_t *s, int which, int64_t seq, vpms_imu_msg_t *m)
{
    memset(m, 0, sizeof *m);
    m->t_us = s->t_us;
    m->seq = seq;
    m->sensor_id = (int8_t)which;
    CP(m->w_body_rad_s, s->w_body_rad_s);
    CP(m->f_body_mps2, s->f_body_mps2);
    m->status = 0;
}

void vlcm_ds_to_msg(const vpms_ds_sample_t *s, int64_t seq, vpms_ds_msg_t *m)
{
    memset(m, 0, sizeof *m);
    m->t_us = s->t_us;
    m->seq = seq;
    CP(m->r_k2_ns_m, s->r_k2_ns_m);
}

void vlcm_ns_to_msg(const vpms_ns_sample_t *s, int64_t seq, vpms_ns_msg_t *m)
{
    memset(m, 0, sizeof *m);
    m->t_us = s->t_us;
    m->seq = seq;
    CP(m->r_ecef_m, s->r_ecef_m);
    CP(m->u_ecef_mps, s->u_ecef_mps);
    CP(m->a_ns_to_ecef, s->a_ns_to_ecef);
}

int vlcm_imu_msg_finite(const vpms_imu_msg_t *m)
{
    return finite_n(m->w_body_rad_s, 3) && finite_n(m->f_body_mps2, 3);
}

int vlcm_ds_msg_finite(const vpms_ds_msg_t *m)
{
    return finite_n(m->r_k2_ns_m, 3);
}

int vlcm_ns_msg_finite(const vpms_ns_msg_t *m)
{
    return finite_n(m->r_ecef_m, 3) && finite_n(m->u_ecef_mps, 3) &&
           finite_n(&m->a_ns_to_ecef[0][0], 9);
}

void vlcm_imu_from_msg(const vpms_imu_msg_t *m, vpms_imu_sample_t *s)
{
    s->t_us = m->t_us;
    CP(s->w_body_rad_s, m->w_body_rad_s);
    CP(s->f_body_mps2, m->f_body_mps2);
}

void vlcm_ds_from_msg(const vpms_ds_msg_t *m, vpms_ds_sample_t *s)
{
    s->t_us = m->t_us;
    CP(s->r_k2_ns_m, m->r_k2_ns_m);
}

void vlcm_ns_from_msg(const vpms_ns_msg_t *m, vpms_ns_sample_t *s)
{
    s->t_us = m->t_us;
    CP(s->r_ecef_m, m->r_ecef_m);
    CP(s->u_ecef_mps, m->u_ecef_mps);
    CP(s->a_ns_to_ecef, m->a_ns_to_ecef);
}

void vlcm_modes_to_msg(const vpms_output_t *o, int64_t seq, vpms_modes_msg_t *m)
{
    memset(m, 0, sizeof *m);
    const vpms_modal_output_t *mo = &o->modal;
    m->t_us = o->t_us;
    m->tick = (int64_t)o->tick;
    m->seq = seq;
    m->time_s = mo->time_s;
    m->n_valid = (int32_t)mo->n_valid;
    m->warn = (int32_t)mo->warn;
    m->n_solves = (int32_t)mo->n_solves;
    m->n_skipped = (int32_t)mo->n_skipped;
    m->n_modes = VPMS_MODES;
    for (int i = 0; i < 8; ++i) {
        const vpms_modal_brief_t *b = i < VPMS_MODES ? &mo->mode[i] : NULL;
        m->flags[i] = b != NULL ? (int32_t)b->flags : 0;
        m->freq_hz[i] = b != NULL ? b->freq_hz : NAN;
        m->freq_sigma_hz[i] = b != NULL ? b->freq_sigma_hz : NAN;
        m->damping[i] = b != NULL ? b->damping : NAN;
        m->damping_sigma[i] = b != NULL ? b->damping_sigma : NAN;
        m->trend_per_s[i] = b != NULL ? b->trend_per_s : NAN;
        m->projected_damping[i] = b != NULL ? b->projected_damping : NAN;
    }
}

int vlcm_modes_from_msg(const vpms_modes_msg_t *m, vpms_output_t *o)
{
    if (m->n_modes != VPMS_MODES) {
        return 0;
    }
    vpms_modal_output_t *mo = &o->modal;
    mo->attached = 1u;
    mo->fresh = 1u;
    mo->time_s = m->time_s;
    mo->n_valid = (uint32_t)m->n_valid;
    mo->warn = (uint32_t)m->warn;
    mo->n_solves = (uint32_t)m->n_solves;
    mo->n_skipped = (uint32_t)m->n_skipped;
    for (int i = 0; i < VPMS_MODES; ++i) {
        vpms_modal_brief_t *b = &mo->mode[i];
        b->flags = (uint32_t)m->flags[i];
        b->freq_hz = m->freq_hz[i];
        b->freq_sigma_hz = m->freq_sigma_hz[i];
        b->damping = m->damping[i];
        b->damping_sigma = m->damping_sigma[i];
        b->trend_per_s = m->trend_per_s[i];
        b->projected_damping = m->projected_damping[i];
    }
    return 1;
}

void vlcm_output_to_msg(const vpms_output_t *o, int64_t seq, vpms_output_msg_t *m)
{
    memset(m, 0, sizeof *m);
    m->t_us = o->t_us;
    m->tick = (int64_t)o->tick;
    m->seq = seq;
    m->filter_updated = (int8_t)(o->filter_updated != 0);
    CP(m->disp_body1_m, o->disp_body1_m);
    CP(m->vel_body1_mps, o->vel_body1_mps);
    CP(m->acc_body1_mps2, o->acc_body1_mps2);
    CP(m->dyn_disp_body1_m, o->dyn_disp_body1_m);
    CP(m->disp_sigma_m, o->disp_sigma_m);
    CP(m->vel_sigma_mps, o->vel_sigma_mps);
    CP(m->acc_sigma_mps2, o->acc_sigma_mps2);
    CP(m->dispvel_cov, o->dispvel_cov);
    CP(m->vel_rel_body1_mps, o->vel_rel_body1_mps);
    CP(m->acc_rel_body1_mps2, o->acc_rel_body1_mps2);
    CP(m->vel_rel_sigma_mps, o->vel_rel_sigma_mps);
    CP(m->acc_rel_sigma_mps2, o->acc_rel_sigma_mps2);
    m->integrity = (int32_t)o->integrity;
    m->valid = (int8_t)(o->valid != 0);
    m->ds_age_s = o->ds_age_s;
}

void vlcm_output_from_msg(const vpms_output_msg_t *m, vpms_output_t *o)
{
    o->t_us = m->t_us;
    o->tick = (uint64_t)m->tick;
    o->filter_updated = m->filter_updated != 0;
    CP(o->disp_body1_m, m->disp_body1_m);
    CP(o->vel_body1_mps, m->vel_body1_mps);
    CP(o->acc_body1_mps2, m->acc_body1_mps2);
    CP(o->dyn_disp_body1_m, m->dyn_disp_body1_m);
    CP(o->disp_sigma_m, m->disp_sigma_m);
    CP(o->vel_sigma_mps, m->vel_sigma_mps);
    CP(o->acc_sigma_mps2, m->acc_sigma_mps2);
    CP(o->dispvel_cov, m->dispvel_cov);
    CP(o->vel_rel_body1_mps, m->vel_rel_body1_mps);
    CP(o->acc_rel_body1_mps2, m->acc_rel_body1_mps2);
    CP(o->vel_rel_sigma_mps, m->vel_rel_sigma_mps);
    CP(o->acc_rel_sigma_mps2, m->acc_rel_sigma_mps2);
    o->integrity = (uint32_t)m->integrity;
    o->valid = m->valid != 0;
    o->ds_age_s = m->ds_age_s;
}

static void filter_to_msg(const vpms_filter_report_t *f, vpms_filter_health_msg_t *m)
{
    CP(m->gyro_sys_rad_s, f->gyro_sys_rad_s);
    CP(m->gyro_sys_sigma, f->gyro_sys_sigma);
    CP(m->acc_sys_mps2, f->acc_sys_mps2);
    CP(m->acc_sys_sigma, f->acc_sys_sigma);
    CP(m->gyro_stoc_rad_s, f->gyro_stoc_rad_s);
    CP(m->acc_stoc_mps2, f->acc_stoc_mps2);
    CP(m->gyro_scale, f->gyro_scale);
    CP(m->acc_scale, f->acc_scale);
    CP(m->extra_sys_m, f->extra_sys_m);
    CP(m->extra_sys_sigma, f->extra_sys_sigma);
    CP(m->innovation_m, f->innovation_m);
    CP(m->nis, f->nis);
    CP(m->pos_sigma_m, f->pos_sigma_m);
    CP(m->vel_sigma_mps, f->vel_sigma_mps);
    CP(m->theta_sigma_rad, f->theta_sigma_rad);
}

static void filter_from_msg(const vpms_filter_health_msg_t *m, vpms_filter_report_t *f)
{
    CP(f->gyro_sys_rad_s, m->gyro_sys_rad_s);
    CP(f->gyro_sys_sigma, m->gyro_sys_sigma);
    CP(f->acc_sys_mps2, m->acc_sys_mps2);
    CP(f->acc_sys_sigma, m->acc_sys_sigma);
    CP(f->gyro_stoc_rad_s, m->gyro_stoc_rad_s);
    CP(f->acc_stoc_mps2, m->acc_stoc_mps2);
    CP(f->gyro_scale, m->gyro_scale);
    CP(f->acc_scale, m->acc_scale);
    CP(f->extra_sys_m, m->extra_sys_m);
    CP(f->extra_sys_sigma, m->extra_sys_sigma);
    CP(f->innovation_m, m->innovation_m);
    CP(f->nis, m->nis);
    CP(f->pos_sigma_m, m->pos_sigma_m);
    CP(f->vel_sigma_mps, m->vel_sigma_mps);
    CP(f->theta_sigma_rad, m->theta_sigma_rad);
}

void vlcm_health_to_msg(const vpms_output_t *o, const vlcm_counters_t *pc, int32_t step_status,
                        int64_t seq, vpms_health_msg_t *m)
{
    memset(m, 0, sizeof *m);
    m->t_us = o->t_us;
    m->tick = (int64_t)o->tick;
    m->seq = seq;
    m->step_status = step_status;
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        filter_to_msg(&o->filter[i], &m->filter[i]);
    }
    for (int k = 0; k < VPMS_N_SENSORS; ++k) {
        const vpms_sensor_health_t *h = &o->health[k];
        vpms_sensor_health_msg_t *s = &m->sensor[k];
        s->accepted = h->accepted;
        s->rejected_nonfinite = h->rejected_nonfinite;
        s->rejected_range = h->rejected_range;
        s->rejected_time = h->rejected_time;
        s->rejected_late = h->rejected_late;
        s->rejected_gate = h->rejected_gate;
        s->rejected_full = h->rejected_full;
        s->missing = h->missing;
        s->rejected_stuck = h->rejected_stuck;
        if (pc != NULL) {
            s->port_received = (int64_t)pc[k].received;
            s->port_decode_errors = (int64_t)pc[k].decode_errors;
            s->port_nonfinite = (int64_t)pc[k].nonfinite;
            s->port_status_bad = (int64_t)pc[k].status_bad;
            s->port_seq_gaps = (int64_t)pc[k].seq_gaps;
            s->port_seq_rejected = (int64_t)pc[k].seq_rejected;
            s->port_overflow = (int64_t)pc[k].overflow;
            s->port_timeouts = (int64_t)pc[k].timeouts;
        } else {
            s->port_received = s->port_decode_errors = s->port_nonfinite = -1;
            s->port_status_bad = s->port_seq_gaps = s->port_seq_rejected = -1;
            s->port_overflow = s->port_timeouts = -1;
        }
    }
}

void vlcm_health_into_output(const vpms_health_msg_t *m, vpms_output_t *o)
{
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        filter_from_msg(&m->filter[i], &o->filter[i]);
    }
    for (int k = 0; k < VPMS_N_SENSORS; ++k) {
        const vpms_sensor_health_msg_t *s = &m->sensor[k];
        vpms_sensor_health_t *h = &o->health[k];
        h->accepted = (uint32_t)s->accepted;
        h->rejected_nonfinite = (uint32_t)s->rejected_nonfinite;
        h->rejected_range = (uint32_t)s->rejected_range;
        h->rejected_time = (uint32_t)s->rejected_time;
        h->rejected_late = (uint32_t)s->rejected_late;
        h->rejected_gate = (uint32_t)s->rejected_gate;
        h->rejected_full = (uint32_t)s->rejected_full;
        h->missing = (uint32_t)s->missing;
        h->rejected_stuck = (uint32_t)s->rejected_stuck;
    }
}

#define DIFF(field)                                                   \
    do {                                                              \
        if (memcmp(&a->field, &b->field, sizeof a->field) != 0) {     \
            return #field;                                            \
        }                                                             \
    } while (0)

const char *vlcm_output_diff(const vpms_output_t *a, const vpms_output_t *b)
{
    DIFF(t_us);
    DIFF(tick);
    DIFF(filter_updated);
    DIFF(disp_body1_m);
    DIFF(vel_body1_mps);
    DIFF(acc_body1_mps2);
    DIFF(dyn_disp_body1_m);
    DIFF(disp_sigma_m);
    DIFF(vel_sigma_mps);
    DIFF(vel_rel_body1_mps);
    DIFF(acc_rel_body1_mps2);
    DIFF(vel_rel_sigma_mps);
    DIFF(acc_rel_sigma_mps2);
    DIFF(acc_sigma_mps2);
    DIFF(dispvel_cov);
    DIFF(integrity);
    DIFF(valid);
    DIFF(ds_age_s);
    for (int i = 0; i < VPMS_N_IMU; ++i) {
        DIFF(filter[i].gyro_sys_rad_s);
        DIFF(filter[i].gyro_sys_sigma);
        DIFF(filter[i].acc_sys_mps2);
        DIFF(filter[i].acc_sys_sigma);
        DIFF(filter[i].gyro_stoc_rad_s);
        DIFF(filter[i].acc_stoc_mps2);
        DIFF(filter[i].gyro_scale);
        DIFF(filter[i].acc_scale);
        DIFF(filter[i].extra_sys_m);
        DIFF(filter[i].extra_sys_sigma);
        DIFF(filter[i].innovation_m);
        DIFF(filter[i].nis);
        DIFF(filter[i].pos_sigma_m);
        DIFF(filter[i].vel_sigma_mps);
        DIFF(filter[i].theta_sigma_rad);
    }
    for (int k = 0; k < VPMS_N_SENSORS; ++k) {
        DIFF(health[k]);
    }
    return NULL;
}
