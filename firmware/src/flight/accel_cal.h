/* accel_cal.h - six-position accelerometer calibration and its correction (pure C, time in).
 *
 * The sequence (ArduPilot's, so ground stations guide it): level, left side down, right side
 * down, nose down, nose up, on its back. In each the ground station says when the vehicle is in
 * place; the board then averages ACAL_SAMPLE_US of still readings. From the six means it solves,
 * per axis, an offset and a scale that make the two opposite readings +1 g and -1 g, refined a
 * few times for the placement tilt seen on the other two axes (a hand-placed vehicle is a few
 * degrees off), and the level position gives the level trims. No sample buffer: one running sum.
 *
 * The correction applied every tick is one multiply and one subtract per axis:
 * a_body = counts * k - c, with k and c folded from offset, scale and level trim (acal_coeffs).
 */
#ifndef ACCEL_CAL_H
#define ACCEL_CAL_H

#include <stdbool.h>
#include <stdint.h>

enum {
    ACAL_POSITIONS = 6,
    ACAL_SAMPLE_US = 1000000,  /* averaging time per position */
    ACAL_WAIT_US = 60000000,   /* the ground station must answer within this */
    ACAL_REFINE = 4            /* tilt-refinement passes */
};

/* Position numbers as MAVLink's ACCELCAL_VEHICLE_POS (1-based there, 0-based here). */
typedef enum {
    ACAL_LEVEL = 0,
    ACAL_LEFT = 1,
    ACAL_RIGHT = 2,
    ACAL_NOSEDOWN = 3,
    ACAL_NOSEUP = 4,
    ACAL_BACK = 5
} acal_pos_t;

typedef enum {
    ACAL_IDLE = 0,
    ACAL_WAITING = 1,  /* asked for a position, waiting for "in place" */
    ACAL_SAMPLING = 2,
    ACAL_SUCCESS = 3,
    ACAL_FAILED = 4
} acal_phase_t;

typedef enum {
    ACAL_FAIL_NONE = 0,
    ACAL_FAIL_TIMEOUT = 1,   /* nobody answered the position request */
    ACAL_FAIL_POSITION = 2,  /* the reading does not match the position asked for */
    ACAL_FAIL_FIT = 3,       /* offsets or scales outside the parameter ranges */
    ACAL_FAIL_CANCELLED = 4  /* arming, a new command */
} acal_fail_t;

typedef struct {
    acal_phase_t phase;
    uint8_t pos;            /* acal_pos_t being asked for or sampled */
    uint8_t fail;           /* acal_fail_t */
    uint32_t phase_us;      /* when the present phase started */
    int32_t sum[3];         /* counts, body axes */
    int16_t first[3];
    uint16_t n;
    float mean[ACAL_POSITIONS][3];
    float ofs[3], scl[3];   /* the result, g and factor */
    float trim[2];          /* level trims from the level position, g */
    float worst_g;          /* largest | |a_cal| - 1 g | over the six means */
} acal_t;

typedef struct {
    int32_t kq[3]; /* g per count (sign of the sensor -> body axis included) * 4096, Q30 */
    int32_t cq[3]; /* g, Q26: counts * kq / 2^16 - cq is g Q26 */
} acal_coeffs_t;

void acal_start(acal_t *a, uint32_t now_us);
void acal_cancel(acal_t *a);
bool acal_active(const acal_t *a);
/* The ground station says the vehicle is in position `pos` (0-based); false when the
 * calibration is not waiting for exactly that position. */
bool acal_in_place(acal_t *a, uint8_t pos, uint32_t now_us);
/* One sample: MPU accelerometer and gyro counts (sensor axes). Integer work only until a
 * position's average is taken. Returns true when the phase changed (next position asked,
 * success, failure). */
bool acal_update(acal_t *a, const int16_t acc[3], const int16_t gyro[3], uint32_t now_us);

/* Folds offsets (g), scales and level trims (g, x/y) into per-axis coefficients. */
void acal_coeffs(acal_coeffs_t *c, const float ofs[3], const float scl[3], const float trim[2]);
/* MPU counts (sensor axes FLU, +-8 g) -> calibrated, trimmed specific force in body FRD,
 * m/s^2. */
void acal_apply(const acal_coeffs_t *c, const int16_t counts[3], float out[3]);
/* The same in g Q26 (counts at 4096 = 2^12 per g times a Q30 factor / 2^16: two 16-bit
 * multiplications an axis): what the attitude filter's correction takes. */
void acal_apply_q(const acal_coeffs_t *c, const int16_t counts[3], int32_t out[3]);

#endif
