/* battery.h - battery voltage filter, low/critical detection, plausibility, ESC compensation.
 *
 * low: below BAT_LOW for BAT_TIME (warning); crit: below BAT_CRIT for BAT_TIME (the failsafe
 * lands). Both clear only above their threshold + BAT_HYST for BAT_TIME, so sag under load and
 * recovery at low throttle do not flicker; crit stays latched while armed (the landing is
 * committed). implausible: while armed, a raw reading below half or above 1.5 times the filtered
 * voltage for 0.1 s (a sense lead come off reads 0 V; a real pack cannot halve under load). The
 * filter then holds its last plausible value, and the compensation fades to 1 over BAT_FADE;
 * the flag clears when disarmed.
 */
#ifndef BATTERY_H
#define BATTERY_H

#include <stdbool.h>
#include <stdint.h>

typedef struct {
    float scale;      /* V per ADC count */
    float lpf_hz;     /* filter cut-off */
    float low_v, crit_v, hyst_v; /* thresholds, V */
    float time_s;     /* debounce */
} bat_config_t;

/* What bat_update works with, in integers: voltages as ADC counts Q16 (BAT_Q), times in us;
 * built from a bat_config_t by bat_config_q once per parameter change. */
enum { BAT_Q = 16 };
typedef struct {
    float scale;        /* V per count: the float copy of the filtered voltage */
    int32_t present;    /* counts Q16 of BAT_PRESENT_V: below, no battery */
    int32_t low, crit, hyst;
    uint32_t time_us;   /* debounce */
    uint32_t rc_us;     /* the filter's time constant 1 / (2 pi lpf_hz) */
} bat_config_q_t;

typedef struct {
    float volts;        /* low-pass filtered, V (volts_q * scale) */
    int32_t volts_q;    /* the filter's state, counts Q16 */
    bool valid;         /* has been initialised from a sample */
    bool low;           /* below the low threshold for a while (debounced, hysteresis) */
    bool crit;          /* below the critical threshold for a while */
    bool implausible;   /* the reading cannot be a battery (armed): held, compensation fades */
    bool under_low;     /* a battery is present and the filtered voltage is below low_v now */
    int16_t k;          /* filter step dt / (rc + dt) Q15 for k_dt_us */
    uint32_t k_dt_us;   /* (the loop's battery period is nearly always the same) */
    uint32_t low_timer; /* us the low state has been contradicted */
    uint32_t crit_timer;
    uint32_t bad_timer; /* us of implausible raw readings */
} bat_t;

void bat_init(bat_t *b);
void bat_config_q(bat_config_q_t *q, const bat_config_t *cfg);
/* counts: raw ADC; armed: plausibility is judged in flight only; dt_us: since the last. */
void bat_update(bat_t *b, uint16_t counts, bool armed, const bat_config_q_t *cfg,
                uint32_t dt_us);
/* Gain applied to the part of each pulse above idle: v_ref / volts inside [v_min, v_max],
 * bounded to [1, 1.5], tapering linearly to 1 over `taper` volts beyond each edge of the window
 * (no battery, USB power, an implausible reading: 1). Continuous in volts: no step anywhere. */
float bat_comp_gain(float volts, float v_ref, float v_min, float v_max, float taper);
/* The gain actually applied: follows `target`, except that an implausible reading fades the
 * present gain to 1 over fade_s (linearly, from where it was). */
float bat_gain_step(const bat_t *b, float gain_now, float target, float fade_s, float dt);
float bat_compensate(float pulse_us, float idle_us, float gain);
/* The same in integers: pulses in any fixed unit, gain in Q14 (16384 = 1, what
 * bat_comp_gain_q14 gives), rounded to the nearest unit. */
enum { BAT_GAIN_Q14_ONE = 16384 };
uint16_t bat_comp_gain_q14(float gain);
int32_t bat_compensate_q(int32_t pulse, int32_t idle, uint16_t gain_q14);

#endif
