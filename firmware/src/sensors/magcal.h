/* magcal.h - on-board magnetometer calibration: hard iron b and symmetric soft iron W such that
 * m_cal = W (m_raw - b) lies on a sphere (the thesis's Eq. 5.9 with W symmetric).
 *
 * No sample buffer: each accepted sample adds its row of the algebraic ellipsoid fit
 *   x^2 + y^2 + z^2 = p0 (x^2 + y^2 - 2 z^2) + p1 (x^2 + z^2 - 2 y^2) + 2 p2 xy + 2 p3 xz
 *                     + 2 p4 yz + 2 p5 x + 2 p6 y + 2 p7 z + p8
 * (a general quadric with the trace of its quadratic part fixed) to the 9x9 normal equations
 * (packed, 45 + 9 floats + the sum of d^2 for the residual), in coordinates centred on a fixed
 * point and scaled by 1/512 so float32 keeps the precision (compared with the host's float64
 * fit on the same samples in tests/test_magcal_onboard.py). The solve runs once, when the coverage is complete, as a
 * sequence of short steps (one per call; measured in simavr at most ~16,000 AVR cycles each:
 * taking a sample 4,800, each third of its rows 3,600, an LDL^T column up to 12,900, the
 * substitutions 10,600 and 13,700, the centre 11,300, a rotation 7,400, the finish 15,800), so
 * no loop tick overruns: LDL^T factorisation column by column, substitution, the centre, a Jacobi
 * eigen-decomposition of the 3x3 quadric (one rotation per step), and W = its square root,
 * normalised to det W = 1 (the field's scale is not observable from the shape; the strength
 * goes into `field`).
 *
 * Coverage: 80 equal-area sectors (10 bands of equal height in z times 8 octants of azimuth)
 * of the sample's direction from the running centre of its bounding box. A sample is taken
 * only when it is at least `min_dist` from the last one taken and its sector holds fewer than
 * MAGCAL_SECTOR_CAP, so a board held still or one region turned over and over does not weigh
 * more than the rest.
 */
#ifndef MAGCAL_H
#define MAGCAL_H

#include <stdbool.h>
#include <stdint.h>

enum {
    MAGCAL_SECTORS = 80,
    MAGCAL_MASK_BYTES = 10,
    MAGCAL_SECTOR_CAP = 12,
    MAGCAL_DONE_SECTORS = 68, /* 85 % of the sphere */
    MAGCAL_MIN_SAMPLES = 300,
    MAGCAL_NM = 45,           /* packed lower triangle of the 9x9 normal matrix */
    MAGCAL_JACOBI_ROTATIONS = 18
};

typedef enum {
    MAGCAL_IDLE = 0,
    MAGCAL_COLLECTING = 1,
    MAGCAL_SOLVING = 2,
    MAGCAL_SUCCESS = 3,
    MAGCAL_FAILED = 4
} magcal_state_t;

/* Why a fit was refused; the numbers are MAVLink's MAG_CAL_STATUS failures where one exists. */
typedef enum {
    MAGCAL_FAIL_NONE = 0,
    MAGCAL_FAIL_SINGULAR = 5,   /* MAG_CAL_FAILED: not an ellipsoid (coverage, bad data) */
    MAGCAL_FAIL_RADIUS = 7,     /* field strength outside 150..950 mG */
    MAGCAL_FAIL_OFFSETS = 8,    /* an offset beyond 1800 mG */
    MAGCAL_FAIL_MATRIX = 9,     /* soft-iron diagonal outside 0.2..5 or off-diagonal beyond 1 */
    MAGCAL_FAIL_RESIDUALS = 10  /* RMS residual above MAGCAL_FITNESS_MAX */
} magcal_fail_t;

typedef struct {
    float ofs[3];   /* mG, body axes */
    float w[6];     /* xx, yy, zz, xy, xz, yz */
    float field;    /* mG, |m_cal| */
    float fitness;  /* mG, RMS of |m_cal| - field */
} magcal_result_t;

typedef struct {
    uint8_t state;      /* magcal_state_t */
    uint8_t fail;       /* magcal_fail_t */
    uint8_t step;       /* solver progress */
    uint8_t visited;    /* sectors with a sample */
    uint16_t n;         /* samples taken */
    uint16_t offered;   /* samples offered */
    uint8_t sector_n[MAGCAL_SECTORS];
    float c0[3];        /* mG: the centre of the accumulated coordinates */
    float lo[3], hi[3]; /* mG: bounding box of the samples taken (coverage centre) */
    float last[3];      /* mG: last sample taken */
    float dir[3];       /* unit direction of the last sample taken, from the coverage centre */
    float min_dist2;    /* (mG)^2 */
    float nm[MAGCAL_NM];/* normal matrix, then its LDL^T factor in place */
    float rhs[9];
    float p[9];         /* algebraic parameters */
    float phi[9];       /* the row of the sample being added */
    float dsq;          /* its |u|^2 */
    uint8_t pend;       /* 1..3: part of that row to add next; 0: none pending */
    float q[6];         /* the 3x3 quadric being diagonalised: xx yy zz xy xz yz */
    float v[9];         /* its eigenvectors, row-major, columns are vectors */
    float k;            /* |s| of the quadric normalisation */
    float dd;           /* sum of d^2 = |u|^4 */
    float sse;          /* algebraic residual sum of squares */
    magcal_result_t res;
} magcal_t;

/* Fitness above this (mG) fails the fit, as ArduPilot's default COMPASS_CAL_FIT. */
#define MAGCAL_FITNESS_MAX 16.0f

/* Starts collecting around centre c0 [mG] (the present offsets, or zero). */
void magcal_start(magcal_t *c, const float c0[3], float min_dist_mg);
void magcal_cancel(magcal_t *c);
/* Offers one raw sample [mG, body axes]; true when it was taken (its normal-equation rows are
 * then added by the next three magcal_step calls; samples offered meanwhile are not taken). */
bool magcal_add(magcal_t *c, const float m[3]);
/* One bounded piece of work (call once per loop tick while COLLECTING or SOLVING): a third of
 * a pending sample's rows, or a step of the solve, which starts once the coverage and count
 * are complete. True when the solve has finished (SUCCESS or FAILED). */
bool magcal_step(magcal_t *c);
/* 0..100: the lesser of the sector and sample-count progress. */
uint8_t magcal_completion(const magcal_t *c);
/* The 80 sector bits as MAG_CAL_PROGRESS.completion_mask wants them. */
void magcal_mask(const magcal_t *c, uint8_t mask[MAGCAL_MASK_BYTES]);
/* Sector index 0..79 of a direction vector (need not be unit length). */
uint8_t magcal_sector(const float u[3]);

#endif
