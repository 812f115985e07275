/* rc_map.c - receiver endpoint/centre calibration and reversal (see rc_map.h). */
#include "rx/rc_map.h"

#include "rx/rx.h"

/* Q8 slope mapping an input span onto an output span, rounded away from zero so the measured
 * ends reach 1000/2000 us (then clamped exactly there). Spans are >= 50 us by the parameter
 * ranges: slopes stay below 20 * 256. */
static int16_t rcmap_slope(int32_t out_span, int16_t in_span)
{
    int16_t in = (in_span < 1) ? 1 : in_span;
    return (int16_t)((out_span * 256L + in - 1) / in);
}

void rcmap_build(rcmap_t *m, const float p[RCMAP_PARAMS])
{
    int16_t v[RCMAP_PARAMS]; /* whole microseconds (integer parameters) */
    for (uint8_t i = 0; i < RCMAP_PARAMS; i++) {
        v[i] = (int16_t)(p[i] + 0.5f);
    }
    /* parameter triples: roll, pitch, yaw */
    for (uint8_t i = 0; i < 3; i++) {
        const int16_t *t = &v[i * 3u];
        uint8_t ch = (i == 2u) ? (uint8_t)RC_CH_YAW : i; /* roll 0, pitch 1 */
        m->ctr[ch] = t[1];
        m->k_lo[ch] = rcmap_slope(500, (int16_t)(t[1] - t[0]));
        m->k_hi[ch] = rcmap_slope(500, (int16_t)(t[2] - t[1]));
    }
    m->ctr[RC_CH_THROTTLE] = v[9];
    m->k_hi[RC_CH_THROTTLE] = rcmap_slope(1000, (int16_t)(v[10] - v[9]));
    m->k_lo[RC_CH_THROTTLE] = m->k_hi[RC_CH_THROTTLE];
    m->rev = (uint8_t)(v[11] & 0x0F);
}

uint16_t rcmap_us(const rcmap_t *m, uint8_t ch, uint16_t raw_us)
{
    if (raw_us == 0u || ch >= RCMAP_CHANNELS) {
        return raw_us;
    }
    int16_t d = (int16_t)((int16_t)raw_us - m->ctr[ch]); /* raw <= 2200: fits */
    int32_t out;
    if (ch == RC_CH_THROTTLE) {
        out = 1000L + (((int32_t)d * m->k_hi[ch] + 128L) >> 8);
    } else {
        int16_t k = (d < 0) ? m->k_lo[ch] : m->k_hi[ch];
        /* arithmetic shift of a negative product rounds towards -inf: add half first */
        out = 1500L + (((int32_t)d * k + 128L) >> 8);
    }
    out = (out < 1000L) ? 1000L : ((out > 2000L) ? 2000L : out);
    if (m->rev & (1u << ch)) {
        out = 3000L - out;
    }
    return (uint16_t)out;
}
