/* mav_auth.c - the authorisation gate: the commanding sender (MAV_GCS_SYSID) and MAVLink 2
 * signing, verified over several loop ticks.
 *
 * EEPROM (config/eeprom_map.h): the key record (magic, 32 key bytes, CRC16, magic again) and
 * eight timestamp slots written in turn (each 6 timestamp bytes, a counter, a check byte), so
 * one byte is rewritten about every 80 s of signed traffic at most. Every EEPROM write goes
 * through hal_eeprom_try_write, one byte per tick: the loop never waits the 3.4 ms a byte takes.
 */
#include "telemetry/mav_auth.h"

#include <stddef.h>
#include <string.h>

#include "config/eeprom_map.h"
#include "config/param.h"
#include "crypto/sha256.h"
#include "fc.h"
#include "hal/hal.h"
#include "telemetry/mav_config.h"

enum {
    MAV_AUTH_KEY_MAGIC = 0x4B,       /* 'K' */
    MAV_AUTH_SIG_OFS_TS = 1,         /* signature block: link id, timestamp (6), signature (6) */
    MAV_AUTH_SIG_OFS_MAC = 7,
    MAV_AUTH_HDR_LEN = 10
};
#define MAV_AUTH_SAVE_EVERY_US 10000000u     /* timestamp persisted at most every 10 s */
#define MAV_AUTH_GESTURE_WINDOW_US 60000000u /* the clearing gesture works in the first minute */
#define MAV_AUTH_GESTURE_HOLD_US 5000000u

/* 1 minute in 10 us units: how far behind the board's clock a new stream may start. */
#define MAV_AUTH_NEW_STREAM_WINDOW 6000000u

/* Timestamps as little-endian bytes, in 10 us units, compared and advanced byte by byte: 64-bit
 * arithmetic on the AVR is inline and long (each comparison of two uint64_t in memory was ~90
 * bytes of code). A frame's timestamp and a replay window are the signature's 48 bits; the
 * board's clock keeps all 64 (SETUP_SIGNING's initial timestamp is a uint64_t). */
enum { MAV_TS_WIRE = 6, MAV_TS_LEN = 8 };

typedef struct {
    uint8_t sysid, compid, link;
    uint8_t ts[MAV_TS_WIRE]; /* all zero: a free window */
} mav_auth_stream_t;

typedef struct {
    uint8_t key[MAV_AUTH_KEY_LEN];
    bool have_key;

    /* clock */
    uint8_t ts[MAV_TS_LEN];       /* board clock */
    uint8_t floor_ts[MAV_TS_LEN]; /* persisted before boot: nothing at or below it is accepted */
    uint8_t saved_ts[MAV_TS_LEN]; /* last value written to a slot */
    uint32_t clock_us;    /* now_us the clock was last advanced to */
    uint32_t saved_us;
    uint8_t ts_slot, ts_count;

    mav_auth_stream_t streams[MAV_AUTH_STREAMS];

    /* verifier */
    mavlink_message_t queue[MAV_AUTH_QUEUE]; /* verbatim: mav.c describes them again */
    uint8_t queued;
    bool handed_out;      /* queue[0] was returned by the last poll: drop it on the next */
    sha256_block_t sha;
    uint8_t block, blocks;
    bool hashing;

    /* background EEPROM writes: the key record, then a timestamp slot */
    uint8_t key_write;    /* next step of the key record write; 0 = none */
    uint8_t ts_write;     /* next byte of the slot write + 1; 0 = none */
    uint8_t ts_check;     /* the slot being written: saved_ts, ts_count, this check byte */

    /* clearing gesture */
    uint32_t boot_us, gesture_since_us;
    bool gesture_on, gesture_cleared;


    /* refusal texts of the sender check */
    uint32_t said_us;
    uint8_t said_sysid;
    bool said;
} mav_auth_state_t;

static mav_auth_state_t auth;
/* mav_auth_begin_block copies the header and the CRC with the signature's start as blocks. */
typedef char mav_auth_layout_check[(offsetof(mavlink_message_t, payload64) ==
                                        offsetof(mavlink_message_t, magic) + MAV_AUTH_HDR_LEN &&
                                    offsetof(mavlink_message_t, signature) ==
                                        offsetof(mavlink_message_t, ck) + 2u)
                                       ? 1
                                       : -1];
typedef char mav_auth_queue_check[(MAV_AUTH_QUEUE == 2) ? 1 : -1]; /* mav_auth_pop */
/* Separate from auth so the AVR bench finds the counters by symbol. */
static mav_auth_stats_t auth_stats;

/* ---- EEPROM images ---------------------------------------------------------------------- */
/* The noinline helpers of this file: each is smaller out of line (12, 12 and 28 B). */
static __attribute__((noinline)) uint8_t mav_auth_check8(const uint8_t *p, uint8_t n)
{
    return (uint8_t)(param_crc16(0x5A5Au, p, n) ^ 0xA5u);
}

static uint64_t mav_auth_get64(const uint8_t *p)
{
    uint64_t v = 0;
    for (uint8_t i = MAV_TS_LEN; i-- > 0;) {
        v = (v << 8) | p[i];
    }
    return v;
}

static void mav_auth_put64(uint8_t *p, uint64_t v)
{
    for (uint8_t i = 0; i < MAV_TS_LEN; i++) {
        p[i] = (uint8_t)(v >> (8u * i));
    }
}

/* The 64-bit form of a 48-bit timestamp. */
static __attribute__((noinline)) void mav_ts_wide(uint8_t out[MAV_TS_LEN], const uint8_t *ts48)
{
    memcpy(out, ts48, MAV_TS_WIRE);
    out[6] = out[7] = 0u;
}

/* Of n bytes: a > b: 1, a < b: -1, equal: 0. */
static int8_t mav_ts_cmp(const uint8_t *a, const uint8_t *b, uint8_t n)
{
    for (uint8_t i = n; i-- > 0;) {
        if (a[i] != b[i]) {
            return (a[i] > b[i]) ? 1 : -1;
        }
    }
    return 0;
}

static bool mav_ts_zero(const uint8_t *a)
{
    uint8_t any = 0;
    for (uint8_t i = 0; i < MAV_TS_WIRE; i++) {
        any |= a[i];
    }
    return any == 0u;
}

/* a += x, modulo 2^64 as the uint64_t was. */
static __attribute__((noinline)) void mav_ts_add(uint8_t *a, uint32_t x)
{
    uint16_t c = 0;
    for (uint8_t i = 0; i < MAV_TS_LEN; i++) {
        c = (uint16_t)(c + a[i] + (uint8_t)x);
        a[i] = (uint8_t)c;
        c >>= 8;
        x >>= 8;
    }
}

/* Byte i of the key record: magic, key, CRC16 (little-endian), magic again. */
static uint8_t mav_auth_key_byte(uint8_t i)
{
    if (i == 0u || i == EEMAP_SIGN_KEY_LEN - 1u) {
        return auth.have_key ? (uint8_t)MAV_AUTH_KEY_MAGIC : 0u;
    }
    if (i <= MAV_AUTH_KEY_LEN) {
        return auth.have_key ? auth.key[i - 1u] : 0u;
    }
    uint16_t crc = param_crc16(0xFFFFu, auth.key, MAV_AUTH_KEY_LEN);
    return (uint8_t)((i == MAV_AUTH_KEY_LEN + 1u) ? crc : (crc >> 8));
}

static void mav_auth_load(void)
{
    uint8_t rec[EEMAP_SIGN_KEY_LEN];
    hal_eeprom_read(EEMAP_SIGN_KEY, rec, sizeof(rec));
    uint16_t crc = param_crc16(0xFFFFu, &rec[1], MAV_AUTH_KEY_LEN);
    uint16_t stored = (uint16_t)(rec[MAV_AUTH_KEY_LEN + 1u] |
                                 ((uint16_t)rec[MAV_AUTH_KEY_LEN + 2u] << 8)); /* little-endian */
    auth.have_key = rec[0] == MAV_AUTH_KEY_MAGIC && rec[EEMAP_SIGN_KEY_LEN - 1u] == MAV_AUTH_KEY_MAGIC &&
                    stored == crc;
    if (auth.have_key) {
        memcpy(auth.key, &rec[1], MAV_AUTH_KEY_LEN);
    }
    /* The newest valid timestamp slot. */
    for (uint8_t s = 0; s < EEMAP_SIGN_TS_SLOTS; s++) {
        uint8_t img[EEMAP_SIGN_TS_LEN];
        hal_eeprom_read((uint16_t)(EEMAP_SIGN_TS + s * EEMAP_SIGN_TS_LEN), img, sizeof(img));
        if (mav_auth_check8(img, EEMAP_SIGN_TS_LEN - 1u) != img[EEMAP_SIGN_TS_LEN - 1u]) {
            continue;
        }
        uint8_t ts[MAV_TS_LEN];
        mav_ts_wide(ts, img); /* the slot's first 6 bytes: the timestamp */
        if (mav_ts_cmp(ts, auth.floor_ts, MAV_TS_LEN) >= 0) {
            memcpy(auth.floor_ts, ts, MAV_TS_LEN);
            auth.ts_slot = s;
            auth.ts_count = img[6];
        }
    }
    memcpy(auth.ts, auth.floor_ts, MAV_TS_LEN);
    memcpy(auth.saved_ts, auth.floor_ts, MAV_TS_LEN);
}

/* Starts writing the current clock into the next slot (older slots stay valid meanwhile). */
static void mav_auth_save_ts(void)
{
    auth.ts_slot = (uint8_t)((auth.ts_slot + 1u) % EEMAP_SIGN_TS_SLOTS);
    auth.ts_count++;
    uint8_t img[EEMAP_SIGN_TS_LEN - 1u];
    memcpy(img, auth.ts, MAV_TS_WIRE); /* the low 48 bits */
    img[6] = auth.ts_count;
    auth.ts_check = mav_auth_check8(img, EEMAP_SIGN_TS_LEN - 1u);
    /* The check byte goes first as its complement: a torn slot never reads as valid. */
    auth.ts_write = 1;
    memcpy(auth.saved_ts, auth.ts, MAV_TS_LEN); /* the slot's bytes until the write ends */
    auth_stats.ts_saves++;
}

/* One EEPROM byte per tick at most. Key record order: invalidate the first magic, key and CRC,
 * final magic, then the first magic; a torn write leaves a record that does not load. */
static void mav_auth_eeprom_step(void)
{
    if (auth.key_write != 0u) {
        uint8_t step = (uint8_t)(auth.key_write - 1u);
        uint16_t addr;
        uint8_t value;
        if (step == 0u) {
            addr = EEMAP_SIGN_KEY;
            value = 0xFFu;
        } else if (step < EEMAP_SIGN_KEY_LEN) {
            addr = (uint16_t)(EEMAP_SIGN_KEY + step);
            value = mav_auth_key_byte(step);
        } else {
            addr = EEMAP_SIGN_KEY;
            value = mav_auth_key_byte(0);
        }
        if (hal_eeprom_try_write(addr, value)) {
            auth.key_write = (step + 1u >= EEMAP_SIGN_KEY_LEN + 1u) ? 0u : (uint8_t)(step + 2u);
        }
        return;
    }
    if (auth.ts_write != 0u) {
        uint8_t i = (uint8_t)(auth.ts_write - 1u);
        uint8_t j = (i == 0u) ? (uint8_t)(EEMAP_SIGN_TS_LEN - 1u) : (uint8_t)(i - 1u);
        uint8_t value = (j < MAV_TS_WIRE) ? auth.saved_ts[j]
                        : (j == MAV_TS_WIRE) ? auth.ts_count
                                            : ((i == 0u) ? (uint8_t)~auth.ts_check : auth.ts_check);
        uint16_t addr = (uint16_t)(EEMAP_SIGN_TS + auth.ts_slot * EEMAP_SIGN_TS_LEN + j);
        if (hal_eeprom_try_write(addr, value)) {
            auth.ts_write = (i >= EEMAP_SIGN_TS_LEN) ? 0u : (uint8_t)(i + 2u);
        }
    }
}

/* ---- clock ------------------------------------------------------------------------------- */
static void mav_auth_clock(uint32_t now_us)
{
    uint32_t d = now_us - auth.clock_us;
    if (d >= 100000u) { /* 0.1 s steps: one 32-bit division per step, not per tick */
        uint32_t units = d / 10u;
        mav_ts_add(auth.ts, units);
        auth.clock_us += units * 10u;
    }
}

/* ---- who may change state ------------------------------------------------------------- */
uint8_t mav_auth_gcs(void)
{
    return (uint8_t)param_values[P_MAV_GCS_SYSID];
}

/* Messages and commands that only read: open to every peer, signed or not. */
static bool mav_auth_read_only(const mav_auth_msg_t *m)
{
    switch (m->msgid) {
    case MAV_AUTH_MSG_HEARTBEAT:
    case MAV_AUTH_MSG_PARAM_REQUEST_READ:
    case MAV_AUTH_MSG_PARAM_REQUEST_LIST:
    case MAV_AUTH_MSG_MISSION_REQUEST_LIST:
        return true;
    case MAV_AUTH_MSG_COMMAND_INT:
    case MAV_AUTH_MSG_COMMAND_LONG:
        return m->command == MAV_AUTH_CMD_REQUEST_MESSAGE ||
               m->command == MAV_AUTH_CMD_REQUEST_AUTOPILOT_CAPABILITIES ||
               m->command == MAV_AUTH_CMD_GET_MESSAGE_INTERVAL;
    default:
        return false; /* a message this firmware acts on changes something */
    }
}

bool mav_auth_allows(const mav_auth_msg_t *msg)
{
    uint8_t gcs = mav_auth_gcs();
    return gcs == 0u || msg->sysid == gcs || mav_auth_read_only(msg);
}

bool mav_auth_should_say(uint8_t sysid, uint32_t now_us)
{
    if (auth.said && sysid == auth.said_sysid &&
        (uint32_t)(now_us - auth.said_us) < 1000000u) {
        return false;
    }
    auth.said = true;
    auth.said_sysid = sysid;
    auth.said_us = now_us;
    return true;
}

static bool mav_auth_signed(const mavlink_message_t *m)
{
    return (m->incompat_flags & MAVLINK_IFLAG_SIGNED) != 0u;
}

static mav_auth_stream_t *mav_auth_stream(const mavlink_message_t *m)
{
    for (uint8_t i = 0; i < MAV_AUTH_STREAMS; i++) {
        mav_auth_stream_t *s = &auth.streams[i];
        if (!mav_ts_zero(s->ts) && s->sysid == m->sysid && s->compid == m->compid &&
            s->link == m->signature[0]) {
            return s;
        }
    }
    return NULL;
}

/* The first free replay window, or NULL. */
static mav_auth_stream_t *mav_auth_free_window(void)
{
    for (uint8_t i = 0; i < MAV_AUTH_STREAMS; i++) {
        if (mav_ts_zero(auth.streams[i].ts)) {
            return &auth.streams[i];
        }
    }
    return NULL;
}

/* Freshness of a frame's timestamp; the stream's window moves only after a good signature. */
static bool mav_auth_fresh(const mavlink_message_t *m)
{
    const uint8_t *ts = &m->signature[MAV_AUTH_SIG_OFS_TS];
    const mav_auth_stream_t *s = mav_auth_stream(m);
    if (s != NULL) {
        return mav_ts_cmp(ts, s->ts, MAV_TS_WIRE) > 0;
    }
    uint8_t wide[MAV_TS_LEN], late[MAV_TS_LEN]; /* ts + the window: not behind the board's clock */
    mav_ts_wide(wide, ts);
    memcpy(late, wide, MAV_TS_LEN);
    mav_ts_add(late, MAV_AUTH_NEW_STREAM_WINDOW);
    if (mav_ts_cmp(wide, auth.floor_ts, MAV_TS_LEN) <= 0 ||
        mav_ts_cmp(late, auth.ts, MAV_TS_LEN) < 0) {
        return false;
    }
    return mav_auth_free_window() != NULL; /* room for a new stream */
}

static void mav_auth_accept(const mavlink_message_t *m)
{
    const uint8_t *ts = &m->signature[MAV_AUTH_SIG_OFS_TS];
    mav_auth_stream_t *s = mav_auth_stream(m);
    if (s == NULL) {
        s = mav_auth_free_window();
        if (s != NULL) {
            s->sysid = m->sysid;
            s->compid = m->compid;
            s->link = m->signature[0];
        }
    }
    if (s != NULL) {
        memcpy(s->ts, ts, MAV_TS_WIRE);
    }
    uint8_t wide[MAV_TS_LEN];
    mav_ts_wide(wide, ts);
    if (mav_ts_cmp(wide, auth.ts, MAV_TS_LEN) > 0) {
        memcpy(auth.ts, wide, MAV_TS_LEN);
    }
    auth_stats.verified++;
}

/* ---- the gate ---------------------------------------------------------------------------- */
static mav_auth_verdict_t mav_auth_refuse(mav_auth_verdict_t v)
{
    auth_stats.refused[v]++;
    return v;
}

mav_auth_verdict_t mav_auth_gate(const mavlink_message_t *msg, const mav_auth_msg_t *am)
{
    if (mav_auth_read_only(am)) {
        return MAV_AUTH_ALLOW;
    }
    if (!mav_auth_allows(am)) {
        return mav_auth_refuse(MAV_AUTH_NOT_GCS); /* before any hashing */
    }
    if (msg->msgid == MAV_AUTH_MSG_SETUP_SIGNING && !auth.have_key) {
        /* No key yet: the first key comes over an unsigned link (the spec's bootstrap). A signed
         * one cannot be checked against anything. */
        return mav_auth_signed(msg) ? mav_auth_refuse(MAV_AUTH_NO_KEY) : MAV_AUTH_ALLOW;
    }
    if (!auth.have_key) {
        return MAV_AUTH_ALLOW;
    }
    if (!mav_auth_signed(msg)) {
        return mav_auth_refuse(MAV_AUTH_UNSIGNED);
    }
    if (!mav_auth_fresh(msg)) {
        return mav_auth_refuse(MAV_AUTH_REPLAY); /* cheap, before any hashing */
    }
    /* A frame handed out by the last poll keeps its slot until the next poll. */
    uint8_t slot = auth.queued;
    if (slot >= MAV_AUTH_QUEUE) {
        return mav_auth_refuse(MAV_AUTH_BUSY);
    }
    memcpy(&auth.queue[slot], msg, sizeof(mavlink_message_t));
    auth.queued++;
    return MAV_AUTH_PENDING;
}

/* ---- the verifier ------------------------------------------------------------------------ */
/* Block `auth.block` of what is hashed (key, header as sent, payload, CRC, link id,
 * timestamp; then the FIPS padding), all of it put together in one zeroed buffer of two blocks:
 * the block is handed over from there (sha256_block_begin copies it). */
static void mav_auth_begin_block(const mavlink_message_t *m)
{
    uint8_t msg[2u * SHA256_BLOCK_LEN];
    memset(msg, 0, sizeof(msg));
    uint8_t n = 0;
    memcpy(msg, auth.key, MAV_AUTH_KEY_LEN);
    n = MAV_AUTH_KEY_LEN;
    /* magic .. the 24-bit msgid: the header as sent, ten consecutive bytes of the frame */
    memcpy(&msg[n], &m->magic, MAV_AUTH_HDR_LEN);
    n = (uint8_t)(n + MAV_AUTH_HDR_LEN);
    uint8_t len = m->len <= MAVLINK_MAX_PAYLOAD_LEN ? m->len : MAVLINK_MAX_PAYLOAD_LEN;
    memcpy(&msg[n], _MAV_PAYLOAD(m), len);
    n = (uint8_t)(n + len);
    memcpy(&msg[n], m->ck, 2u + 7u); /* the CRC, then the link id and timestamp */
    n = (uint8_t)(n + 9u);
    msg[n] = 0x80u; /* the padding, then the length in bits at the end of the last block */
    uint16_t bits = (uint16_t)(n * 8u);
    uint8_t end = (uint8_t)(auth.blocks * SHA256_BLOCK_LEN);
    msg[end - 2u] = (uint8_t)(bits >> 8);
    msg[end - 1u] = (uint8_t)bits;
    sha256_block_begin(&auth.sha, &msg[auth.block * SHA256_BLOCK_LEN]);
    auth_stats.blocks++;
}
/* The longest frame hashed, with its padding, fits the two blocks (mav_auth_work counts them). */
typedef char mav_auth_block_check[(MAV_AUTH_KEY_LEN + MAV_AUTH_HDR_LEN + MAVLINK_MAX_PAYLOAD_LEN +
                                       2 + 7 + 9 <= 2 * SHA256_BLOCK_LEN)
                                      ? 1
                                      : -1];

static void mav_auth_pop(void);

static mav_auth_verdict_t mav_auth_finish(const mavlink_message_t *m)
{
    uint8_t mac[6];
    sha256_digest(&auth.sha, mac, sizeof(mac));
    uint8_t diff = 0;
    for (uint8_t i = 0; i < sizeof(mac); i++) {
        diff |= (uint8_t)(mac[i] ^ m->signature[MAV_AUTH_SIG_OFS_MAC + i]);
    }
    if (diff != 0u) {
        return mav_auth_refuse(MAV_AUTH_BAD_SIGNATURE);
    }
    if (!mav_auth_fresh(m)) {
        return mav_auth_refuse(MAV_AUTH_REPLAY); /* an earlier queued frame moved the window */
    }
    mav_auth_accept(m);
    return MAV_AUTH_ALLOW;
}

static void mav_auth_gesture(uint32_t now_us)
{
    const fc_t *f = fc_state();
    const rc_t *rc = &f->rc;
    bool held = auth.have_key && !arm_is_armed(&f->arm) &&
                (uint32_t)(now_us - auth.boot_us) < MAV_AUTH_GESTURE_WINDOW_US &&
                rc_sticks_fresh(rc, now_us, 100000u) && rc->width_us[2] < 1100u &&
                rc->width_us[3] > 1900u && rc->width_us[0] < 1100u && rc->width_us[1] > 1900u;
    if (!held) {
        auth.gesture_on = false;
        return;
    }
    if (!auth.gesture_on) {
        auth.gesture_on = true;
        auth.gesture_since_us = now_us;
    } else if ((uint32_t)(now_us - auth.gesture_since_us) >= MAV_AUTH_GESTURE_HOLD_US) {
        uint8_t zero[MAV_AUTH_KEY_LEN]; /* on the stack: a static one would sit in SRAM */
        memset(zero, 0, sizeof(zero));
        (void)mav_auth_setup(zero, 0);
        auth.gesture_on = false;
        auth.gesture_cleared = true;
    }
}

const mavlink_message_t *mav_auth_poll(uint32_t now_us, mav_auth_verdict_t *verdict)
{
    mav_auth_clock(now_us);
    mav_auth_eeprom_step();
    mav_auth_gesture(now_us);
    if (auth.have_key && mav_ts_cmp(auth.ts, auth.saved_ts, MAV_TS_LEN) > 0 &&
        auth.ts_write == 0u &&
        auth_stats.verified != 0u && (uint32_t)(now_us - auth.saved_us) >= MAV_AUTH_SAVE_EVERY_US) {
        auth.saved_us = now_us;
        mav_auth_save_ts();
    }
    mav_auth_pop();
    if (auth.queued == 0u) {
        return NULL;
    }
    mavlink_message_t *m = &auth.queue[0];
    if (!auth.have_key) {
        *verdict = mav_auth_refuse(MAV_AUTH_BAD_SIGNATURE); /* key cleared while it waited */
        auth.hashing = false;
        auth.handed_out = true;
        return m;
    }
    if (auth.hashing && auth.block >= auth.blocks) {
        auth.hashing = false;
        *verdict = mav_auth_finish(m);
        auth.handed_out = true;
        return m;
    }
    return NULL;
}

/* Drops the frame the last poll handed out (its handler has run by now). */
static void mav_auth_pop(void)
{
    if (auth.handed_out) {
        auth.handed_out = false;
        auth.queued--;
        if (auth.queued != 0u) { /* the second frame to the front: two slots, no overlap */
            memcpy(&auth.queue[0], &auth.queue[1], sizeof(mavlink_message_t));
        }
    }
}

void mav_auth_work(void)
{
    mav_auth_pop();
    uint8_t budget = MAV_AUTH_ROUNDS_PER_TICK;
    mavlink_message_t *m = &auth.queue[0];
    /* One step per look at the clock: starting a block, or a chunk of rounds. */
    while (budget > 0u && auth.queued > 0u && auth.have_key &&
           hal_frame_elapsed_us() < MAV_AUTH_DEADLINE_US) {
        if (!auth.hashing) {
            uint8_t total = (uint8_t)(MAV_AUTH_KEY_LEN + MAV_AUTH_HDR_LEN + m->len + 2u + 7u);
            auth.blocks = (total + 9u > SHA256_BLOCK_LEN) ? 2u : 1u;
            auth.block = 0;
            sha256_reset(&auth.sha);
            mav_auth_begin_block(m);
            auth.hashing = true;
        } else if (auth.block >= auth.blocks) {
            return; /* decided: mav_auth_poll hands it out next tick */
        } else if (auth.sha.round >= SHA256_ROUNDS) {
            mav_auth_begin_block(m); /* the previous block is folded in */
        } else {
            budget = (uint8_t)(budget - MAV_AUTH_ROUND_CHUNK);
            if (sha256_block_rounds(&auth.sha, MAV_AUTH_ROUND_CHUNK)) {
                auth.block++;
            }
        }
    }
}

/* ---- key management ---------------------------------------------------------------------- */
mav_auth_setup_t mav_auth_setup(const uint8_t key[MAV_AUTH_KEY_LEN], uint64_t initial_ts)
{
    if (arm_is_armed(&fc_state()->arm)) {
        return MAV_AUTH_SETUP_ARMED;
    }
    uint8_t any = 0;
    for (uint8_t i = 0; i < MAV_AUTH_KEY_LEN; i++) {
        any |= key[i];
    }
    auth.have_key = any != 0u;
    memcpy(auth.key, key, MAV_AUTH_KEY_LEN);
    memset(auth.streams, 0, sizeof(auth.streams));
    auth.hashing = false;
    uint8_t initial[MAV_TS_LEN];
    mav_auth_put64(initial, initial_ts);
    if (mav_ts_cmp(initial, auth.ts, MAV_TS_LEN) > 0) {
        memcpy(auth.ts, initial, MAV_TS_LEN);
    }
    auth.key_write = 1;
    if (auth.have_key) {
        auth.ts_write = 0;
        mav_auth_save_ts(); /* behind the key record */
        auth.saved_us = auth.clock_us;
    }
    return auth.have_key ? MAV_AUTH_SETUP_SET : MAV_AUTH_SETUP_CLEARED;
}

/* ---- misc -------------------------------------------------------------------------------- */
void mav_auth_init(void)
{
    memset(&auth, 0, sizeof(auth));
    memset(&auth_stats, 0, sizeof(auth_stats));
    mav_auth_load();
}

bool mav_auth_key_set(void)
{
    return auth.have_key;
}

bool mav_auth_take_gesture_clear(void)
{
    bool c = auth.gesture_cleared;
    auth.gesture_cleared = false;
    return c;
}

uint64_t mav_auth_timestamp(void)
{
    return mav_auth_get64(auth.ts);
}

const mav_auth_stats_t *mav_auth_stats(void)
{
    return &auth_stats;
}
