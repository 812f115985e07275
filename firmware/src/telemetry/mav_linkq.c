/* mav_linkq.c - sliding-window receive loss from per-sender sequence gaps. */
#include "telemetry/mav_linkq.h"

#include <string.h>

typedef struct {
    uint16_t good, lost, bad;
} mav_linkq_bucket_t;

typedef struct {
    uint8_t sysid, compid, seq;
    bool used;
} mav_linkq_sender_t;

static struct {
    mav_linkq_sender_t senders[MAV_LINKQ_SENDERS];
    uint8_t next_victim;
    mav_linkq_bucket_t b[MAV_LINKQ_BUCKETS];
    uint8_t cur;
    uint32_t cur_start_us;
    bool started;
} lq;

static uint16_t mav_linkq_sat(uint16_t a, uint16_t b)
{
    uint32_t s = (uint32_t)a + b;
    return (s > 0xFFFFu) ? 0xFFFFu : (uint16_t)s;
}

void mav_linkq_init(void)
{
    memset(&lq, 0, sizeof(lq));
}

/* Moves the window so the current bucket covers now_us; buckets it skips are cleared. */
static mav_linkq_bucket_t *mav_linkq_at(uint32_t now_us)
{
    if (!lq.started) {
        lq.started = true;
        lq.cur_start_us = now_us;
    }
    for (uint8_t i = 0; i < MAV_LINKQ_BUCKETS &&
                        (uint32_t)(now_us - lq.cur_start_us) >= MAV_LINKQ_BUCKET_US;
         i++) {
        lq.cur = (uint8_t)((lq.cur + 1u) % MAV_LINKQ_BUCKETS);
        memset(&lq.b[lq.cur], 0, sizeof(lq.b[0]));
        lq.cur_start_us += MAV_LINKQ_BUCKET_US;
    }
    if ((uint32_t)(now_us - lq.cur_start_us) >= MAV_LINKQ_BUCKET_US) {
        lq.cur_start_us = now_us; /* a long silence: the whole window is already clear */
    }
    return &lq.b[lq.cur];
}

void mav_linkq_frame(uint8_t sysid, uint8_t compid, uint8_t seq, uint32_t now_us)
{
    mav_linkq_bucket_t *b = mav_linkq_at(now_us);
    b->good = mav_linkq_sat(b->good, 1);
    mav_linkq_sender_t *s = NULL;
    mav_linkq_sender_t *unused = NULL; /* the first free slot, for a new sender */
    for (uint8_t i = 0; i < MAV_LINKQ_SENDERS; i++) {
        mav_linkq_sender_t *q = &lq.senders[i];
        if (!q->used) {
            if (unused == NULL) {
                unused = q;
            }
        } else if (q->sysid == sysid && q->compid == compid) {
            s = q;
            break;
        }
    }
    if (s != NULL) {
        uint8_t gap = (uint8_t)(seq - s->seq - 1u);
        if (gap < 128u) { /* a larger gap is a restarted sender, not 200 lost frames */
            b->lost = mav_linkq_sat(b->lost, gap);
        }
    } else {
        s = unused;
        if (s == NULL) {
            s = &lq.senders[lq.next_victim];
            lq.next_victim = (uint8_t)((lq.next_victim + 1u) % MAV_LINKQ_SENDERS);
        }
        s->used = true;
        s->sysid = sysid;
        s->compid = compid;
    }
    s->seq = seq;
}

void mav_linkq_error(uint32_t now_us)
{
    mav_linkq_bucket_t *b = mav_linkq_at(now_us);
    b->bad = mav_linkq_sat(b->bad, 1);
}

static void mav_linkq_sum(uint32_t now_us, uint32_t *good, uint32_t *lost, uint32_t *bad)
{
    (void)mav_linkq_at(now_us);
    *good = *lost = *bad = 0;
    for (uint8_t i = 0; i < MAV_LINKQ_BUCKETS; i++) {
        *good += lq.b[i].good;
        *lost += lq.b[i].lost;
        *bad += lq.b[i].bad;
    }
}

uint16_t mav_linkq_drop_permyriad(uint32_t now_us, uint16_t *lost_out)
{
    uint32_t good, lost, bad;
    mav_linkq_sum(now_us, &good, &lost, &bad);
    *lost_out = (lost > 0xFFFFu) ? 0xFFFFu : (uint16_t)lost;
    uint32_t all = good + lost + bad;
    uint32_t worse = lost + bad;
    while (all > 400000u) { /* keeps worse * 10000 inside 32 bits */
        all >>= 1;
        worse >>= 1;
    }
    return (all == 0u) ? 0u : (uint16_t)((worse * 10000u) / all);
}
