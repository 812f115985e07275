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
/* The same in integers: pulses in any fixed unit, gain in Q14 (16384 = 1, what
 * bat_comp_gain_q14 gives), rounded to the nearest unit. */
enum { BAT_GAIN_Q14_ONE = 16384 };
uint16_t bat_comp_gain_q14(float gain);
int32_t bat_compensate_q(int32_t pulse, int32_t idle, uint16_t gain_q14);

#endif
