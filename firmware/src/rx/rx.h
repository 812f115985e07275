/* rx.h - PWM receiver decoder: pin-change edges -> pulse widths per channel (pure C).
 *
 * The ISR only stamps (pin levels, timer) pairs; this decoder turns them into widths, so it can be
 * fed recorded or synthetic edge streams in tests exactly as the board feeds it.
 */
#ifndef RX_H
#define RX_H

#include <stdbool.h>
#include <stdint.h>

enum {
    RC_CHANNELS = 5, /* roll, pitch, throttle, yaw, aux on PB0..PB4 */
    RC_CH_ROLL = 0,
    RC_CH_PITCH = 1,
    RC_CH_THROTTLE = 2,
    RC_CH_YAW = 3,
    RC_CH_AUX = 4,
    RC_MIN_US = 900,  /* widths outside [900, 2200] us are glitches */
    RC_MAX_US = 2200
};

typedef struct {
    uint16_t width_us[RC_CHANNELS];      /* last valid width; 0 before the first */
    uint32_t last_valid_us[RC_CHANNELS]; /* now_us of the feed that produced it */
    bool seen[RC_CHANNELS];              /* a valid pulse has ever arrived */
    uint16_t rise_stamp[RC_CHANNELS];
    uint8_t levels;                      /* previous pin levels */
    uint8_t rising;                      /* channels whose rising edge was seen */
    uint8_t updated;                     /* channels with a valid pulse since the reader last
                                          * cleared it (one bit per channel) */
    uint32_t pulses;                     /* valid pulses decoded */
    uint32_t glitches;                   /* widths rejected as out of range */
} rc_t;

void rc_init(rc_t *rc);
/* One captured edge: the pin levels after the change and its 0.5 us timer stamp. now_us is the
 * loop time at which the edge is processed (for freshness). */
void rc_feed(rc_t *rc, uint8_t levels, uint16_t stamp, uint32_t now_us);
/* A valid pulse arrived on ch within timeout_us of now_us. */
bool rc_fresh(const rc_t *rc, uint8_t ch, uint32_t now_us, uint32_t timeout_us);
/* All four stick channels are fresh. */
bool rc_sticks_fresh(const rc_t *rc, uint32_t now_us, uint32_t timeout_us);

#endif
