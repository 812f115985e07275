/* compass.c - magnetometer calibration, heading and on-board calibration for the flight core. */
#include "sensors/compass.h"

#include <string.h>

#include "config/param.h"

/* AK8963 16-bit: 0.15 uT = 1.5 mG per count. */
#define COMPASS_MG_PER_LSB 1.5f
/* AK8963 continuous mode 2: 100 Hz samples. */
#define COMPASS_PERIOD_S 0.01f
/* Samples closer than this to the last one taken add little to a calibration. */
#define COMPASS_CAL_MIN_DIST_MG 20.0f

void compass_refresh(compass_t *c)
{
    if (!param_cache_stale(&c->cache, false)) {
        return;
    }
    const float *p = param_values;
    c->ofs[0] = p[P_MAG_OFS_X];
    c->ofs[1] = p[P_MAG_OFS_Y];
    c->ofs[2] = p[P_MAG_OFS_Z];
    c->w[0] = p[P_MAG_SI_XX];
    c->w[1] = p[P_MAG_SI_YY];
    c->w[2] = p[P_MAG_SI_ZZ];
    c->w[3] = p[P_MAG_SI_XY];
    c->w[4] = p[P_MAG_SI_XZ];
    c->w[5] = p[P_MAG_SI_YZ];
    bool was = c->use;
    c->use = hdg_configure(&c->hcfg, p[P_MAG_FIELD], p[P_MAG_FIELD_WIN], p[P_MAG_TAU],
                           p[P_MAG_DECL], COMPASS_PERIOD_S);
    if (c->use && !was) {
        hdg_reset(&c->hdg); /* newly calibrated: take the heading outright */
    }
}

void compass_init(compass_t *c)
{
    memset(c, 0, sizeof(*c));
    hdg_reset(&c->hdg);
    compass_refresh(c);
}

void compass_sample(compass_t *c, const mpu_t *m)
{
    compass_refresh(c);
    /* AK8963 axes -> body: x_b = y_m, y_b = -x_m, z_b = z_m. */
    c->raw[0] = (float)m->mag[1] * m->mag_asa[1] * COMPASS_MG_PER_LSB;
    c->raw[1] = -(float)m->mag[0] * m->mag_asa[0] * COMPASS_MG_PER_LSB;
    c->raw[2] = (float)m->mag[2] * m->mag_asa[2] * COMPASS_MG_PER_LSB;
    float d0 = c->raw[0] - c->ofs[0], d1 = c->raw[1] - c->ofs[1], d2 = c->raw[2] - c->ofs[2];
    const float *w = c->w;
    c->cal[0] = w[0] * d0 + w[3] * d1 + w[4] * d2;
    c->cal[1] = w[3] * d0 + w[1] * d1 + w[5] * d2;
    c->cal[2] = w[4] * d0 + w[5] * d1 + w[2] * d2;
    c->fresh = true;
#if FC_ONBOARD_MAGCAL
    if (c->cal_run.state == MAGCAL_COLLECTING) {
        (void)magcal_add(&c->cal_run, c->raw);
    }
#endif
}

void compass_heading(compass_t *c, att_t *a)
{
    if (!c->fresh) {
        return;
    }
    c->fresh = false;
    if (!c->use || compass_cal_collecting(c)) {
        return; /* being turned by hand for a calibration: no heading to take from it */
    }
    c->healthy = hdg_update(&c->hdg, a, c->cal, &c->hcfg);
}

void compass_heading_reset(compass_t *c)
{
    hdg_reset(&c->hdg);
}

bool compass_cal_collecting(const compass_t *c)
{
#if FC_ONBOARD_MAGCAL
    return c->cal_run.state == MAGCAL_COLLECTING;
#else
    (void)c;
    return false;
#endif
}

#if FC_ONBOARD_MAGCAL
void compass_tick(compass_t *c)
{
    uint8_t st = c->cal_run.state;
    if (st == MAGCAL_COLLECTING || st == MAGCAL_SOLVING) {
        (void)magcal_step(&c->cal_run);
    }
}

bool compass_cal_start(compass_t *c, bool present, bool autosave)
{
    if (!present) {
        return false;
    }
    compass_refresh(c);
    /* Centred on the present offsets: near the answer when recalibrating, 0 the first time. */
    magcal_start(&c->cal_run, c->ofs, COMPASS_CAL_MIN_DIST_MG);
    c->cal_autosave = autosave;
    return true;
}

void compass_cal_cancel(compass_t *c)
{
    magcal_cancel(&c->cal_run);
}

/* The parameters a calibration writes, in the order of magcal_result_t's values. */
static const uint8_t compass_cal_ids[COMPASS_CAL_PARAMS] = {
    P_MAG_OFS_X, P_MAG_OFS_Y, P_MAG_OFS_Z, P_MAG_SI_XX, P_MAG_SI_YY,
    P_MAG_SI_ZZ, P_MAG_SI_XY, P_MAG_SI_XZ, P_MAG_SI_YZ, P_MAG_FIELD};

uint8_t compass_cal_param(uint8_t i)
{
    return compass_cal_ids[i % COMPASS_CAL_PARAMS];
}

bool compass_cal_apply(compass_t *c)
{
    if (c->cal_run.state != MAGCAL_SUCCESS) {
        return false;
    }
    const magcal_result_t *r = &c->cal_run.res;
    const float values[COMPASS_CAL_PARAMS] = {r->ofs[0], r->ofs[1], r->ofs[2], r->w[0],
                                              r->w[1],   r->w[2],   r->w[3],   r->w[4],
                                              r->w[5],   r->field};
    for (uint8_t i = 0; i < COMPASS_CAL_PARAMS; i++) {
        if (param_check(compass_cal_ids[i], values[i]) != PARAM_OK) {
            return false; /* all or nothing */
        }
    }
    for (uint8_t i = 0; i < COMPASS_CAL_PARAMS; i++) {
        (void)param_set(compass_cal_ids[i], values[i]);
    }
    return true;
}
#else
void compass_tick(compass_t *c)
{
    (void)c;
}

void compass_cal_cancel(compass_t *c)
{
    (void)c;
}
#endif
