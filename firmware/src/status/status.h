/* status.h - what the vehicle shows of itself: the sensor bits ground stations read
 * (SYS_STATUS) and the LED's blink codes, from the core state once per tick. */
#ifndef STATUS_H
#define STATUS_H

#include <stdbool.h>
#include <stdint.h>

#include "fc.h"

/* LED time runs over a 3 s cycle, a multiple of every pattern's period. */
enum { STATUS_LED_CYCLE_MS = 3000 };

/* LED pattern of a state at a time: the blink codes in one place. */
bool status_led_pattern(fc_led_state_t state, uint16_t ms);
/* Sensor present/enabled/health bits, the LED state and the LED itself (rc_ok: this tick's
 * receiver verdict). */
void status_update(bool rc_ok);

#endif
