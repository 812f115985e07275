/* imu_health.c - failure rate, frozen and implausible IMU data, latched faults. */
#include "flight/imu_health.h"

#include <string.h>

void imuh_init(imuh_t *h, uint32_t now_us)
{
    memset(h, 0, sizeof(*h));
    h->last_good_us = now_us; /* the LOST timer runs from boot */
}

/* All zero (a chip that reset: data registers read 0), all ones (nobody drives the bus) or
 * every axis at a rail: no moving or resting vehicle reads like that. The temperature word is
 * left out of the zero and rail tests (it may legitimately sit anywhere). */
static imuh_cause_t imuh_check_data(const uint8_t *raw)
{
    uint8_t or_all = 0, and_all = 0xFF, rails = 0;
    for (uint8_t i = 0; i < IMUH_SAMPLE_LEN; i += 2) {
        uint8_t hi = raw[i], lo = raw[i + 1];
        and_all &= (uint8_t)(hi & lo);
        if (i == 6) {
            continue; /* temperature */
        }
        or_all |= (uint8_t)(hi | lo);
        if ((hi == 0x7F && lo == 0xFF) || (hi == 0x80 && lo == 0x00)) {
            rails++;
        }
    }
    return (or_all == 0 || and_all == 0xFF || rails == 6) ? IMUH_CAUSE_IMPLAUSIBLE
                                                          : IMUH_CAUSE_NONE;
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

bool imuh_update(imuh_t *h, bool read_ok, const uint8_t *raw, uint32_t now_us, float fail_rate,
                 float lost_s)
{
    imuh_cause_t why = IMUH_CAUSE_BUS;
    if (read_ok) {
        why = imuh_check_data(raw);
        if (why == IMUH_CAUSE_NONE && h->have_last &&
            memcmp(raw, h->last, IMUH_SAMPLE_LEN) == 0) {
            why = IMUH_CAUSE_FROZEN;
        }
        memcpy(h->last, raw, IMUH_SAMPLE_LEN);
        h->have_last = true;
    }
    bool usable = why == IMUH_CAUSE_NONE;
    imuh_push(h, !usable);
    if (usable) {
        h->gap_s = h->have_good ? (float)(uint32_t)(now_us - h->last_good_us) * 1e-6f : 0.004f;
        h->last_good_us = now_us;
        h->have_good = true;
        if (h->good_run < 0xFFFFu) {
            h->good_run++;
        }
    } else {
        h->unusable++;
        h->frozen += (why == IMUH_CAUSE_FROZEN) ? 1u : 0u;
        h->implausible += (why == IMUH_CAUSE_IMPLAUSIBLE) ? 1u : 0u;
        h->last_cause = why;
        h->good_run = 0;
    }

    float silent_s = (float)(uint32_t)(now_us - h->last_good_us) * 1e-6f;
    /* fail_rate * window, rounded up: 0.25 -> 8 of 32 */
    uint8_t limit = (uint8_t)(fail_rate * (float)IMUH_WINDOW + 0.999f);
    if (limit < 1u) {
        limit = 1u;
    }
    if (silent_s >= lost_s) {
        h->level = IMUH_LOST;
    } else if (h->bad_in_window >= limit) {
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
