/* battery.c - voltage filter, low/critical detection, plausibility and ESC compensation
 * (thesis ch. 4). */
#include "flight/battery.h"

#include <math.h>

#include "flight/units.h"

#define BAT_PRESENT_V 1.0f   /* below: no battery (USB power), no warnings */
#define BAT_BAD_TIME_S 0.1f  /* implausible readings this long: the reading is not a battery */

void bat_init(bat_t *b)
{
    b->volts = b->raw = 0.0f;
    b->valid = false;
    b->low = b->crit = b->implausible = b->under_low = false;
    b->low_timer = b->crit_timer = b->bad_timer = 0.0f;
}

/* A debounced threshold with hysteresis: the state flips after `time_s` of contradiction. */
static bool bat_level(bool state, float *timer, float volts, float thr, float hyst,
                      float time_s, float dt)
{
    bool contradicted = state ? (volts > thr + hyst) : (volts < thr);
    if (!contradicted) {
        *timer = 0.0f;
        return state;
    }
    *timer += dt;
    if (*timer >= time_s) {
        *timer = 0.0f;
        return !state;
    }
    return state;
}

void bat_update(bat_t *b, uint16_t counts, bool armed, const bat_config_t *cfg, float dt)
{
    float v = (float)counts * cfg->scale;
    b->raw = v;
    if (!b->valid) {
        b->volts = v;
        b->valid = true;
    }
    if (!armed) {
        b->implausible = false;
        b->bad_timer = 0.0f;
    } else if (!b->implausible && b->volts > BAT_PRESENT_V) {
        bool bad = v < 0.5f * b->volts || v > 1.5f * b->volts;
        b->bad_timer = bad ? b->bad_timer + dt : 0.0f;
        if (b->bad_timer >= BAT_BAD_TIME_S) {
            b->implausible = true;
        }
        if (bad) {
            return; /* never filter a suspect reading in */
        }
    }
    if (b->implausible) {
        return; /* hold the last plausible value */
    }
    float w = 2.0f * UNITS_PI * cfg->lpf_hz * dt;
    b->volts += (w / (1.0f + w)) * (v - b->volts); /* dt / (RC + dt), one division */

    b->under_low = b->volts > BAT_PRESENT_V && b->volts < cfg->low_v;
    if (!(b->volts > BAT_PRESENT_V)) {
        b->low = b->crit = false; /* no battery (USB power): no warning */
        b->low_timer = b->crit_timer = 0.0f;
        return;
    }
    b->low = bat_level(b->low, &b->low_timer, b->volts, cfg->low_v, cfg->hyst_v, cfg->time_s,
                       dt);
    bool crit = bat_level(b->crit, &b->crit_timer, b->volts, cfg->crit_v, cfg->hyst_v,
                          cfg->time_s, dt);
    /* In flight a critical battery stays critical: the landing it started is committed. */
    b->crit = crit || (armed && b->crit);
}

float bat_comp_gain(float volts, float v_ref, float v_min, float v_max, float taper)
{
    if (!(volts > 0.0f) || !(v_max > v_min)) {
        return 1.0f;
    }
    float edge = (volts < v_min) ? v_min : (volts > v_max) ? v_max : volts;
    float g = v_ref / edge;
    g = (g < 1.0f) ? 1.0f : (g > 1.5f) ? 1.5f : g;
    float beyond = (volts < v_min) ? v_min - volts : (volts > v_max) ? volts - v_max : 0.0f;
    if (beyond <= 0.0f) {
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
    if (!(gain >= 1.0f)) {
        return BAT_GAIN_Q14_ONE;
    }
    if (gain > 1.5f) {
        gain = 1.5f;
    }
    return (uint16_t)(gain * (float)BAT_GAIN_Q14_ONE + 0.5f);
}

int32_t bat_compensate_q(int32_t pulse, int32_t idle, uint16_t gain_q14)
{
    if (pulse <= idle) {
        return pulse;
    }
    /* (2000 - 1000) us in 1/16 us times 1.5 in Q14: 16000 * 24576 < 2^29. A 16 x 16 bit
     * product, and the shift by 14 as 2 left then the high word (a 14-step loop otherwise). */
    int32_t d = pulse - idle;
    uint16_t d16 = (uint16_t)((d > 16383) ? 16383 : d); /* pulses end at 2000 us: d <= 16000 */
    union {
        uint32_t w;
        uint16_t h[2]; /* little-endian: h[1] is the high word */
    } p;
    p.w = (((uint32_t)d16 * gain_q14) + (BAT_GAIN_Q14_ONE / 2)) << 2;
    return idle + (int32_t)p.h[1];
}
