/* rc_map.h - receiver calibration: raw pulse widths -> calibrated stick widths (pure C).
 *
 * A receiver rarely spans exactly 1000..2000 us with its centre at 1500. The stick channels are
 * mapped piecewise-linearly from the measured endpoints and centre (parameters RC_*_MIN/CTR/MAX)
 * onto 1000..1500..2000, the throttle linearly from RC_THR_MIN..RC_THR_MAX onto 1000..2000, then
 * reversed where RC_REV says so. Everything that reads the sticks (setpoints, the arming gesture,
 * the throttle checks) reads the mapped widths; telemetry (RC_CHANNELS) keeps the raw ones, which
 * is what a calibration measures. 16 x 16 -> 32-bit products with Q8 slopes (a byte shift on
 * the AVR): within 1 us between centre and ends, exact at both. The flight core maps a channel
 * only when a new pulse arrived on it.
 */
#ifndef RC_MAP_H
#define RC_MAP_H

#include <stdint.h>

enum {
    RCMAP_CHANNELS = 4, /* roll, pitch, throttle, yaw (rx.h order) */
    RCMAP_PARAMS = 12   /* RC_ROLL_MIN .. RC_REV in the parameter table */
};

typedef struct {
    int16_t k_lo[RCMAP_CHANNELS]; /* output us per input us below the centre, Q8 */
    int16_t k_hi[RCMAP_CHANNELS]; /* above the centre, Q8 (throttle: the one slope) */
    int16_t ctr[RCMAP_CHANNELS];  /* input centre (throttle: input minimum) */
    uint8_t rev;                  /* bit per channel */
} rcmap_t;

/* Coefficients from the twelve parameters in table order: ROLL MIN/CTR/MAX, PITCH MIN/CTR/MAX,
 * YAW MIN/CTR/MAX, THR MIN/MAX, REV (bit 0 roll, 1 pitch, 2 throttle, 3 yaw). */
void rcmap_build(rcmap_t *m, const float p[RCMAP_PARAMS]);
/* Mapped width of channel ch (0..3) in [1000, 2000]; a raw 0 (never seen) stays 0, a channel
 * without calibration (aux) passes through. */
uint16_t rcmap_us(const rcmap_t *m, uint8_t ch, uint16_t raw_us);

#endif
