/* compass.c - magnetometer calibration, heading and on-board calibration for the flight core. */
/* AVR: without -fexpensive-optimizations this file is smaller (measured: 16 B; the hover
 * unchanged). */
#if defined(__AVR__)
#pragma GCC optimize("no-expensive-optimizations")
#endif
#include "sensors/compass.h"

#include <string.h>

#include "config/param.h"
#include "flight/fxq.h"
#include "hal/hal_rom.h"

/* AK8963 16-bit: 0.15 uT = 1.5 mG per count. */
#define COMPASS_MG_PER_LSB 1.5f
/* AK8963 continuous mode 2: 100 Hz samples. */
#define COMPASS_PERIOD_S 0.01f
/* Samples closer than this to the last one taken add little to a calibration. */
#define COMPASS_CAL_MIN_DIST_MG 20.0f

/* The MAG_* parameters moved: the integer matrix is folded again at the next sample (from
 * param_values, which the check below has just seen unchanged since), the heading reconfigured.
 * Out of line: the check that nothing moved, every tick, saves no registers. */
static void __attribute__((noinline)) compass_reload(compass_t *c)
{
    const float *p = param_values;
    c->q_built = false; /* compass_sample folds them into its matrix again */
    bool was = c->use;
    c->use = hdg_configure(&c->hcfg, p[P_MAG_FIELD], p[P_MAG_FIELD_WIN], p[P_MAG_TAU],
                           p[P_MAG_DECL], COMPASS_PERIOD_S);
    if (c->use && !was) {
        hdg_reset(&c->hdg); /* newly calibrated: take the heading outright */
    }
}

void compass_refresh(compass_t *c)
{
    if (param_cache_stale(&c->cache, false)) {
        compass_reload(c);
    }
}

void compass_init(compass_t *c)
{
    memset(c, 0, sizeof(*c));
    hdg_reset(&c->hdg);
    compass_refresh(c);
}

/* The calibration folded with the axis map and the factory sensitivity into one integer matrix:
 * cal = W (S counts - ofs) = (W S) counts - W ofs, S taking AK8963 axes to body axes
 * (x_b = y_m, y_b = -x_m, z_b = z_m) with ASA and 1.5 mG per count. Rebuilt when a parameter
 * changed (compass_refresh). */
/* The calibration's parameters: MAG_OFS_X..Z, then W's diagonal and XY, XZ, YZ. In program
 * memory, read by index (no copy of the values). */
static const uint8_t compass_ids[9] HAL_ROM = {P_MAG_OFS_X, P_MAG_OFS_Y, P_MAG_OFS_Z,
                                               P_MAG_SI_XX, P_MAG_SI_YY, P_MAG_SI_ZZ,
                                               P_MAG_SI_XY, P_MAG_SI_XZ, P_MAG_SI_YZ};
typedef char compass_ids_fit[(PARAM_COUNT <= 256) ? 1 : -1];

static float compass_p(uint8_t k)
{
    return param_values[hal_rom_byte(&compass_ids[k])];
}

/* W's element (i, j): the diagonal, then XY, XZ, YZ (i + j + 2). */
static float compass_w(uint8_t i, uint8_t j)
{
    return compass_p((uint8_t)(3u + ((i == j) ? i : (uint8_t)(i + j + 2u))));
}

static void compass_build_q(compass_t *c, const mpu_t *m)
{
    for (uint8_t i = 0; i < 3; i++) {
        /* S: counts j feeds body axis 1, 0, 2 (x_b = y_m, y_b = -x_m, z_b = z_m) */
        for (uint8_t j = 0; j < 3; j++) {
            float s = m->mag_asa[j] * COMPASS_MG_PER_LSB;
            uint8_t body = (j < 2u) ? (uint8_t)(1u - j) : 2u;
            c->mq[3 * i + j] = fxq_coef(compass_w(i, body) * ((j == 0u) ? -s : s), 13);
        }
        /* (0 + a is a, but for a zero's sign, which the conversion drops) */
        float o = 0.0f;
        for (uint8_t b = 0; b < 3; b++) {
            o += compass_w(i, b) * compass_p(b);
        }
        c->oq[i] = fxq_from_f_r(o, 13);
    }
    c->q_built = true;
}

void compass_sample(compass_t *c, const mpu_t *m)
{
    compass_refresh(c);
    if (!c->q_built) {
        compass_build_q(c, m);
    }
    /* beyond +-8191 counts (12 mT) the field window rejects anyway; the sums then stay
     * below 2^31 */
    int16_t k[3];
    for (uint8_t j = 0; j < 3; j++) {
        int16_t v = m->mag[j];
        k[j] = (v > 8191) ? 8191 : ((v < -8191) ? -8191 : v);
    }
    for (uint8_t i = 0; i < 3; i++) {
        const int16_t *r = &c->mq[3 * i];
        c->cal_q[i] = (int32_t)r[0] * k[0] + (int32_t)r[1] * k[1] + (int32_t)r[2] * k[2] - c->oq[i];
    }
    c->fresh = true;
#if FC_ONBOARD_MAGCAL
    if (c->cal_run.state == MAGCAL_COLLECTING) {
        /* AK8963 axes -> body: x_b = y_m, y_b = -x_m, z_b = z_m. */
        c->raw[0] = (float)m->mag[1] * m->mag_asa[1] * COMPASS_MG_PER_LSB;
        c->raw[1] = -(float)m->mag[0] * m->mag_asa[0] * COMPASS_MG_PER_LSB;
        c->raw[2] = (float)m->mag[2] * m->mag_asa[2] * COMPASS_MG_PER_LSB;
        (void)magcal_add(&c->cal_run, c->raw);
    }
#endif
}

float compass_cal_mg(const compass_t *c, uint8_t i)
{
    return fxq_to_f(c->cal_q[i], 13);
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
    c->healthy = hdg_update_q(&c->hdg, a, c->cal_q, &c->hcfg);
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
    const float ofs[3] = {compass_p(0), compass_p(1), compass_p(2)};
    magcal_start(&c->cal_run, ofs, COMPASS_CAL_MIN_DIST_MG);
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
