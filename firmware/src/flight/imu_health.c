/* imu_health.c - failure rate, frozen and implausible IMU data, latched faults. */
/* AVR: no temporary-expression replacement gives this file smaller code (measured: 34 B, no
 * cycles lost in the hover). */
#if defined(__AVR__)
#pragma GCC optimize("no-tree-ter")
#endif
#include "flight/imu_health.h"

#include <string.h>

void imuh_init(imuh_t *h, uint32_t now_us)
{
    memset(h, 0, sizeof(*h));
    h->last_good_us = now_us; /* the LOST timer runs from boot */
}

/* Every axis at a rail (+32767 or -32768): checked only when the first axis is (rare). */
static bool imuh_all_rails(const uint8_t *raw)
{
    for (uint8_t i = 0; i < IMUH_SAMPLE_LEN; i += 2) {
        if (i == 6) {
            continue; /* temperature */
        }
        bool top = raw[i] == 0x7F && raw[i + 1] == 0xFF;
        bool bottom = raw[i] == 0x80 && raw[i + 1] == 0x00;
        if (!top && !bottom) {
            return false;
        }
    }
    return true;
}

/* One pass over the sample: compared with the previous one (frozen), copied, and tested for
 * all zero (a chip that reset: data registers read 0), all ones (nobody drives the bus) or every
 * axis at a rail. The temperature word is left out of the zero test (it may sit anywhere). */
static imuh_cause_t imuh_check(imuh_t *h, const uint8_t *raw)
{
    uint8_t diff = 0, or_data = 0, and_all = 0xFF;
    uint8_t *last = h->last;
    for (uint8_t i = 0; i < IMUH_SAMPLE_LEN; i++) { /* branch-free: ~20 AVR cycles a byte */
        uint8_t b = raw[i];
        diff |= (uint8_t)(b ^ last[i]);
        last[i] = b;
        and_all &= b;
        or_data |= b;
    }
    if (or_data == (uint8_t)(raw[6] | raw[7]) && (raw[6] | raw[7]) != 0) {
        /* only the temperature has bits: recompute without it */
        or_data = 0;
        for (uint8_t i = 0; i < IMUH_SAMPLE_LEN; i++) {
            or_data |= (i == 6 || i == 7) ? 0u : raw[i];
        }
    }
    bool had_last = h->have_last;
    h->have_last = true;
    if (or_data == 0 || and_all == 0xFF ||
        ((raw[0] == 0x7F || raw[0] == 0x80) && imuh_all_rails(raw))) {
        return IMUH_CAUSE_IMPLAUSIBLE;
    }
    return (had_last && diff == 0) ? IMUH_CAUSE_FROZEN : IMUH_CAUSE_NONE;
}

static void imuh_push(imuh_t *h, bool bad)
{
    if (h->history & (1ul << (IMUH_WINDOW - 1))) {
        h->bad_in_window--; /* the oldest read leaves the window */
    }
    h->history = (h->history << 1) | (bad ? 1ul : 0ul);
    if (bad) {
        h->bad_in_window++;
    }
}

uint8_t imuh_fail_limit(float fail_rate)
{
    float n = fail_rate * (float)IMUH_WINDOW + 0.999f;
    if (!(n >= 1.0f)) {
        return 1u;
    }
    return (n >= (float)IMUH_WINDOW) ? (uint8_t)IMUH_WINDOW : (uint8_t)n;
}

bool imuh_update(imuh_t *h, bool read_ok, const uint8_t *raw, uint32_t now_us, uint8_t fail_limit,
                 uint32_t lost_us)
{
    imuh_cause_t why = read_ok ? imuh_check(h, raw) : IMUH_CAUSE_BUS;
    bool usable = why == IMUH_CAUSE_NONE;
    imuh_push(h, !usable);
    if (usable) {
        h->gap_us = h->have_good ? (uint32_t)(now_us - h->last_good_us) : IMUH_TICK_US;
        h->last_good_us = now_us;
        h->have_good = true;
        if (h->good_run < 0xFFFFu) {
            h->good_run++;
        }
    } else {
        h->frozen += (why == IMUH_CAUSE_FROZEN) ? 1u : 0u;
        h->last_cause = why;
        h->good_run = 0;
    }

    if ((uint32_t)(now_us - h->last_good_us) >= lost_us) {
        h->level = IMUH_LOST;
    } else if (h->bad_in_window >= fail_limit) {
        h->level = IMUH_DEGRADED;
    } else {
        h->level = IMUH_OK;
    }
    if (h->level != IMUH_OK) {
        if (!h->fault || h->level == IMUH_LOST) {
            h->cause = h->last_cause;
        }
        h->fault = true;
        h->rearmed = false; /* whatever a re-initialisation did, it did not cure this */
    } else if (h->fault && h->rearmed && h->good_run >= IMUH_CLEAR_GOOD) {
        h->fault = false;
        h->rearmed = false;
        h->cause = IMUH_CAUSE_NONE;
    }
    return usable;
}

void imuh_rearm(imuh_t *h, uint32_t now_us)
{
    h->history = 0;
    h->bad_in_window = 0;
    h->have_last = false;
    h->have_good = false;
    h->good_run = 0;
    h->last_good_us = now_us; /* the re-initialisation took its time: not silence */
    h->level = IMUH_OK;
    h->rearmed = true;
}

uint8_t imuh_fail_percent(const imuh_t *h)
{
    return (uint8_t)(((uint16_t)h->bad_in_window * 100u) / IMUH_WINDOW);
}
