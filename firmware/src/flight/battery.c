/* battery.c - voltage filter, low/critical detection, plausibility and ESC compensation
 * (thesis ch. 4). */
/* AVR: the Chaitin-Briggs register allocator gives this file smaller code (measured: 100 B, no
 * cycles lost in the hover). */
#if defined(__AVR__)
#pragma GCC optimize("ira-algorithm=CB")
#endif
#include "flight/battery.h"

#include <string.h>

#include <math.h>

#include "flight/units.h"

#include "flight/fxq.h"

#define BAT_PRESENT_V 1.0f     /* below: no battery (USB power), no warnings */
#define BAT_BAD_TIME_US 100000u /* implausible readings this long: the reading is not a battery */

/* The filter and the states run in integers, on ADC counts Q16: in float they were ~30
 * soft-float operations and a division (~4,000 AVR cycles) on every battery tick. */

void bat_init(bat_t *b)
{
    memset(b, 0, sizeof(*b)); /* every field starts at zero (0.0f is all zero bits) */
}

/* volts times counts per volt, in counts Q16 (out of line: four thresholds) */
static __attribute__((noinline)) int32_t bat_counts_q(float volts, float inv)
{
    return fxq_from_f(volts * inv, BAT_Q);
}

/* Once per parameter change, but on the tick that rebuilds every cache (the busiest one): one
 * division, and the thresholds by multiplications and the exponent trick of fxq_from_f. The
 * parameters' bounds (scale >= 0.001 V, thresholds <= 28 V) keep every count below 2^15. */
void bat_config_q(bat_config_q_t *q, const bat_config_t *cfg)
{
    float inv = (cfg->scale > 0.0f) ? 1.0f / cfg->scale : 0.0f;
    q->scale = cfg->scale;
    q->present = bat_counts_q(BAT_PRESENT_V, inv);
    q->low = bat_counts_q(cfg->low_v, inv);
    q->crit = bat_counts_q(cfg->crit_v, inv);
    q->hyst = bat_counts_q(cfg->hyst_v, inv);
    q->time_us = (uint32_t)(cfg->time_s * 1e6f);
    /* rc = 1 / (2 pi lpf) in us: 1e6 / (2 pi) = 159154.94 */
    q->rc_us = (cfg->lpf_hz > 0.0f) ? (uint32_t)(159154.94f / cfg->lpf_hz) : 1000000000u;
}

/* A debounced threshold with hysteresis: the state flips after `time_us` of contradiction. */
static bool bat_level(bool state, uint32_t *timer, int32_t volts, int32_t thr, int32_t hyst,
                      uint32_t time_us, uint32_t dt_us)
{
    bool contradicted = state ? (volts > thr + hyst) : (volts < thr);
    if (!contradicted) {
        *timer = 0;
        return state;
    }
    *timer += dt_us;
    if (*timer >= time_us) {
        *timer = 0;
        return !state;
    }
    return state;
}

/* dt / (rc + dt) in Q15, the exact first-order step; cached for the last dt. */
static int16_t bat_k(bat_t *b, const bat_config_q_t *cfg, uint32_t dt_us)
{
    if (dt_us != b->k_dt_us) {
        b->k_dt_us = dt_us;
        uint32_t d = (dt_us > 100000u) ? 100000u : dt_us; /* d << 15 fits 32 bits */
        uint32_t k = ((d << 15) + (cfg->rc_us + d) / 2u) / (cfg->rc_us + d);
        b->k = (int16_t)((k > 32767u) ? 32767u : k);
    }
    return b->k;
}

void bat_update(bat_t *b, uint16_t counts, bool armed, const bat_config_q_t *cfg,
                uint32_t dt_us)
{
    int32_t v = (int32_t)((uint32_t)counts << BAT_Q);
    if (!b->valid) {
        b->volts_q = v; /* (the float copy follows below: a first reading is never suspect) */
        b->valid = true;
    }
    if (!armed) {
        b->implausible = false;
        b->bad_timer = 0;
    } else if (!b->implausible && b->volts_q > cfg->present) {
        /* below half or above 1.5 times the filtered voltage (both < 2^28: no overflow) */
        bool bad = 2 * v < b->volts_q || 2 * v > 3 * b->volts_q;
        b->bad_timer = bad ? b->bad_timer + dt_us : 0u;
        if (b->bad_timer >= BAT_BAD_TIME_US) {
            b->implausible = true;
        }
        if (bad) {
            return; /* never filter a suspect reading in */
        }
    }
    if (b->implausible) {
        return; /* hold the last plausible value */
    }
    if (dt_us != 0u) {
        /* Q16 * Q15 / 2^16, rounded: the state settles on the reading to within a unit */
        b->volts_q += fxq_mul16_r(v - b->volts_q, bat_k(b, cfg, dt_us)) * 2;
    }
    b->volts = fxq_to_f(b->volts_q, BAT_Q) * cfg->scale;

    int32_t x = b->volts_q;
    b->under_low = x > cfg->present && x < cfg->low;
    if (!(x > cfg->present)) {
        b->low = b->crit = false; /* no battery (USB power): no warning */
        b->low_timer = b->crit_timer = 0;
        return;
    }
    b->low = bat_level(b->low, &b->low_timer, x, cfg->low, cfg->hyst, cfg->time_us, dt_us);
    bool crit = bat_level(b->crit, &b->crit_timer, x, cfg->crit, cfg->hyst, cfg->time_us, dt_us);
    /* In flight a critical battery stays critical: the landing it started is committed. */
    b->crit = crit || (armed && b->crit);
}

#define BAT_INF_BITS 0x7F800000u /* float bits at or above: infinite, NaN or negative */

float bat_comp_gain(float volts, float v_ref, float v_min, float v_max, float taper)
{
    if (!(volts > 0.0f) || !(v_max > v_min)) {
        return 1.0f;
    }
    float edge = units_clampf(volts, v_min, v_max);
    float g = units_clampf(v_ref / edge, 1.0f, 1.5f);
    float beyond = fabsf(volts - edge); /* how far outside [v_min, v_max] (exact) */
    if (units_bits(beyond) == 0u) { /* inside the band (beyond is |.|: never -0 or < 0) */
        return g;
    }
    if (!(taper > 0.0f) || beyond >= taper) {
        return 1.0f;
    }
    return g + (1.0f - g) * (beyond / taper);
}

float bat_gain_step(const bat_t *b, float gain_now, float target, float fade_s, float dt)
{
    if (!b->implausible) {
        return target;
    }
    if (!(fade_s > dt)) {
        return 1.0f;
    }
    /* Linear to 1 over fade_s from the largest gain allowed (1.5): at most 0.5 per fade_s. */
    float step = 0.5f * dt / fade_s;
    if (gain_now > 1.0f + step) {
        return gain_now - step;
    }
    if (gain_now < 1.0f - step) {
        return gain_now + step;
    }
    return 1.0f;
}

float bat_compensate(float pulse_us, float idle_us, float gain)
{
    if (pulse_us <= idle_us) {
        return pulse_us;
    }
    return idle_us + (pulse_us - idle_us) * gain;
}

uint16_t bat_comp_gain_q14(float gain)
{
    /* On the bits: gain in [1, 1.5] is (1 + m / 2^23), so gain * 2^14 + 0.5 truncated is
     * 2^14 + (m + 2^8) / 2^9, exactly what the float operations gave. */
    uint32_t u = units_bits(gain);
    if (u < 0x3F800000u || u > BAT_INF_BITS) { /* below 1, negative, NaN */
        return BAT_GAIN_Q14_ONE;
    }
    if (u >= 0x3FC00000u) {
        return BAT_GAIN_Q14_ONE * 3u / 2u;
    }
    return (uint16_t)(BAT_GAIN_Q14_ONE + (uint16_t)(((u & 0x7FFFFFu) + 256u) >> 9));
}

int32_t bat_compensate_q(int32_t pulse, int32_t idle, uint16_t gain_q14)
{
    if (pulse <= idle) {
        return pulse;
    }
    /* (2000 - 1000) us in 1/16 us times 1.5 in Q14: 16000 * 24576 < 2^29. A 16 x 16 bit
     * product, and the shift by 14 as the high word of 4 d g + 2^15: the 4 on the 16-bit d
     * (d < 2^14), before the product (a 32-bit shift is a loop on the AVR). */
    int32_t d = pulse - idle;
    uint16_t d16 = (uint16_t)((d > 16383) ? 16383 : d); /* pulses end at 2000 us: d <= 16000 */
    union {
        uint32_t w;
        uint16_t h[2]; /* little-endian: h[1] is the high word */
    } p;
    p.w = (uint32_t)(uint16_t)(d16 * 4u) * gain_q14 + 32768u; /* < 2^32 for any gain */
    return idle + (int32_t)p.h[1];
}
