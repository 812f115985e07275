/* accel_cal.c - six-position accelerometer calibration (see accel_cal.h). */
/* AVR: without temporary expression replacement this file is smaller (measured: 26 B; the
 * calibration and the coefficients are parameter-time code). */
#if defined(__AVR__)
#pragma GCC optimize("no-tree-ter")
#endif
#include "flight/accel_cal.h"

#include <math.h>
#include <string.h>

#include "flight/fxq.h"
#include "flight/units.h"
#include "hal/hal_rom.h"

#define ACAL_LSB_PER_G 4096.0f  /* +-8 g */
#define ACAL_STILL_COUNTS 205   /* 0.05 g from the first sample: the vehicle moved */
#define ACAL_STILL_GYRO 1310    /* 20 deg/s (65.5 counts per deg/s) on any gyro axis: moving */
#define ACAL_ON_AXIS_G 0.8f     /* the asked-for axis must read at least this (tilt < ~37 deg) */
#define ACAL_OFS_MAX 0.5f       /* the parameter ranges */
#define ACAL_SCL_MIN 0.8f
#define ACAL_SCL_MAX 1.2f
#define ACAL_TRIM_MAX 0.3f

/* Axis and sign the specific force points along in each position (body FRD: at rest the
 * accelerometer reads "up"): level -z, left side down +y, right -y, nose down -x, nose up +x,
 * on its back +z. */
static const uint8_t acal_axes[ACAL_POSITIONS] HAL_ROM = {2, 1, 1, 0, 0, 2};
static const int8_t acal_signs[ACAL_POSITIONS] HAL_ROM = {-1, 1, -1, -1, 1, 1};

static __attribute__((noinline)) uint8_t acal_axis(uint8_t k)
{
    return hal_rom_byte(&acal_axes[k]);
}

static __attribute__((noinline)) int8_t acal_sign(uint8_t k)
{
    return (int8_t)hal_rom_byte(&acal_signs[k]);
}

/* v times position k's sign (+-1: a negation, exact) */
static __attribute__((noinline)) float acal_signed(uint8_t k, float v)
{
    return (acal_sign(k) < 0) ? -v : v;
}

static __attribute__((noinline)) void acal_phase(acal_t *a, acal_phase_t p, uint32_t now_us)
{
    a->phase = p;
    a->phase_us = now_us;
    a->n = 0;
    memset(a->sum, 0, sizeof(a->sum));
}

void acal_start(acal_t *a, uint32_t now_us)
{
    memset(a, 0, sizeof(*a));
    a->pos = ACAL_LEVEL;
    acal_phase(a, ACAL_WAITING, now_us);
}

void acal_cancel(acal_t *a)
{
    if (acal_active(a)) {
        a->phase = ACAL_FAILED;
        a->fail = ACAL_FAIL_CANCELLED;
    }
}

bool acal_active(const acal_t *a)
{
    return a->phase == ACAL_WAITING || a->phase == ACAL_SAMPLING;
}

bool acal_in_place(acal_t *a, uint8_t pos, uint32_t now_us)
{
    if (a->phase != ACAL_WAITING || pos != a->pos) {
        return false;
    }
    acal_phase(a, ACAL_SAMPLING, now_us);
    return true;
}

static bool acal_fail(acal_t *a, acal_fail_t why, uint32_t now_us)
{
    acal_phase(a, ACAL_FAILED, now_us);
    a->fail = (uint8_t)why;
    return true;
}

/* Calibrated axis j of the mean of position k (g); out of line: it is used in three places. */
static float __attribute__((noinline)) acal_cal(const acal_t *a, uint8_t k, uint8_t j)
{
    return (a->mean[k][j] - a->ofs[j]) * a->scl[j];
}

/* Squared calibrated length of position k's mean, without axis `skip` (3: all axes). */
static float acal_len2(const acal_t *a, uint8_t k, uint8_t skip)
{
    float sum = 0.0f;
    for (uint8_t j = 0; j < 3; j++) {
        if (j != skip) {
            float v = acal_cal(a, k, j);
            sum += v * v;
        }
    }
    return sum;
}

/* Per axis: offset and scale from the two opposite positions, where the expected on-axis
 * reading is not 1 g but what is left of it after the (calibrated) tilt seen on the other two
 * axes. A few passes converge: the tilt terms are second order. */
static bool __attribute__((noinline)) acal_solve(acal_t *a)
{
    float expect[ACAL_POSITIONS];
    for (uint8_t k = 0; k < ACAL_POSITIONS; k++) {
        expect[k] = acal_signed(k, 1.0f);
    }
    for (uint8_t pass = 0; pass <= ACAL_REFINE; pass++) {
        for (uint8_t i = 0; i < 3; i++) {
            /* positions with axis i up (+) and down (-): x nose up/down, y left/right,
             * z back/level */
            uint8_t kp = (i == 0) ? ACAL_NOSEUP : ((i == 1) ? ACAL_LEFT : ACAL_BACK);
            uint8_t km = (i == 0) ? ACAL_NOSEDOWN : ((i == 1) ? ACAL_RIGHT : ACAL_LEVEL);
            float span = a->mean[kp][i] - a->mean[km][i];
            if (!(span > 0.5f)) {
                return false;
            }
            a->scl[i] = (expect[kp] - expect[km]) / span;
            a->ofs[i] = a->mean[kp][i] - expect[kp] / a->scl[i];
        }
        for (uint8_t k = 0; k < ACAL_POSITIONS; k++) {
            float off = acal_len2(a, k, acal_axis(k));
            expect[k] = acal_signed(k, sqrtf((off < 1.0f) ? 1.0f - off : 0.0f));
        }
    }
    a->worst_g = 0.0f;
    for (uint8_t k = 0; k < ACAL_POSITIONS; k++) {
        float err = fabsf(sqrtf(acal_len2(a, k, 3)) - 1.0f);
        if (err > a->worst_g) {
            a->worst_g = err;
        }
    }
    /* the bounds, per axis (a failed fit's trims are never read: only a success is kept) */
    for (uint8_t i = 0; i < 3; i++) {
        if (i < 2) {
            a->trim[i] = acal_cal(a, ACAL_LEVEL, i);
            if (fabsf(a->trim[i]) > ACAL_TRIM_MAX) {
                return false;
            }
        }
        if (!(!units_abs_above(a->ofs[i], ACAL_OFS_MAX) && a->scl[i] >= ACAL_SCL_MIN &&
              a->scl[i] <= ACAL_SCL_MAX)) {
            return false;
        }
    }
    return true;
}

static __attribute__((noinline)) int16_t acal_abs16(int16_t v)
{
    return (v < 0) ? (int16_t)-v : v;
}

bool acal_update(acal_t *a, const int16_t acc[3], const int16_t gyro[3], uint32_t now_us)
{
    uint32_t elapsed = now_us - a->phase_us;
    if (a->phase == ACAL_WAITING) {
        return (elapsed > ACAL_WAIT_US) ? acal_fail(a, ACAL_FAIL_TIMEOUT, now_us) : false;
    }
    if (a->phase != ACAL_SAMPLING) {
        return false;
    }
    /* sensor FLU -> body FRD: y and z flip (saturated counts stay in range) */
    int16_t b[3] = {acc[0], (int16_t)-acc[1], (int16_t)-acc[2]};
    if (a->n == 0) {
        memcpy(a->first, b, sizeof(a->first));
    }
    for (uint8_t i = 0; i < 3; i++) {
        if (acal_abs16((int16_t)(b[i] - a->first[i])) > ACAL_STILL_COUNTS ||
            acal_abs16(gyro[i]) > ACAL_STILL_GYRO) {
            /* still being put down: the average starts again */
            acal_phase(a, ACAL_SAMPLING, now_us);
            return false;
        }
        a->sum[i] += b[i];
    }
    a->n++;
    if (elapsed < ACAL_SAMPLE_US) {
        return false;
    }
    float *m = a->mean[a->pos];
    float k = 1.0f / ((float)a->n * ACAL_LSB_PER_G);
    for (uint8_t i = 0; i < 3; i++) {
        m[i] = (float)a->sum[i] * k;
    }
    if (acal_signed(a->pos, m[acal_axis(a->pos)]) < ACAL_ON_AXIS_G) {
        return acal_fail(a, ACAL_FAIL_POSITION, now_us);
    }
    if (a->pos + 1u < ACAL_POSITIONS) {
        a->pos++;
        acal_phase(a, ACAL_WAITING, now_us);
        return true;
    }
    if (!acal_solve(a)) {
        return acal_fail(a, ACAL_FAIL_FIT, now_us);
    }
    acal_phase(a, ACAL_SUCCESS, now_us);
    return true;
}

void acal_coeffs(acal_coeffs_t *c, const float ofs[3], const float scl[3], const float trim[2])
{
    for (uint8_t i = 0; i < 3; i++) {
        float t = (i < 2) ? trim[i] : 0.0f;
        float s = (i == 0) ? scl[i] : -scl[i]; /* sensor FLU -> body FRD: y and z flip */
        /* 4096 counts per g = 2^12: counts * Q30 / 2^16 = g * 2^26 */
        c->kq[i] = fxq_from_f_r(s * (4096.0f / ACAL_LSB_PER_G), 30);
        c->cq[i] = fxq_from_f_r(ofs[i] * scl[i] + t, 26);
    }
}

void acal_apply_q(const acal_coeffs_t *c, const int16_t counts[3], int32_t out[3])
{
    for (uint8_t i = 0; i < 3; i++) {
        out[i] = fxq_mul16(c->kq[i], counts[i]) - c->cq[i];
    }
}

/* The m/s^2 copy from the integer form: no float coefficients kept beside the integers (24 B
 * of RAM), within 1e-5 g of the float product (tests/test_fw_attitude.py). */
void acal_apply(const acal_coeffs_t *c, const int16_t counts[3], float out[3])
{
    int32_t q[3];
    acal_apply_q(c, counts, q);
    for (uint8_t i = 0; i < 3; i++) {
        out[i] = fxq_to_f(q[i], 26) * UNITS_G;
    }
}
