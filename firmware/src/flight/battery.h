/* battery.h - battery voltage filter, low-battery detection, ESC compensation. */
#ifndef BATTERY_H
#define BATTERY_H

#include <stdbool.h>
#include <stdint.h>

typedef struct {
    float volts;        /* low-pass filtered */
    bool valid;         /* has been initialised from a sample */
    bool low;           /* below the low threshold for a while (debounced) */
    float low_timer;    /* s spent below the threshold */
} bat_t;

void bat_init(bat_t *b);
/* counts: raw ADC; scale: V per count; lpf_hz: filter cut-off; low_v: warning threshold. */
void bat_update(bat_t *b, uint16_t counts, float scale, float lpf_hz, float low_v, float dt);
/* Gain applied to the part of each pulse above idle: v_ref / volts inside [v_min, v_max],
 * 1 outside (no battery, USB power, implausible reading). Bounded to [1, 1.5]. */
float bat_comp_gain(float volts, float v_ref, float v_min, float v_max);
float bat_compensate(float pulse_us, float idle_us, float gain);

#endif
