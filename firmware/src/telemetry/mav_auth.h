/* mav_auth.h - the one authorisation gate of the MAVLink link: MAVLink 2 message signing.
 *
 * Every frame the parser accepts passes mav_auth_allows() before any handler sees it. Without a
 * key everything is allowed (an unsigned board, as before). With a key (set by SETUP_SIGNING,
 * kept in EEPROM) a state-changing message is handled only when its signature is valid and its
 * timestamp fresh; read-only requests (HEARTBEAT, parameter and mission reads) pass unsigned.
 *
 * Hashing is spread over loop ticks: allows() only queues a signed frame (PENDING);
 * mav_auth_work(), the last thing of every tick, runs SHA-256 rounds in chunks while the frame
 * has time left (hal_frame_elapsed_us() below MAV_AUTH_DEADLINE_US), and mav_auth_poll() at the
 * start of the next tick hands the frame back once it is decided. A signed frame costs two
 * compression blocks (128 rounds).
 *
 * Replay: the last timestamp per (sysid, compid, link id) stream; a new stream must be newer
 * than the timestamp persisted before the last reboot and within a minute of the board's clock.
 * The board's clock (10 us units since 2015-01-01) starts at the persisted value and advances
 * with uptime and with every accepted timestamp.
 *
 * Declarations only, in plain types, so the cffi build can read it; the message type is the
 * generated struct, opaque here.
 */
#ifndef MAV_AUTH_H
#define MAV_AUTH_H

#include <stdbool.h>
#include <stdint.h>

struct __mavlink_message;

enum {
    MAV_AUTH_KEY_LEN = 32,
    MAV_AUTH_QUEUE = 2,           /* signed frames waiting for (or in) verification */
    MAV_AUTH_STREAMS = 8,         /* replay windows kept; a ninth new stream is refused */
    MAV_AUTH_ROUND_CHUNK = 4,       /* rounds between two looks at the clock (~1,800 AVR cycles) */
    MAV_AUTH_ROUNDS_PER_TICK = 64,  /* at most one block per tick */
    MAV_AUTH_DEADLINE_US = 3200     /* no new chunk after 80 % of the 4 ms frame */
};

/* Message ids the gate needs (mav.c checks them against the generated headers). */
enum {
    MAV_AUTH_ID_HEARTBEAT = 0,
    MAV_AUTH_ID_PARAM_REQUEST_READ = 20,
    MAV_AUTH_ID_PARAM_REQUEST_LIST = 21,
    MAV_AUTH_ID_MISSION_REQUEST_LIST = 43,
    MAV_AUTH_ID_SETUP_SIGNING = 256
};

typedef enum {
    MAV_AUTH_ALLOW = 0,         /* handle it now */
    MAV_AUTH_PENDING = 1,       /* queued for verification: comes back from mav_auth_poll */
    MAV_AUTH_UNSIGNED = 2,      /* refused: state-changing, unsigned, and a key is set */
    MAV_AUTH_BAD_SIGNATURE = 3, /* refused: signature does not match the key */
    MAV_AUTH_REPLAY = 4,        /* refused: timestamp not newer than the stream's, or too old */
    MAV_AUTH_BUSY = 5,          /* dropped: verification queue full (senders retry) */
    MAV_AUTH_NO_KEY = 6         /* refused: signed SETUP_SIGNING while the board has no key */
} mav_auth_verdict_t;

typedef struct {
    uint32_t verified;      /* signed frames accepted */
    uint32_t refused[7];    /* by verdict (index = mav_auth_verdict_t; ALLOW/PENDING unused) */
    uint32_t blocks;        /* SHA-256 blocks compressed */
    uint32_t ts_saves;      /* timestamp slots written */
} mav_auth_stats_t;

typedef enum {
    MAV_AUTH_SETUP_SET = 0,     /* new key in force */
    MAV_AUTH_SETUP_CLEARED = 1, /* all-zero key: signing off */
    MAV_AUTH_SETUP_ARMED = 2    /* refused while armed */
} mav_auth_setup_t;

/* Loads the key and the persisted timestamp from EEPROM. */
void mav_auth_init(uint32_t now_us);
bool mav_auth_key_set(void);
/* The gate: what to do with a frame the parser accepted (CRC good). */
mav_auth_verdict_t mav_auth_allows(const struct __mavlink_message *msg);
/* Once per tick, first: returns a queued frame once it is decided, with the verdict (ALLOW:
 * handle it; otherwise refused), or NULL. The frame stays valid until mav_auth_work(). Also
 * advances the clock, writes EEPROM in the background and watches the stick gesture that clears
 * the key. */
const struct __mavlink_message *mav_auth_poll(uint32_t now_us, mav_auth_verdict_t *verdict);
/* Once per tick, last: hashing in what the tick leaves over. */
void mav_auth_work(void);
/* SETUP_SIGNING that passed the gate: an all-zero key clears signing. */
mav_auth_setup_t mav_auth_setup(const uint8_t key[MAV_AUTH_KEY_LEN], uint64_t initial_ts);
/* True once per key clearing by the stick gesture (for the STATUSTEXT). */
bool mav_auth_take_gesture_clear(void);
/* The board's signing clock, 10 us units since 2015-01-01. */
uint64_t mav_auth_timestamp(void);
const mav_auth_stats_t *mav_auth_stats(void);

#endif
