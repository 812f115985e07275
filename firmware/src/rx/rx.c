/* rx.c - pulse-width decoding from pin-change edges. */
#include "rx/rx.h"

#include <string.h>

enum { RC_PIN_MASK = (1u << RC_CHANNELS) - 1u };

void rc_init(rc_t *rc)
{
    memset(rc, 0, sizeof(*rc));
}

void rc_feed(rc_t *rc, uint8_t levels, uint16_t stamp, uint32_t now_us)
{
    levels &= RC_PIN_MASK;
    uint8_t changed = (uint8_t)(levels ^ rc->levels);
    rc->levels = levels;
    /* Only as far as the highest changed pin, with the bit moved along (1 << ch is a loop of
     * shifts on the AVR): an edge is one pin. */
    uint8_t bit = 1u;
    for (uint8_t ch = 0; changed != 0u; ch++, bit = (uint8_t)(bit << 1)) {
        if (!(changed & bit)) {
            continue;
        }
        changed &= (uint8_t)~bit;
        if (levels & bit) {
            rc->rise_stamp[ch] = stamp;
            rc->rising |= bit;
            continue;
        }
        /* Falling edge: only a pulse whose rise we saw counts (the first edge after boot may
         * be a falling one). The 16-bit difference survives one timer wrap (32.7 ms). */
        if (!(rc->rising & bit)) {
            continue;
        }
        rc->rising &= (uint8_t)~bit;
        uint16_t width = (uint16_t)((uint16_t)(stamp - rc->rise_stamp[ch]) / 2u);
        if (width < RC_MIN_US || width > RC_MAX_US) {
            rc->glitches++;
            continue;
        }
        rc->width_us[ch] = width;
        rc->last_valid_us[ch] = now_us;
        rc->seen[ch] = true;
        rc->updated |= bit;
        rc->pulses++;
    }
}

bool rc_fresh(const rc_t *rc, uint8_t ch, uint32_t now_us, uint32_t timeout_us)
{
    if (ch >= RC_CHANNELS || !rc->seen[ch]) {
        return false;
    }
    return (uint32_t)(now_us - rc->last_valid_us[ch]) <= timeout_us;
}

bool rc_sticks_fresh(const rc_t *rc, uint32_t now_us, uint32_t timeout_us)
{
    for (uint8_t ch = 0; ch < RC_CH_AUX; ch++) {
        if (!rc_fresh(rc, ch, now_us, timeout_us)) {
            return false;
        }
    }
    return true;
}
