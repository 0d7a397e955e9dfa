/*
 * DS aiding: IMU2's position measured by the NS position, the corrected lever
 * arm R_K1 and the DS vector R_K2 in NS axes, corrected by the DS error
 * estimates (the paper's z for IMU2, eq. 8.1). Every DS sample taken at an
 * epoch ends in exactly one counter.
 */
#include "sys.h"

/* IMU2: z = R_M2 - (R_N + A_NS (R_K2c + R_K1c)). The innovation takes the
 * carried attitude a_ns; the Jacobian H (DS bias, scale and misalignment
 * columns, the noise rotated into ECS) takes ep.a_ns_jac, the carried
 * attitude without its fast rotation (sys_jac_track: why). */
void sys_aid_ds(struct vpms_sys *s, const double r_n[3], const double a_ns[3][3],
                const double r_k1c[3], vpms_status_t *worst)
{
    if (!s->ep.have_ds) {
        return;
    }
    filt_t *f2 = &s->filt[VPMS_IMU2];
    if (f2->bad) {
        s->ep.health[VPMS_SENSOR_DS].rejected_gate++; /* no working filter to take it */
        return;
    }
    double z[3], l1[3][3], r_k2c[3];
    double (*h)[N_MAX] = s->scr.meas.h, *dx = s->scr.meas.dx; /* off the stack */
    int gated = 0;
    vpms_status_t st = vpms_em_innovation_imu2(&f2->est, s->ep.mech[VPMS_IMU2].r_ecef, r_n, a_ns,
                                               s->ep.ds.r_k2_ns_m, r_k1c, z, r_k2c);
    if (st == VPMS_OK) {
        st = vpms_em_measurement(&f2->model, CM3(s->ep.a_ns_jac), r_k2c, h, l1);
    }
    double z_raw[3];
    if (st == VPMS_OK) {
        double lev[3], rho[3];
        vpms_v3_add(r_k2c, r_k1c, lev);
        vpms_m3_mul_v(a_ns, lev, rho);
        sys_lever_noise(s, rho, l1);
        sys_dx_prior(s, f2, dx);
        sys_prior_innovation(f2, z, CH3(h), dx, z_raw); /* before sys_measure whitens z */
        st = sys_measure(s, f2, z, h, l1, dx, &gated);
    }
    if (st == VPMS_OK) {
        sys_guard_note(s, VPMS_IMU2, gated, z_raw);
    }
    if (st == VPMS_OK && gated) {
        s->ep.health[VPMS_SENSOR_DS].rejected_gate++;
    } else if (st == VPMS_OK) {
        st = sys_apply_update(s, VPMS_IMU2, dx);
    }
    if (st == VPMS_OK && !gated) {
        s->ep.health[VPMS_SENSOR_DS].accepted++;
    } else if (st != VPMS_OK) {
        s->ep.health[VPMS_SENSOR_DS].rejected_range++; /* could not be processed */
        *worst = st;
    }
}
