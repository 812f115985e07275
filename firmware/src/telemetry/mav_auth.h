/* mav_auth.h - who may change the vehicle's state over MAVLink: the one gate.
 *
 * mav.c fills a mav_auth_msg_t for every frame the parser accepts and asks mav_auth_gate()
 * before any handler sees it. Reading is open to everyone (HEARTBEAT, parameter reads and lists,
 * mission list, message requests). Everything that changes state (arming, modes, PARAM_SET,
 * setpoints, RC override, calibration, storage, stream rates, SETUP_SIGNING: every other
 * message and COMMAND_LONG/INT) must pass two checks:
 *   - the sender is MAV_GCS_SYSID (any sender while it is 0): mav_auth_allows();
 *   - with a signing key set (SETUP_SIGNING, kept in EEPROM), the frame carries a valid MAVLink 2
 *     signature with a fresh timestamp. Without a key this check is off (an unsigned board).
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

/* What the sender check looks at: the frame's header and, for commands, the command id. */
typedef struct {
    uint32_t msgid;
    uint16_t command; /* COMMAND_LONG / COMMAND_INT only, else 0 */
    uint8_t sysid, compid;
} mav_auth_msg_t;

enum {
    MAV_AUTH_KEY_LEN = 32,
    MAV_AUTH_QUEUE = 2,           /* signed frames waiting for (or in) verification */
    MAV_AUTH_STREAMS = 8,         /* replay windows kept; a ninth new stream is refused */
    MAV_AUTH_ROUND_CHUNK = 4,       /* rounds between two looks at the clock (~1,800 AVR cycles) */
    MAV_AUTH_ROUNDS_PER_TICK = 64,  /* at most one block per tick */
    MAV_AUTH_DEADLINE_US = 3200     /* no new chunk after 80 % of the 4 ms frame */
};

/* MAVLink ids the gate knows (equal to the generated ones; mav.c checks). */
enum {
    MAV_AUTH_MSG_HEARTBEAT = 0,
    MAV_AUTH_MSG_PARAM_REQUEST_READ = 20,
    MAV_AUTH_MSG_PARAM_REQUEST_LIST = 21,
    MAV_AUTH_MSG_MISSION_REQUEST_LIST = 43,
    MAV_AUTH_MSG_COMMAND_INT = 75,
    MAV_AUTH_MSG_COMMAND_LONG = 76,
    MAV_AUTH_MSG_SETUP_SIGNING = 256,
    MAV_AUTH_CMD_GET_MESSAGE_INTERVAL = 510,
    MAV_AUTH_CMD_REQUEST_MESSAGE = 512,
    MAV_AUTH_CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520
};

typedef enum {
    MAV_AUTH_ALLOW = 0,         /* handle it now */
    MAV_AUTH_PENDING = 1,       /* queued for verification: comes back from mav_auth_poll */
    MAV_AUTH_UNSIGNED = 2,      /* refused: state-changing, unsigned, and a key is set */
    MAV_AUTH_BAD_SIGNATURE = 3, /* refused: signature does not match the key */
    MAV_AUTH_REPLAY = 4,        /* refused: timestamp not newer than the stream's, or too old */
    MAV_AUTH_BUSY = 5,          /* dropped: verification queue full (senders retry) */
    MAV_AUTH_NO_KEY = 6,        /* refused: signed SETUP_SIGNING while the board has no key */
    MAV_AUTH_NOT_GCS = 7        /* refused: state-changing and not from MAV_GCS_SYSID */
} mav_auth_verdict_t;

typedef struct {
    uint32_t verified;      /* signed frames accepted */
    uint32_t refused[8];    /* by verdict (index = mav_auth_verdict_t; ALLOW/PENDING unused) */
    uint32_t blocks;        /* SHA-256 blocks compressed */
    uint32_t ts_saves;      /* timestamp slots written */
} mav_auth_stats_t;

typedef enum {
    MAV_AUTH_SETUP_SET = 0,     /* new key in force */
    MAV_AUTH_SETUP_CLEARED = 1, /* all-zero key: signing off */
    MAV_AUTH_SETUP_ARMED = 2    /* refused while armed */
} mav_auth_setup_t;

/* Loads the key and the persisted timestamp from EEPROM. */
void mav_auth_init(void);
bool mav_auth_key_set(void);
/* The gate: what to do with a frame the parser accepted (CRC good); am describes it. */
mav_auth_verdict_t mav_auth_gate(const struct __mavlink_message *msg, const mav_auth_msg_t *am);
/* The sender check alone (read-only messages pass; MAV_GCS_SYSID 0 lets anyone command). */
bool mav_auth_allows(const mav_auth_msg_t *msg);
/* A refusal is said at most once a second (and at once for a new sender): true when this one
 * should be. */
bool mav_auth_should_say(uint8_t sysid, uint32_t now_us);
/* The sysid that may command (MAV_GCS_SYSID), 0 = anyone. */
uint8_t mav_auth_gcs(void);
/* Once per tick, first: returns a queued frame once it is decided, with the verdict (ALLOW:
 * handle it; otherwise refused), or NULL. The frame is the one the gate queued, byte for byte
 * (its description is the caller's to redo). It stays valid until mav_auth_work(). Also
 * advances the clock, writes EEPROM in the background and watches the stick gesture that
 * clears the key. */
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
