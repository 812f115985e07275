/* battery.c - voltage filter, low warning and ESC compensation (thesis ch. 4). */
#include "flight/battery.h"

#include <math.h>

#include "flight/units.h"

#define BAT_LOW_DEBOUNCE_S 2.0f /* sag during a punch must not trigger the warning */

void bat_init(bat_t *b)
{
    b->volts = 0.0f;
    b->valid = false;
    b->low = false;
    b->low_timer = 0.0f;
}

void bat_update(bat_t *b, uint16_t counts, float scale, float lpf_hz, float low_v, float dt)
{
    float v = (float)counts * scale;
    if (!b->valid) {
        b->volts = v;
        b->valid = true;
    } else {
        float w = 2.0f * UNITS_PI * lpf_hz * dt;
        b->volts += (w / (1.0f + w)) * (v - b->volts); /* dt / (RC + dt), one division */
    }
    /* Below about 1 V there is no battery (USB power): no warning. */
    if (b->volts > 1.0f && b->volts < low_v) {
        b->low_timer += dt;
        if (b->low_timer >= BAT_LOW_DEBOUNCE_S) {
            b->low = true;
        }
    } else {
        b->low_timer = 0.0f;
        b->low = false;
    }
}

float bat_comp_gain(float volts, float v_ref, float v_min, float v_max)
{
    if (!(volts >= v_min && volts <= v_max) || !(volts > 0.0f)) {
        return 1.0f;
    }
    float g = v_ref / volts;
    if (g < 1.0f) {
        g = 1.0f;
    } else if (g > 1.5f) {
        g = 1.5f;
    }
    return g;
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
    /* (2000 - 1000) us in 1/16 us times 1.5 in Q14: 16000 * 24576 < 2^31 */
    return idle + (int32_t)(((pulse - idle) * (int32_t)gain_q14 + (BAT_GAIN_Q14_ONE / 2)) >> 14);
}
