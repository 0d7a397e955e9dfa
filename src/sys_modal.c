/*
 * The attached modal tracker (vpms_attach_modal, issue 14): caller-owned, fed
 * with the tick's dynamic displacement, solved at the end of vpms_step's tick
 * or in the filter task (vpms_epoch), its last solve copied into each output.
 * vpms_t holds only the pointer (the tracker's ~33 KB would not fit its
 * 64 KiB).
 */
#include <math.h>
#include <string.h>

#include "sys.h"

vpms_status_t vpms_attach_modal(vpms_t *sys, vpms_modal_t *trk)
{
    if (sys == NULL) {
        return VPMS_E_NULL;
    }
    struct vpms_sys *s = sys_priv(sys);
    if (s->magic != SYS_MAGIC || (trk != NULL && !vpms_modal_ready(trk))) {
        return VPMS_E_STATE;
    }
    if (trk != NULL && !(trk->cfg.rate_hz == (double)s->cfg.imu_rate_hz)) {
        return VPMS_E_CONFIG;
    }
    s->modal = trk;
    s->modal_skipped = 0;
    s->modal_seen = 0;
    return VPMS_OK;
}

void sys_modal_feed(struct vpms_sys *s, const double dyn[3], int valid)
{
    if (s->modal == NULL) {
        return;
    }
    if (!valid || vpms_modal_push(s->modal, dyn) != VPMS_OK) {
        s->modal_skipped++;
    }
}

void sys_modal_tick(struct vpms_sys *s, vpms_output_t *out, int inline_solve)
{
    if (s->modal != NULL && inline_solve && vpms_modal_solve_due(s->modal)) {
        (void)vpms_modal_solve(s->modal);
    }
    if (out == NULL) {
        return;
    }
    vpms_modal_output_t *mo = &out->modal;
    if (s->modal == NULL) {
        memset(mo, 0, sizeof *mo);
        for (int i = 0; i < VPMS_MODES; ++i) {
            vpms_modal_brief_t *b = &mo->mode[i];
            b->freq_hz = b->freq_sigma_hz = b->damping = b->damping_sigma = (double)NAN;
            b->trend_per_s = b->projected_damping = (double)NAN;
        }
        return;
    }
    (void)vpms_modal_get_output(s->modal, mo);
    mo->fresh = mo->n_solves != s->modal_seen;
    s->modal_seen = mo->n_solves;
    mo->n_skipped = s->modal_skipped;
}

void sys_modal_epoch(struct vpms_sys *s)
{
    if (s->modal != NULL && vpms_modal_solve_due(s->modal)) {
        (void)vpms_modal_solve(s->modal);
    }
}
