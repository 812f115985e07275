/* mav.c - MAVLink 2 glue over the mavgen-generated headers (build/mavlink, via -isystem).
 *
 * Memory plan for the ATmega2560 (8 KB SRAM): one channel, a receive buffer trimmed to the
 * largest message we accept (mav_config.h), signatures checked by mav_auth.c, and a PROGMEM
 * table holding the CRC extras of only the messages handled here (the generated table would cost
 * 2-3 KB of SRAM). Frames are received by mav_parse (two bytes of state; the generated parser's
 * status was 17) into the one receive buffer.
 * Frames are built on the stack and written into the UART ring in one call after a check that
 * the whole frame fits, so nothing ever waits for the UART.
 * Every text sent in a STATUSTEXT lives in flash.
 */
#include "telemetry/mav.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "fc.h"
#include "fc_imu.h"
#include "hal/hal.h"
#include "flight/units.h"
#include "hal/hal_rom.h"
#include "telemetry/mav_auth.h"
#include "telemetry/mav_magcal.h"
#include "telemetry/mav_setup.h"
#include "telemetry/mav_linkq.h"
#include "telemetry/mav_text.h"

/* ---- MAVLink configuration (before the generated headers) -------------------------------- */
#include "telemetry/mav_config.h"
#define MAVLINK_SEND_UART_BYTES(chan, buf, len) mav_uart_send((buf), (len))

mavlink_system_t mavlink_system = {1, MAV_COMPID};
/* The frame being received (mav_parse; the generated parser is not used). */
mavlink_message_t m_mavlink_buffer[MAVLINK_COMM_NUM_BUFFERS];
/* The generated senders' channel status: only the compass calibration's messages use it, and
 * then it also carries the sequence mav_send numbers its frames with. Elsewhere the sequence is
 * one byte (the 17-byte status was the generated parser's). */
#define MAVLINK_GET_CHANNEL_STATUS
static mavlink_status_t mav_gen_status;
static inline mavlink_status_t *mavlink_get_channel_status(uint8_t chan)
{
    (void)chan;
    return &mav_gen_status;
}
#if FC_ONBOARD_MAGCAL
#define MAV_TX_SEQ (mav_gen_status.current_tx_seq)
#else
static uint8_t mav_tx_seq;
#define MAV_TX_SEQ mav_tx_seq
#endif
static const mavlink_msg_entry_t *mavlink_get_msg_entry(uint32_t msgid);
static void mav_uart_send(const uint8_t *buf, uint16_t len);

#include "megafc/mavlink.h"

/* RAW_IMU's xacc..zmag are nine consecutive int16 in the packed struct; they are written through
 * one copy, not through pointers into a packed struct. */
typedef char mav_sat_layout_check[(offsetof(mavlink_set_attitude_target_t, body_yaw_rate) ==
                                   offsetof(mavlink_set_attitude_target_t, body_roll_rate) + 8u)
                                      ? 1
                                      : -1];
typedef char mav_raw_imu_layout_check[(offsetof(mavlink_raw_imu_t, zmag) ==
                                       offsetof(mavlink_raw_imu_t, xacc) + 16u) ? 1 : -1];
/* COMMAND_LONG's param1..param7 are its first seven floats, COMMAND_INT's param1..param4 its first
 * four: copied into mav_cmd_t.p as a block. */
typedef char mav_cmd_layout_check[(offsetof(mavlink_command_long_t, param1) == 0u &&
                                   offsetof(mavlink_command_long_t, param7) == 24u &&
                                   offsetof(mavlink_command_int_t, param1) == 0u &&
                                   offsetof(mavlink_command_int_t, param4) == 12u)
                                      ? 1
                                      : -1];

/* ---- message table ---------------------------------------------------------------------- */
/* Received messages only (sending passes the CRC extra itself). Sorted by id. Kept in flash as
 * six bytes a message (every id handled here has 16 bits; flags are 0): the parser's
 * mavlink_msg_entry_t is filled from the one found (130 B of table before), and the handlers'
 * addressee check reads `target` (one check for every message, mav_open). */
typedef struct {
    uint16_t msgid;
    uint8_t crc_extra, min_len, max_len;
    uint8_t target; /* MAV_TGT_* << 6 | the offset of target_system in the payload */
} mav_entry_t;
/* How a message names its addressee: not at all; target_system and target_component, each 0
 * for "any"; the system exactly and the component 0 or ours (SETUP_SIGNING); the system exactly,
 * no component (SET_MODE). target_component is the byte after target_system (checked below). */
enum { MAV_TGT_NONE = 0, MAV_TGT_ANY = 1, MAV_TGT_SYS_COMP = 2, MAV_TGT_SYS = 3 };
/* The handlers dispatch on a message's row (mav_open), not on its 16-bit id. */
enum {
    MAV_RX_HEARTBEAT,
    MAV_RX_SET_MODE,
    MAV_RX_PARAM_REQUEST_READ,
    MAV_RX_PARAM_REQUEST_LIST,
    MAV_RX_PARAM_SET,
    MAV_RX_MISSION_REQUEST_LIST,
    MAV_RX_REQUEST_DATA_STREAM,
    MAV_RX_RC_CHANNELS_OVERRIDE,
    MAV_RX_COMMAND_INT,
    MAV_RX_COMMAND_LONG,
    MAV_RX_COMMAND_ACK,
    MAV_RX_SET_ATTITUDE_TARGET,
    MAV_RX_SETUP_SIGNING,
    MAV_ENTRY_COUNT
};
#define MAV_ENTRY_T(NAME, TARGET) \
    [MAV_RX_##NAME] = {MAVLINK_MSG_ID_##NAME, MAVLINK_MSG_ID_##NAME##_CRC, MAVLINK_MSG_ID_##NAME##_MIN_LEN, \
     MAVLINK_MSG_ID_##NAME##_LEN, (TARGET)}
#define MAV_ENTRY(NAME) MAV_ENTRY_T(NAME, 0)
#define MAV_TGT(MODE, type) \
    ((uint8_t)((MAV_TGT_##MODE << 6) | offsetof(mavlink_##type##_t, target_system)))

static const mav_entry_t mav_entries[] HAL_ROM = {
    MAV_ENTRY(HEARTBEAT),
    MAV_ENTRY_T(SET_MODE, MAV_TGT(SYS, set_mode)),
    MAV_ENTRY_T(PARAM_REQUEST_READ, MAV_TGT(ANY, param_request_read)),
    MAV_ENTRY_T(PARAM_REQUEST_LIST, MAV_TGT(ANY, param_request_list)),
    MAV_ENTRY_T(PARAM_SET, MAV_TGT(ANY, param_set)),
    MAV_ENTRY_T(MISSION_REQUEST_LIST, MAV_TGT(ANY, mission_request_list)),
    MAV_ENTRY_T(REQUEST_DATA_STREAM, MAV_TGT(ANY, request_data_stream)),
    MAV_ENTRY(RC_CHANNELS_OVERRIDE), /* not acted on: its target is not looked at */
    MAV_ENTRY_T(COMMAND_INT, MAV_TGT(ANY, command_int)),
    MAV_ENTRY_T(COMMAND_LONG, MAV_TGT(ANY, command_long)),
    MAV_ENTRY(COMMAND_ACK), /* the ground station's answers in the accelerometer calibration */
    MAV_ENTRY_T(SET_ATTITUDE_TARGET, MAV_TGT(ANY, set_attitude_target)),
    MAV_ENTRY_T(SETUP_SIGNING, MAV_TGT(SYS_COMP, setup_signing)),
};
#define MAV_TGT_NEXT(type) \
    (offsetof(mavlink_##type##_t, target_component) == \
         offsetof(mavlink_##type##_t, target_system) + 1u && \
     offsetof(mavlink_##type##_t, target_system) < 64u)
typedef char mav_tgt_check[(MAV_TGT_NEXT(param_request_read) && MAV_TGT_NEXT(param_request_list) &&
                            MAV_TGT_NEXT(param_set) && MAV_TGT_NEXT(mission_request_list) &&
                            MAV_TGT_NEXT(request_data_stream) && MAV_TGT_NEXT(command_int) &&
                            MAV_TGT_NEXT(command_long) && MAV_TGT_NEXT(set_attitude_target) &&
                            MAV_TGT_NEXT(setup_signing) &&
                            offsetof(mavlink_set_mode_t, target_system) < 64u)
                               ? 1
                               : -1];
typedef char mav_entries_check[(sizeof(mav_entries) / sizeof(mav_entries[0]) == MAV_ENTRY_COUNT)
                                    ? 1
                                    : -1];

/* The received-message entry of msgid into *e and its row (MAV_RX_*): -1 for a message outside
 * the dialect. */
static __attribute__((noinline)) int8_t mav_entry_find(uint32_t msgid, mav_entry_t *e)
{
    if (msgid > 0xFFFFu) {
        return -1;
    }
    for (uint8_t i = 0; i < MAV_ENTRY_COUNT; i++) {
        hal_rom_read(e, &mav_entries[i], sizeof(*e));
        if (e->msgid == (uint16_t)msgid) {
            return (int8_t)i;
        }
    }
    return -1;
}

/* For the generated headers' inline helpers that ask for it (none of them is called: they and
 * this are not emitted). */
static const mavlink_msg_entry_t *mavlink_get_msg_entry(uint32_t msgid)
{
    static mavlink_msg_entry_t ram;
    mav_entry_t e;
    if (mav_entry_find(msgid, &e) < 0) {
        return NULL;
    }
    ram.msgid = msgid;
    ram.crc_extra = e.crc_extra;
    ram.min_msg_len = e.min_len;
    ram.max_msg_len = e.max_len;
    return &ram;
}

/* One-shot messages beyond the streams (REQUEST_MESSAGE). */
enum { MAV_ONESHOT_AUTOPILOT_VERSION = MAV_STREAM_COUNT };
static int8_t mav_stream_of(uint32_t msgid);

/* mav_text.h carries MAVLink's severity numbers without the generated headers: keep them equal. */
typedef char mav_sev_check[((int)MAV_TEXT_SEV_EMERGENCY == (int)MAV_SEVERITY_EMERGENCY &&
                            (int)MAV_TEXT_SEV_CRITICAL == (int)MAV_SEVERITY_CRITICAL &&
                            (int)MAV_TEXT_SEV_ERROR == (int)MAV_SEVERITY_ERROR &&
                            (int)MAV_TEXT_SEV_WARNING == (int)MAV_SEVERITY_WARNING &&
                            (int)MAV_TEXT_SEV_NOTICE == (int)MAV_SEVERITY_NOTICE &&
                            (int)MAV_TEXT_SEV_INFO == (int)MAV_SEVERITY_INFO)
                               ? 1
                               : -1];
/* mav_magcal.h carries MAV_RESULT / MAG_CAL_STATUS numbers the same way. */
typedef char mav_magcal_check[((int)MAV_MAGCAL_RES_ACCEPTED == (int)MAV_RESULT_ACCEPTED &&
                               (int)MAV_MAGCAL_RES_DENIED == (int)MAV_RESULT_DENIED &&
                               (int)MAV_MAGCAL_RES_FAILED == (int)MAV_RESULT_FAILED &&
                               (int)MAV_MAGCAL_ST_RUNNING_ONE == (int)MAG_CAL_RUNNING_STEP_ONE &&
                               (int)MAV_MAGCAL_ST_SUCCESS == (int)MAG_CAL_SUCCESS &&
                               (int)MAV_MAGCAL_CMD_START == (int)MAV_CMD_DO_START_MAG_CAL &&
                               (int)MAV_MAGCAL_CMD_CANCEL == (int)MAV_CMD_DO_CANCEL_MAG_CAL)
                                  ? 1
                                  : -1];
/* mav_setup.c uses MAVLink's numbers without the generated headers: keep them equal. */
typedef char mav_setup_check[(MAV_SETUP_CMD_ACCELCAL_POS == 42429 &&
                              MAV_CMD_DO_MOTOR_TEST == 209 &&
                              MAV_CMD_PREFLIGHT_CALIBRATION == 241 &&
                              MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN == 246 &&
                              MAV_RESULT_TEMPORARILY_REJECTED == 1 && MAV_RESULT_DENIED == 2 &&
                              MAV_RESULT_UNSUPPORTED == 3)
                                 ? 1
                                 : -1];

/* mav_auth.h spells the ids it needs without the generated headers: keep them equal. */
typedef char mav_auth_id_check[((int)MAV_AUTH_MSG_HEARTBEAT == MAVLINK_MSG_ID_HEARTBEAT &&
                                (int)MAV_AUTH_MSG_PARAM_REQUEST_READ ==
                                    MAVLINK_MSG_ID_PARAM_REQUEST_READ &&
                                (int)MAV_AUTH_MSG_PARAM_REQUEST_LIST ==
                                    MAVLINK_MSG_ID_PARAM_REQUEST_LIST &&
                                (int)MAV_AUTH_MSG_MISSION_REQUEST_LIST ==
                                    MAVLINK_MSG_ID_MISSION_REQUEST_LIST &&
                                (int)MAV_AUTH_MSG_COMMAND_INT == MAVLINK_MSG_ID_COMMAND_INT &&
                                (int)MAV_AUTH_MSG_COMMAND_LONG == MAVLINK_MSG_ID_COMMAND_LONG &&
                                (int)MAV_AUTH_CMD_GET_MESSAGE_INTERVAL ==
                                    MAV_CMD_GET_MESSAGE_INTERVAL &&
                                (int)MAV_AUTH_CMD_REQUEST_MESSAGE == MAV_CMD_REQUEST_MESSAGE &&
                                (int)MAV_AUTH_CMD_REQUEST_AUTOPILOT_CAPABILITIES ==
                                    MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES &&
                                (int)MAV_AUTH_MSG_SETUP_SIGNING == MAVLINK_MSG_ID_SETUP_SIGNING)
                                   ? 1
                                   : -1];

/* ---- state ------------------------------------------------------------------------------- */
enum { MAV_ACK_QUEUE = 4, MAV_PARAM_QUEUE = 8, MAV_NOTE_QUEUE = 4, MAV_PERR_QUEUE = 2 };

/* A PARAM_ERROR to send: index < 0 names mav.unknown_name, index >= PARAM_COUNT an index that
 * does not exist, anything else a row of the table. */
typedef struct {
    int16_t index;
    uint8_t error; /* MAV_PARAM_ERROR */
    uint8_t target_system, target_component;
} mav_perr_t;

/* A COMMAND_ACK to send, in its payload's layout without the progress byte (mav_ack_layout_check):
 * copied as two blocks around it. */
typedef struct __attribute__((packed)) {
    uint16_t command;
    uint8_t result;
    int32_t param2;
    uint8_t target_system, target_component;
} mav_ack_t;
typedef char mav_ack_layout_check[(offsetof(mav_ack_t, param2) == 3u &&
                                   offsetof(mav_ack_t, target_component) == 8u &&
                                   offsetof(mavlink_command_ack_t, result) == 2u &&
                                   offsetof(mavlink_command_ack_t, progress) == 3u &&
                                   offsetof(mavlink_command_ack_t, result_param2) == 4u &&
                                   offsetof(mavlink_command_ack_t, target_system) == 8u &&
                                   offsetof(mavlink_command_ack_t, target_component) == 9u &&
                                   MAVLINK_MSG_ID_COMMAND_ACK_LEN == 10)
                                      ? 1
                                      : -1];

typedef struct {
    uint32_t interval_us[MAV_STREAM_COUNT];
    uint32_t next_us[MAV_STREAM_COUNT];
    uint8_t override_mask; /* streams whose interval a client set */
    uint16_t oneshot_mask; /* requested single sends (stream bits + MAV_ONESHOT_*) */
    float rate_att, rate_str;
    param_cache_t params_seen; /* what mav_apply_params derived from */

    mav_ack_t acks[MAV_ACK_QUEUE];
    uint8_t ack_head, ack_count;
    uint8_t params[MAV_PARAM_QUEUE];
    uint8_t param_head, param_count;
    uint8_t list_next;
    bool list_active;
    mav_note_t notes[MAV_NOTE_QUEUE];
    uint8_t note_head, note_count;
    char unknown_name[PARAM_NAME_LEN + 1];
    mav_perr_t perrs[MAV_PERR_QUEUE];
    uint8_t perr_head, perr_count;

    bool mission_count_due;
    uint8_t mission_target_sys, mission_target_comp, mission_type;
    bool interval_due;
    uint16_t interval_msgid;
    int32_t interval_value;

    uint8_t refused_more;  /* refusals whose text found the note queue full */
    uint8_t auth_more;     /* signing refusals since the last signing note */
    uint32_t auth_note_us;
    uint16_t reply_credit; /* bytes the replies may still use (per-tick budget) */
    uint8_t offb_last_refusal;
    uint32_t offb_refusal_us;

    uint8_t gcs_sysid, gcs_compid; /* the last sender of a handled command (its answers' address) */

    uint32_t now_us;
    uint8_t frames_this_tick;
    bool deferred_this_tick;
    bool hold_streams; /* this tick carries the flight core's slow work */
    mav_stats_t stats;
} mav_state_t;

static mav_state_t mav;
#define MAV_RING_PAIR(q) (offsetof(mav_state_t, q##_count) == offsetof(mav_state_t, q##_head) + 1u)
typedef char mav_ring_check[(MAV_RING_PAIR(ack) && MAV_RING_PAIR(param) && MAV_RING_PAIR(perr) &&
                             MAV_RING_PAIR(note) && (MAV_ACK_QUEUE & (MAV_ACK_QUEUE - 1)) == 0 &&
                             (MAV_PARAM_QUEUE & (MAV_PARAM_QUEUE - 1)) == 0 &&
                             (MAV_PERR_QUEUE & (MAV_PERR_QUEUE - 1)) == 0 &&
                             (MAV_NOTE_QUEUE & (MAV_NOTE_QUEUE - 1)) == 0)
                                ? 1
                                : -1];

/* The receiver's parser state (mav_parse). */
enum {
    MAV_P_IDLE = 0,
    MAV_P_LEN,
    MAV_P_INCOMPAT,
    MAV_P_COMPAT,
    MAV_P_SEQ,
    MAV_P_SYSID,
    MAV_P_COMPID,
    MAV_P_MSGID0,
    MAV_P_MSGID1,
    MAV_P_MSGID2,
    MAV_P_PAYLOAD,
    MAV_P_CK0,
    MAV_P_CK1,
    MAV_P_CK1_BAD,
    MAV_P_SIG,
    MAV_P_SIG_BAD
};
/* mav_parse stores the four header bytes after the flags by their state's distance from
 * MAV_P_COMPAT. */
typedef char mav_rx_hdr_check[(offsetof(mavlink_message_t, seq) ==
                                   offsetof(mavlink_message_t, compat_flags) + 1u &&
                               offsetof(mavlink_message_t, sysid) ==
                                   offsetof(mavlink_message_t, compat_flags) + 2u &&
                               offsetof(mavlink_message_t, compid) ==
                                   offsetof(mavlink_message_t, compat_flags) + 3u &&
                               MAV_P_SEQ == MAV_P_COMPAT + 1 && MAV_P_SYSID == MAV_P_COMPAT + 2 &&
                               MAV_P_COMPID == MAV_P_COMPAT + 3 && MAV_P_MSGID0 == MAV_P_COMPAT + 4)
                                  ? 1
                                  : -1];
enum { MAV_PARSE_DROP = 3 }; /* besides MAVLINK_FRAMING_INCOMPLETE / _OK / _BAD_CRC */

static struct {
    uint8_t state;
    uint8_t idx; /* payload byte, then signature byte */
} mav_rxp;
#ifdef MAV_PARSE_CHECK
/* The generated parser's frame and state, beside mav_parse's (mav_parse_check). */
static mavlink_message_t mav_ref_msg;
static mavlink_status_t mav_ref_status;
#endif

/* Counters saturate instead of wrapping: a long flood must not read as a clean link. */
static void mav_inc(uint32_t *c)
{
    if (*c != 0xFFFFFFFFu) {
        (*c)++;
    }
}

/* ---- output plumbing -------------------------------------------------------------------- */
/* The generated senders' byte path (the compass calibration's messages); mav_send writes its
 * frames itself. */
static void mav_uart_send(const uint8_t *buf, uint16_t len)
{
    /* mav_room() checked the whole frame fits: this never truncates. */
    mav.stats.tx_bytes += hal_uart_write(buf, len);
}

/* True when a frame with this payload length fits into the TX ring now and the tick's frame
 * budget allows one more. */
static bool mav_room(uint8_t payload_len)
{
    if (mav.frames_this_tick >= MAV_TX_FRAMES_PER_TICK ||
        hal_uart_tx_free() < (uint16_t)(payload_len + MAVLINK_NUM_NON_PAYLOAD_BYTES)) {
        mav.deferred_this_tick = true;
        return false;
    }
    mav.frames_this_tick++;
    mav_inc(&mav.stats.tx_frames);
    return true;
}

/* mav_room for a reply (acks, parameter answers, texts): also within the reply budget, so a
 * flood of requests cannot take the line from the periodic streams. */
static bool mav_reply_room(uint8_t payload_len)
{
    uint16_t frame = (uint16_t)(payload_len + MAVLINK_NUM_NON_PAYLOAD_BYTES);
    if (mav.reply_credit < frame) {
        mav.deferred_this_tick = true;
        return false;
    }
    if (!mav_room(payload_len)) {
        return false;
    }
    mav.reply_credit = (uint16_t)(mav.reply_credit - frame);
    return true;
}

/* ---- queues ------------------------------------------------------------------------------ */
/* The three small queues (acks, parameter answers, notes) share one discipline: the slot for a
 * new entry, or -1 (counted as dropped) when the queue is full. */
static int8_t mav_ring_push(uint8_t head, uint8_t *count, uint8_t size)
{
    if (*count >= size) {
        mav_inc(&mav.stats.tx_dropped);
        return -1;
    }
    return (int8_t)((head + (*count)++) % size);
}

/* The oldest entry of a queue sent: hc is the queue's head, its count the next byte, size a
 * power of two (mav_ring_check). Out of line: four copies inline were 62 B larger. */
static __attribute__((noinline)) void mav_ring_pop(uint8_t *hc, uint8_t size)
{
    hc[0] = (uint8_t)((hc[0] + 1u) & (size - 1u));
    hc[1]--;
}

/* Out of line: inlined into its three callers it was 64 B larger. */
static void __attribute__((noinline))
mav_queue_ack(uint16_t command, uint8_t result, int32_t param2, uint8_t sys, uint8_t comp)
{
    int8_t slot = mav_ring_push(mav.ack_head, &mav.ack_count, MAV_ACK_QUEUE);
    if (slot < 0) {
        return;
    }
    mav_ack_t *a = &mav.acks[slot];
    a->command = command;
    a->result = result;
    a->param2 = param2;
    a->target_system = sys;
    a->target_component = comp;
}

static void mav_queue_param(uint8_t id)
{
    for (uint8_t i = 0; i < mav.param_count; i++) {
        if (mav.params[(mav.param_head + i) % MAV_PARAM_QUEUE] == id) {
            return; /* already on its way */
        }
    }
    int8_t slot = mav_ring_push(mav.param_head, &mav.param_count, MAV_PARAM_QUEUE);
    if (slot >= 0) {
        mav.params[slot] = id;
    }
}

/* The parameter protocol's error answer (the STATUSTEXT says the same in words). */
static void mav_queue_param_error(int16_t index, uint8_t error, const mavlink_message_t *from)
{
    int8_t slot = mav_ring_push(mav.perr_head, &mav.perr_count, MAV_PERR_QUEUE);
    if (slot >= 0) {
        mav_perr_t *e = &mav.perrs[slot];
        e->index = index;
        e->error = error;
        e->target_system = from->sysid;
        e->target_component = from->compid;
    }
}

/* A refused set as MAV_PARAM_ERROR: a row with one allowed value is read-only, a ground-only
 * row while armed is not permitted, every other refusal is about the value. */
static uint8_t mav_param_error_of(param_result_t r, uint16_t id)
{
    if (r == PARAM_ERR_ARMED) {
        return MAV_PARAM_ERROR_PERMISSION_DENIED;
    }
    return (param_min(id) == param_max(id)) ? MAV_PARAM_ERROR_READ_ONLY
                                             : MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE;
}

static void mav_note(uint8_t kind, uint8_t code, uint8_t id, float value)
{
    int8_t slot = mav_ring_push(mav.note_head, &mav.note_count, MAV_NOTE_QUEUE);
    if (slot < 0) {
        if (kind != MAV_NOTE_TEXT && kind != MAV_NOTE_SAVED && kind != MAV_NOTE_SIGNING &&
            mav.refused_more < 255u) {
            mav.refused_more++; /* said later as "N more refused" */
        }
        return;
    }
    mav_note_t *n = &mav.notes[slot];
    n->kind = kind;
    n->code = code;
    n->id = id;
    n->value = value;
}

/* The notes without a number (most of them), and those whose number is a whole one: the
 * arguments and the conversion once here, not at every call. */
static __attribute__((noinline)) void mav_say(uint8_t kind, uint8_t code)
{
    mav_note(kind, code, 0, 0.0f);
}

static __attribute__((noinline)) void mav_note_n(uint8_t kind, uint8_t code, uint8_t id,
                                                 uint32_t n)
{
    mav_note(kind, code, id, (float)n);
}

/* ---- rates ------------------------------------------------------------------------------- */
/* Interval bounds per stream, us: the heartbeat stays 0.5-10 Hz (ground stations drop a vehicle
 * without it, and faster only costs link time); ATTITUDE up to 100 Hz, the rest up to 50 Hz;
 * nothing slower than once per 10 s except "off". */
static void mav_interval_bounds(uint8_t s, uint32_t *lo, uint32_t *hi)
{
    if (s == MAV_STREAM_HEARTBEAT) {
        *lo = 100000u;
        *hi = 2000000u;
    } else {
        *lo = (s == MAV_STREAM_ATTITUDE) ? 10000u : 20000u;
        *hi = 10000000u;
    }
}

/* An untrusted interval in us (finite and positive) into the stream's bounds, before any cast. */
static uint32_t mav_clamp_interval(uint8_t s, float us)
{
    uint32_t lo, hi;
    mav_interval_bounds(s, &lo, &hi);
    if (!(us >= (float)lo)) {
        return lo;
    }
    if (!(us <= (float)hi)) {
        return hi;
    }
    return (uint32_t)us;
}

/* A rate in Hz (parameter or REQUEST_DATA_STREAM) as an interval; not above 0: off. */
static uint32_t mav_rate_to_interval(uint8_t s, float hz)
{
    if (!(hz > 0.0f) || !isfinite(hz)) {
        return 0;
    }
    return mav_clamp_interval(s, (hz < 1e-3f) ? 1e9f : 1e6f / hz);
}

static uint32_t mav_default_interval(uint8_t s)
{
    switch (s) {
    case MAV_STREAM_HEARTBEAT:
        return 1000000u;
    case MAV_STREAM_ATTITUDE:
        return mav_rate_to_interval(s, param_values[P_MAV_RATE_ATT]);
    default:
        return mav_rate_to_interval(s, param_values[P_MAV_RATE_STR]);
    }
}

static void mav_set_interval(uint8_t s, uint32_t interval_us)
{
    bool was_off = mav.interval_us[s] == 0u;
    mav.interval_us[s] = interval_us;
    uint32_t at = mav.now_us + interval_us;
    if (was_off || (int32_t)(mav.next_us[s] - at) > 0) {
        mav.next_us[s] = at;
    }
}

static void mav_apply_param_rates(void)
{
    mav.rate_att = param_values[P_MAV_RATE_ATT];
    mav.rate_str = param_values[P_MAV_RATE_STR];
    for (uint8_t s = 0; s < MAV_STREAM_COUNT; s++) {
        if (!(mav.override_mask & (1u << s))) {
            mav_set_interval(s, mav_default_interval(s));
        }
    }
}

/* Everything this file derives from parameters, in one place: the system id and the default
 * stream rates, redone when a parameter changed (sets, loads, defaults: param_cache_stale). */
static void mav_apply_params(void)
{
    if (!param_cache_stale(&mav.params_seen, false)) {
        return;
    }
    mavlink_system.sysid = (uint8_t)param_values[P_MAV_SYSID];
    if (param_values[P_MAV_RATE_ATT] != mav.rate_att ||
        param_values[P_MAV_RATE_STR] != mav.rate_str) {
        mav_apply_param_rates();
    }
}

/* ---- init -------------------------------------------------------------------------------- */
void mav_init(void)
{
    memset(&mav, 0, sizeof(mav));
#if FC_ONBOARD_MAGCAL
    memset(&mav_gen_status, 0, sizeof(mav_gen_status));
#endif
    mav_rxp.state = MAV_P_IDLE;
#ifdef MAV_PARSE_CHECK
    memset(&mav_ref_msg, 0, sizeof(mav_ref_msg));
    memset(&mav_ref_status, 0, sizeof(mav_ref_status));
#endif
    MAV_TX_SEQ = 0;
    mav_auth_init();
    mav_linkq_init();
    mav.reply_credit = MAV_REPLY_BURST;
    mavlink_system.compid = MAV_COMPID;
    mav_setup_init();
    mav_apply_params(); /* mav is zeroed: an unbuilt cache, so this applies */
    mav_apply_param_rates(); /* the heartbeat's rate even when the parameters give none */
    mav_magcal_reset();
    /* Spread the first sends over one period so the streams do not all fall on one tick. */
    for (uint8_t s = 0; s < MAV_STREAM_COUNT; s++) {
        mav.next_us[s] = (mav.interval_us[s] / MAV_STREAM_COUNT) * s;
    }
}

const mav_stats_t *mav_stats(void)
{
    return &mav.stats;
}

uint32_t mav_stream_interval(uint8_t stream)
{
    return (stream < MAV_STREAM_COUNT) ? mav.interval_us[stream] : 0u;
}

/* One decode path: the received payload (zero-extended, as MAVLink 2 trims trailing zeros)
 * into the message's struct -- what every generated mavlink_msg_*_decode() does inline. */
static void __attribute__((noinline)) mav_decode(const mavlink_message_t *msg, void *out,
                                                  uint8_t len)
{
    uint8_t n = (msg->len < len) ? msg->len : len;
    memset(out, 0, len);
    memcpy(out, _MAV_PAYLOAD(msg), n);
}

/* Every payload this file receives. */
typedef union {
    mavlink_heartbeat_t hb;
    mavlink_set_mode_t sm;
    mavlink_param_request_read_t prr;
    mavlink_param_request_list_t prl;
    mavlink_param_set_t ps;
    mavlink_mission_request_list_t mrl;
    mavlink_request_data_stream_t rds;
    mavlink_rc_channels_override_t rco;
    mavlink_command_int_t ci;
    mavlink_command_long_t cl;
    mavlink_command_ack_t ack;
    mavlink_set_attitude_target_t sat;
    mavlink_setup_signing_t ss;
    uint32_t align; /* the packed structs align to 1: q, key and the like are read in place */
} mav_rx_t;

/* A received frame's payload into *u and its row (MAV_RX_*) when it is for us (as its table
 * entry says how it names its addressee); -1 when not, or for a message outside the table. */
static __attribute__((noinline)) int8_t mav_open(const mavlink_message_t *msg, mav_rx_t *u)
{
    mav_entry_t e;
    int8_t row = mav_entry_find(msg->msgid, &e);
    if (row < 0) {
        return -1;
    }
    mav_decode(msg, u, e.max_len);
    uint8_t mode = (uint8_t)(e.target >> 6);
    if (mode == MAV_TGT_NONE) {
        return row;
    }
    const uint8_t *t = (const uint8_t *)u + (e.target & 0x3Fu);
    if (t[0] != mavlink_system.sysid && !(mode == MAV_TGT_ANY && t[0] == 0u)) {
        return -1;
    }
    return (mode == MAV_TGT_SYS || t[1] == 0u || t[1] == MAV_COMPID) ? row : -1;
}

/* ---- handlers ---------------------------------------------------------------------------- */
static bool mav_armed(void)
{
    return arm_is_armed(&fc_state()->arm);
}

/* Index of a parameter named in a message (16 chars, maybe unterminated); an unknown name is
 * answered with PARAM_ERROR (DOES_NOT_EXIST) and a STATUSTEXT, and gives -1. */
static int16_t mav_param_lookup(const char *param_id, const mavlink_message_t *from)
{
    char name[PARAM_NAME_LEN + 1];
    memcpy(name, param_id, PARAM_NAME_LEN);
    name[PARAM_NAME_LEN] = '\0';
    int16_t id = param_find(name);
    if (id < 0) {
        memcpy(mav.unknown_name, name, sizeof(name));
        mav_say(MAV_NOTE_PARAM_UNKNOWN, 0);
        mav_queue_param_error(-1, MAV_PARAM_ERROR_DOES_NOT_EXIST, from);
    }
    return id;
}

static void mav_handle_param_set(const mavlink_param_set_t *p, const mavlink_message_t *msg)
{
    int16_t id = mav_param_lookup(p->param_id, msg);
    if (id < 0) {
        return;
    }
    /* Values are C-cast into the float field for every type (MAVProxy, ArduPilot style); the
     * type named must be the parameter's own (INT32 for integers, REAL32 for the rest). */
    uint8_t want = (param_type((uint16_t)id) == PARAM_T_INT) ? MAV_PARAM_TYPE_INT32
                                                              : MAV_PARAM_TYPE_REAL32;
    param_result_t r = (p->param_type == want) ? param_set((uint16_t)id, p->param_value)
                                              : PARAM_ERR_TYPE;
    mav_queue_param((uint8_t)id); /* the value now in force, refused or not */
    if (r != PARAM_OK) {
        mav_note(MAV_NOTE_PARAM_REFUSED, (uint8_t)r, (uint8_t)id, p->param_value);
        mav_queue_param_error(id, mav_param_error_of(r, (uint16_t)id), msg);
    }
}

static void mav_handle_param_read(const mavlink_param_request_read_t *p,
                                  const mavlink_message_t *msg)
{
    if (p->param_index >= 0) {
        if (p->param_index < (int16_t)PARAM_COUNT) {
            mav_queue_param((uint8_t)p->param_index);
        } else {
            mav_note_n(MAV_NOTE_PARAM_INDEX, 0, 0, (uint16_t)p->param_index);
            mav_queue_param_error(p->param_index, MAV_PARAM_ERROR_DOES_NOT_EXIST, msg);
        }
        return;
    }
    int16_t id = mav_param_lookup(p->param_id, msg);
    if (id < 0) {
        return;
    }
    mav_queue_param((uint8_t)id);
}

static bool mav_set_mode(uint32_t custom_mode, uint8_t sysid, uint32_t now_us)
{
    if (custom_mode != (uint32_t)FC_MODE_STABILIZE && custom_mode != (uint32_t)FC_MODE_OFFBOARD) {
        return false;
    }
    fc_mode_result_t r = fc_set_mode((fc_mode_t)custom_mode, sysid, now_us);
    bool ok = r == FC_MODE_OK;
    if (!ok) {
        mav_say(MAV_NOTE_TEXT, r == FC_MODE_REFUSED_DISARMED   ? MAV_T_MODE_REFUSED
                 : r == FC_MODE_REFUSED_OWNED    ? MAV_T_MODE_OWNED
                 : r == FC_MODE_REFUSED_FAILSAFE ? MAV_T_MODE_FAILSAFE
                                                 : MAV_T_MODE_NOT_GCS);
    } else {
        mav_say(MAV_NOTE_TEXT, custom_mode ? MAV_T_MODE_OFFB : MAV_T_MODE_STAB);
    }
    return ok;
}

static uint8_t mav_cmd_storage(const mav_cmd_t *c, uint32_t now_us)
{
    if (mav_armed()) {
        mav_say(MAV_NOTE_TEXT, MAV_T_STORAGE_ARMED);
        return MAV_RESULT_DENIED;
    }
    int32_t action = c->w[0];
    if (action == 0) {
        param_load_t r = param_load(); /* with no intact copy no value changes */
        if (r != PARAM_LOAD_OK && r != PARAM_LOAD_PARTIAL) {
            mav_say(MAV_NOTE_LOAD_FAILED, (uint8_t)r);
            return MAV_RESULT_FAILED;
        }
        mav_say(MAV_NOTE_TEXT, MAV_T_LOADED);
    } else if (action == 1) {
        param_save_t s = param_save_verified(now_us); /* written and read back */
        if (s == PARAM_SAVE_TOO_SOON) {
            mav_say(MAV_NOTE_TEXT, MAV_T_SAVE_SOON);
            return MAV_RESULT_TEMPORARILY_REJECTED;
        }
        if (s != PARAM_SAVE_OK && s != PARAM_SAVE_UNCHANGED) {
            mav_say(MAV_NOTE_TEXT, MAV_T_SAVE_FAILED);
            return MAV_RESULT_FAILED;
        }
        if (s == PARAM_SAVE_UNCHANGED) {
            mav_say(MAV_NOTE_TEXT, MAV_T_SAVE_SAME);
        } else {
            mav_note_n(MAV_NOTE_SAVED, 0, 0, PARAM_COUNT);
        }
    } else if (action == 2) {
        param_init_defaults();
        mav_say(MAV_NOTE_TEXT, MAV_T_RESET);
    } else {
        return MAV_RESULT_UNSUPPORTED;
    }
    return MAV_RESULT_ACCEPTED; /* rates and sysid follow in the next mav_tick */
}

static uint8_t mav_cmd_calibration(const mav_cmd_t *c, uint32_t now_us, int32_t *param2)
{
    uint8_t setup_result;
    if (mav_setup_command(c, now_us, &setup_result, param2)) {
        return setup_result; /* six-position accelerometer, ESC calibration */
    }
    /* Gyro (param1 = 1) and board level (param5 = 2, what "level horizon" sends) only: every
     * other parameter 0 (NaN is not). */
    for (uint8_t i = 0; i < 7u; i++) {
        int32_t v = c->w[i];
        if (v != 0 && !(i == 0u && v == 1) && !(i == 4u && v == 2)) {
            return MAV_RESULT_UNSUPPORTED;
        }
    }
    bool gyro = c->w[0] == 1;
    bool level = c->w[4] == 2;
    if (!gyro && !level) {
        return MAV_RESULT_UNSUPPORTED;
    }
    if (mav_armed()) {
        mav_say(MAV_NOTE_TEXT, MAV_T_CAL_ARMED);
        return MAV_RESULT_DENIED;
    }
    /* Both run in the background; the result comes as a STATUSTEXT (calibrated / failed). The
     * level calibration includes the gyro one. */
    if (level ? !fc_level_calibrate(now_us) : !fc_gyro_calibrate(now_us)) {
        mav_say(MAV_NOTE_TEXT, level ? MAV_T_LEVEL_REFUSED : MAV_T_GYRO_REFUSED);
        return MAV_RESULT_DENIED;
    }
    return MAV_RESULT_ACCEPTED;
}

static uint8_t mav_cmd_interval(const mav_cmd_t *c)
{
    if (c->w[0] < 0) {
        return MAV_RESULT_DENIED; /* NaN, negative, fractional or beyond 24 bits */
    }
    int8_t s = mav_stream_of((uint32_t)c->w[0]);
    if (s < 0) {
        return MAV_RESULT_UNSUPPORTED;
    }
    float us = c->p[1];
    if (!isfinite(us)) {
        return MAV_RESULT_DENIED;
    }
    uint8_t bit = (uint8_t)(1u << s);
    uint32_t interval;
    if (us < 0.0f) {
        if (s == MAV_STREAM_HEARTBEAT) {
            return MAV_RESULT_DENIED; /* without heartbeats the ground station loses us */
        }
        interval = 0;
    } else if (us == 0.0f) {
        bit = 0; /* back to the parameters' rate */
        mav.override_mask &= (uint8_t)~(1u << s);
        interval = mav_default_interval((uint8_t)s);
    } else {
        interval = mav_clamp_interval((uint8_t)s, us);
    }
    mav.override_mask |= bit;
    mav_set_interval((uint8_t)s, interval);
    return MAV_RESULT_ACCEPTED;
}

static uint8_t mav_cmd_request(uint32_t msgid)
{
    int8_t s = (msgid == MAVLINK_MSG_ID_AUTOPILOT_VERSION) ? (int8_t)MAV_ONESHOT_AUTOPILOT_VERSION
                                                            : mav_stream_of(msgid);
    if (s < 0) {
        return MAV_RESULT_UNSUPPORTED;
    }
    mav.oneshot_mask |= (uint16_t)(1u << s);
    return MAV_RESULT_ACCEPTED;
}

static void mav_handle_command(const mav_cmd_t *c, uint8_t sys, uint8_t comp, uint32_t now)
{
    mav.gcs_sysid = sys;
    mav.gcs_compid = comp;
    uint8_t result = MAV_RESULT_UNSUPPORTED;
    int32_t param2 = 0;
    switch (c->command) {
    case MAV_CMD_COMPONENT_ARM_DISARM: {
        int32_t arm = c->w[0];
        if (arm != 0 && arm != 1) {
            result = MAV_RESULT_DENIED;
            break;
        }
        if (arm == 1) {
            mav_setup_arming_attempt(); /* a motor test or ESC calibration stops here */
        }
        arm_result_t r = fc_arm_request(arm == 1, c->p[1], now); /* refusals: STATUSTEXT */
        param2 = (int32_t)r;
        result = (r == ARM_OK) ? MAV_RESULT_ACCEPTED
                 : (r == ARM_REFUSED_CALIBRATING) ? MAV_RESULT_TEMPORARILY_REJECTED
                                                  : MAV_RESULT_DENIED;
        break;
    }
    case MAV_CMD_PREFLIGHT_CALIBRATION:
        result = mav_cmd_calibration(c, now, &param2);
        break;
    case MAV_CMD_PREFLIGHT_STORAGE:
        result = mav_cmd_storage(c, now);
        break;
    case MAV_CMD_REQUEST_MESSAGE: /* a 24-bit id: whole numbers reach 0xFFFFFF */
        result = (c->w[0] >= 0) ? mav_cmd_request((uint32_t)c->w[0]) : MAV_RESULT_DENIED;
        break;
    case MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
        result = mav_cmd_request(MAVLINK_MSG_ID_AUTOPILOT_VERSION);
        break;
    case MAV_CMD_SET_MESSAGE_INTERVAL:
        result = mav_cmd_interval(c);
        break;
    case MAV_CMD_GET_MESSAGE_INTERVAL: {
        int32_t msgid = c->w[0];
        if (msgid < 0 || msgid > 0xFFFF) { /* MESSAGE_INTERVAL has a 16-bit id */
            result = MAV_RESULT_DENIED;
            break;
        }
        int8_t s = mav_stream_of(msgid);
        mav.interval_due = true;
        mav.interval_msgid = (uint16_t)msgid;
        mav.interval_value = (s < 0) ? 0 /* not available */
                             : (mav.interval_us[s] == 0u) ? -1
                                                          : (int32_t)mav.interval_us[s];
        result = MAV_RESULT_ACCEPTED;
        break;
    }
    case MAV_CMD_DO_SET_MODE: {
        uint32_t mode = (uint32_t)c->w[1]; /* not whole or below 0: beyond FC_MODE_OFFBOARD */
        result = (mode <= (uint32_t)FC_MODE_OFFBOARD && mav_set_mode(mode, sys, now))
                     ? MAV_RESULT_ACCEPTED
                     : MAV_RESULT_DENIED;
        break;
    }
    default:
        if (!mav_magcal_command(c->command, c->p, now, &result)) { /* compass calibration */
            (void)mav_setup_command(c, now, &result, &param2);
        }
        break;
    }
    mav_queue_ack(c->command, result, param2, sys, comp);
}

static void mav_handle_request_data_stream(const mavlink_request_data_stream_t *r)
{
    uint8_t mask = 0;
    switch (r->req_stream_id) {
    case MAV_DATA_STREAM_ALL:
        mask = (uint8_t)(((1u << MAV_STREAM_COUNT) - 1u) & ~(1u << MAV_STREAM_HEARTBEAT));
        break;
    case MAV_DATA_STREAM_RAW_SENSORS:
        mask = (1u << MAV_STREAM_RAW_IMU) | (1u << MAV_STREAM_SCALED_IMU);
        break;
    case MAV_DATA_STREAM_EXTENDED_STATUS:
        mask = 1u << MAV_STREAM_SYS_STATUS;
        break;
    case MAV_DATA_STREAM_RC_CHANNELS:
        mask = (1u << MAV_STREAM_RC_CHANNELS) | (1u << MAV_STREAM_SERVO_OUTPUT);
        break;
    case MAV_DATA_STREAM_EXTRA1:
        mask = (1u << MAV_STREAM_ATTITUDE) | (1u << MAV_STREAM_ATTITUDE_TARGET);
        break;
    default:
        return;
    }
    /* stop, or a rate of 0: off (mav_rate_to_interval gives 0 for a rate not above 0) */
    float hz = r->start_stop ? (float)r->req_message_rate : 0.0f;
    uint8_t bit = 1u;
    for (uint8_t s = 0; s < MAV_STREAM_COUNT; s++, bit = (uint8_t)(bit << 1)) {
        if (mask & bit) {
            mav.override_mask |= bit;
            mav_set_interval(s, mav_rate_to_interval(s, hz));
        }
    }
}

static void mav_handle_attitude_target(const mavlink_set_attitude_target_t *t,
                                       const mavlink_message_t *msg, uint32_t now_us)
{
    /* body_roll .. body_yaw_rate, in place (mav_rx_t aligns them) */
    const float *rates = (const float *)(const void *)((const uint8_t *)t +
                                                       offsetof(mavlink_set_attitude_target_t,
                                                                body_roll_rate));
    offb_result_t r =
        fc_offboard_setpoint(t->q, rates, t->thrust, t->type_mask, msg->sysid, now_us);
    if (r != OFFB_OK) {
        /* A refused stream would flood the link: say it on change, else once a second. */
        if (r != mav.offb_last_refusal || (uint32_t)(now_us - mav.offb_refusal_us) > 1000000u) {
            mav_say(MAV_NOTE_OFFBOARD, (uint8_t)r);
            mav.offb_refusal_us = now_us;
        }
    }
    mav.offb_last_refusal = (uint8_t)r;
}

static void mav_handle_setup_signing(const mavlink_setup_signing_t *m)
{
    mav_auth_setup_t r = mav_auth_setup(m->secret_key, m->initial_timestamp);
    mav_say(MAV_NOTE_SIGNING, r == MAV_AUTH_SETUP_SET       ? MAV_SIGN_SET
             : r == MAV_AUTH_SETUP_CLEARED ? MAV_SIGN_CLEARED
                                           : MAV_SIGN_ARMED);
}

/* A state-changing message from a peer that is not the commanding ground station: commands
 * are acknowledged DENIED, a PARAM_SET is answered with the unchanged value, and a STATUSTEXT
 * (at most once a second) says why. */
static void mav_refuse(const mavlink_message_t *msg, const mav_auth_msg_t *am, uint32_t now_us)
{
    bool cmd = msg->msgid == MAVLINK_MSG_ID_COMMAND_LONG || msg->msgid == MAVLINK_MSG_ID_COMMAND_INT;
    if (cmd || msg->msgid == MAVLINK_MSG_ID_PARAM_SET) {
        mav_rx_t u;
        if (mav_open(msg, &u) < 0) {
            return;
        }
        if (cmd) {
            mav_queue_ack(am->command, MAV_RESULT_DENIED, 0, msg->sysid, msg->compid);
        } else {
            int16_t id = mav_param_lookup(u.ps.param_id, msg);
            if (id >= 0) {
                mav_queue_param((uint8_t)id); /* the value in force, unchanged */
                mav_queue_param_error(id, MAV_PARAM_ERROR_PERMISSION_DENIED, msg);
            }
        }
    }
    if (mav_auth_should_say(msg->sysid, now_us)) {
        mav_note_n(MAV_NOTE_AUTH, 0, msg->sysid, mav_auth_gcs());
    }
}

static void mav_handle(const mavlink_message_t *msg, uint32_t now_us)
{
    mav_rx_t u;
    switch (mav_open(msg, &u)) { /* -1: not for us */
    case MAV_RX_PARAM_REQUEST_LIST:
        mav.list_active = true; /* a new request restarts the download */
        mav.list_next = 0;
        break;
    case MAV_RX_PARAM_REQUEST_READ:
        mav_handle_param_read(&u.prr, msg);
        break;
    case MAV_RX_PARAM_SET:
        mav_handle_param_set(&u.ps, msg);
        break;
    case MAV_RX_COMMAND_LONG:
    case MAV_RX_COMMAND_INT: {
        mav_cmd_t cmd;
        memcpy(cmd.p, &u, sizeof(cmd.p)); /* COMMAND_LONG's param1 .. param7 */
        cmd.command = u.cl.command;
        if (msg->msgid == MAVLINK_MSG_ID_COMMAND_INT) { /* param1 .. param4 the same */
            cmd.command = u.ci.command;
            cmd.p[4] = (float)u.ci.x;
            cmd.p[5] = (float)u.ci.y;
            cmd.p[6] = u.ci.z;
        }
        mav_setup_cmd_whole(&cmd);
        mav_handle_command(&cmd, msg->sysid, msg->compid, now_us);
        break;
    }
    case MAV_RX_MISSION_REQUEST_LIST:
        mav.mission_count_due = true;
        mav.mission_target_sys = msg->sysid;
        mav.mission_target_comp = msg->compid;
        mav.mission_type = u.mrl.mission_type;
        break;
    case MAV_RX_REQUEST_DATA_STREAM:
        mav_handle_request_data_stream(&u.rds);
        break;
    case MAV_RX_SET_MODE:
        (void)mav_set_mode(u.sm.custom_mode, msg->sysid, now_us);
        break;
    case MAV_RX_SET_ATTITUDE_TARGET:
        mav_handle_attitude_target(&u.sat, msg, now_us);
        break;
    case MAV_RX_SETUP_SIGNING:
        mav_handle_setup_signing(&u.ss);
        break;
    case MAV_RX_HEARTBEAT:
        fc_gcs_heartbeat(msg->sysid, now_us); /* the offboard owner's link watchdog */
        if (mav_auth_gcs() == 0u || msg->sysid == mav_auth_gcs()) {
            mav_setup_heartbeat(now_us); /* the commanding station's link: motor procedures */
        }
        break;
    case MAV_RX_COMMAND_ACK:
        mav_setup_gcs_ack(u.ack.command, u.ack.result, now_us);
        break;
    default:
        /* RC_CHANNELS_OVERRIDE (the SIL server takes it before the firmware sees it; a board
         * has real sticks): nothing to do. */
        break;
    }
}

/* What the gate looks at in a frame. */
static void __attribute__((noinline)) mav_auth_describe(const mavlink_message_t *msg,
                                                       mav_auth_msg_t *am)
{
    am->msgid = msg->msgid;
    am->command = 0;
    am->sysid = msg->sysid;
    am->compid = msg->compid;
    if (msg->msgid == MAVLINK_MSG_ID_COMMAND_LONG) {
        am->command = mavlink_msg_command_long_get_command(msg);
    } else if (msg->msgid == MAVLINK_MSG_ID_COMMAND_INT) {
        am->command = mavlink_msg_command_int_get_command(msg);
    }
}

/* What the authorisation gate said about a frame: handle it, leave it to the verifier, or
 * refuse it. A sender that is not MAV_GCS_SYSID gets DENIED / the unchanged value (mav_refuse);
 * a signing refusal gets a STATUSTEXT at most once a second ("(+N more)" counts the rest). */
static void mav_gate(const mavlink_message_t *m, const mav_auth_msg_t *am, mav_auth_verdict_t v)
{
    /* read once: mav is reloaded after every call the handlers make, 4 lds a time */
    const uint32_t now = mav.now_us;
    if (v == MAV_AUTH_ALLOW) {
        mav_handle(m, now);
        return;
    }
    if (v == MAV_AUTH_PENDING) {
        return;
    }
    mav_inc(&mav.stats.rx_refused);
    if (v == MAV_AUTH_NOT_GCS) {
        mav_refuse(m, am, now);
        return;
    }
    if (mav.auth_note_us != 0u && (uint32_t)(now - mav.auth_note_us) < 1000000u) {
        if (mav.auth_more < 255u) {
            mav.auth_more++;
        }
        return;
    }
    mav.auth_note_us = now | 1u; /* 0 means "never" */
    mav_note_n(MAV_NOTE_SIGN_REFUSED, (uint8_t)v, mav.auth_more, m->msgid);
    mav.auth_more = 0;
}

/* ---- the receiver's parser ---------------------------------------------------------------- */
/* A byte-at-a-time MAVLink 1/2 framer into m_mavlink_buffer, with the generated parser's
 * outcomes byte for byte (its 17-byte status and ~800 B of inline code replaced by two bytes):
 * a length above MAVLINK_MAX_PAYLOAD_LEN or an unknown incompat flag drops the frame (a parse
 * error); a message outside the table or a checksum mismatch ends as BAD_CRC; a short payload is
 * zero-filled up to the message's length; a signed frame's 13 signature bytes follow the
 * checksum (checked by mav_auth.c), and a signed frame with a bad checksum reports BAD_CRC at its
 * checksum and again after its signature, as the generated parser did. */

static uint8_t mav_parse(uint8_t c)
{
    mavlink_message_t *m = &m_mavlink_buffer[0];
    uint8_t st = mav_rxp.state;
    uint8_t r = MAVLINK_FRAMING_INCOMPLETE;
    switch (st) {
    case MAV_P_IDLE:
        if (c == MAVLINK_STX || c == MAVLINK_STX_MAVLINK1) {
            m->len = 0;
            m->magic = c;
            mavlink_start_checksum(m);
            st = MAV_P_LEN;
        }
        break;
    case MAV_P_LEN:
        if (c > MAVLINK_MAX_PAYLOAD_LEN) {
            st = MAV_P_IDLE;
            r = MAV_PARSE_DROP;
            break;
        }
        m->len = c;
        mav_rxp.idx = 0;
        mavlink_update_checksum(m, c);
        if (m->magic == MAVLINK_STX_MAVLINK1) {
            m->incompat_flags = 0;
            m->compat_flags = 0;
            st = MAV_P_SEQ;
        } else {
            st = MAV_P_INCOMPAT;
        }
        break;
    case MAV_P_INCOMPAT:
        m->incompat_flags = c;
        if ((c & ~MAVLINK_IFLAG_MASK) != 0) {
            st = MAV_P_IDLE;
            r = MAV_PARSE_DROP;
            break;
        }
        mavlink_update_checksum(m, c);
        st = MAV_P_COMPAT;
        break;
    case MAV_P_COMPAT:
    case MAV_P_SEQ:
    case MAV_P_SYSID:
    case MAV_P_COMPID:
        /* compat_flags, seq, sysid, compid: consecutive bytes of the frame (mav_rx_hdr_check),
         * received in the order of these states */
        ((uint8_t *)m + offsetof(mavlink_message_t, compat_flags))[st - MAV_P_COMPAT] = c;
        mavlink_update_checksum(m, c);
        st++;
        break;
    case MAV_P_MSGID0:
    case MAV_P_MSGID1:
    case MAV_P_MSGID2:
        if (st == MAV_P_MSGID0) {
            m->msgid = c;
        } else {
            m->msgid |= (uint32_t)c << (st == MAV_P_MSGID1 ? 8 : 16);
        }
        mavlink_update_checksum(m, c);
        if (st == MAV_P_MSGID2 || m->magic == MAVLINK_STX_MAVLINK1) {
            st = m->len > 0u ? MAV_P_PAYLOAD : MAV_P_CK0;
        } else {
            st++;
        }
        break;
    case MAV_P_PAYLOAD:
        _MAV_PAYLOAD_NON_CONST(m)[mav_rxp.idx++] = (char)c;
        mavlink_update_checksum(m, c);
        if (mav_rxp.idx == m->len) {
            st = MAV_P_CK0;
        }
        break;
    case MAV_P_CK0: {
        mav_entry_t e;
        m->ck[0] = c;
        st = MAV_P_CK1_BAD;
        if (mav_entry_find(m->msgid, &e) >= 0) {
            mavlink_update_checksum(m, e.crc_extra);
            if (c == (uint8_t)m->checksum) {
                st = MAV_P_CK1;
            }
            uint8_t fill = e.max_len < MAVLINK_MAX_PAYLOAD_LEN ? e.max_len : MAVLINK_MAX_PAYLOAD_LEN;
            if (mav_rxp.idx < fill) {
                memset(&_MAV_PAYLOAD_NON_CONST(m)[mav_rxp.idx], 0, (size_t)(fill - mav_rxp.idx));
            }
        }
        break;
    }
    case MAV_P_CK1:
    case MAV_P_CK1_BAD:
        m->ck[1] = c;
        r = (st == MAV_P_CK1 && c == (uint8_t)(m->checksum >> 8)) ? MAVLINK_FRAMING_OK
                                                                   : MAVLINK_FRAMING_BAD_CRC;
        st = MAV_P_IDLE;
        if ((m->incompat_flags & MAVLINK_IFLAG_SIGNED) != 0u) {
            mav_rxp.idx = 0;
            if (r == MAVLINK_FRAMING_OK) {
                st = MAV_P_SIG;
                r = MAVLINK_FRAMING_INCOMPLETE;
            } else {
                st = MAV_P_SIG_BAD;
            }
        }
        break;
    default: /* MAV_P_SIG, MAV_P_SIG_BAD */
        m->signature[mav_rxp.idx++] = c;
        if (mav_rxp.idx == MAVLINK_SIGNATURE_BLOCK_LEN) {
            r = st == MAV_P_SIG ? MAVLINK_FRAMING_OK : MAVLINK_FRAMING_BAD_CRC;
            st = MAV_P_IDLE;
        }
        break;
    }
    mav_rxp.state = st;
    return r;
}

#ifdef MAV_PARSE_CHECK
/* The fuzz build (firmware/fuzz/fuzz.mk) runs the generated parser beside mav_parse on every
 * byte and stops at the first difference in outcome or frame: mav_parse stands in for it and
 * claims its outcomes byte for byte. */
#include <stdio.h>
#include <stdlib.h>
static void mav_parse_check(uint8_t c, uint8_t r)
{
    mavlink_status_t rs;
    uint8_t ref = mavlink_frame_char_buffer(&mav_ref_msg, &mav_ref_status, c, NULL, &rs);
    if (rs.packet_rx_drop_count != 0u) {
        ref = MAV_PARSE_DROP;
    }
    const mavlink_message_t *m = &m_mavlink_buffer[0];
    const mavlink_message_t *g = &mav_ref_msg;
    bool same = r == ref;
    if (same && (r == MAVLINK_FRAMING_OK || r == MAVLINK_FRAMING_BAD_CRC)) {
        mav_entry_t e;
        uint8_t n = m->len;
        if (mav_entry_find(m->msgid, &e) >= 0 && e.max_len > n) {
            n = e.max_len < MAVLINK_MAX_PAYLOAD_LEN ? e.max_len : MAVLINK_MAX_PAYLOAD_LEN;
        }
        same = m->magic == g->magic && m->len == g->len &&
               m->incompat_flags == g->incompat_flags && m->compat_flags == g->compat_flags &&
               m->seq == g->seq && m->sysid == g->sysid && m->compid == g->compid &&
               m->msgid == g->msgid && m->ck[0] == g->ck[0] && m->ck[1] == g->ck[1] &&
               memcmp(_MAV_PAYLOAD(m), _MAV_PAYLOAD(g), n) == 0;
        /* The signature counts where the verifier reads it: on a whole frame (a signed frame
         * with a bad checksum is reported before its signature has arrived). */
        if (same && r == MAVLINK_FRAMING_OK && (m->incompat_flags & MAVLINK_IFLAG_SIGNED) != 0u) {
            same = memcmp(m->signature, g->signature, MAVLINK_SIGNATURE_BLOCK_LEN) == 0;
        }
    }
    if (!same) {
        fprintf(stderr, "mav_parse: outcome %u where the generated parser gives %u (msgid %lu)\n",
                (unsigned)r, (unsigned)ref, (unsigned long)g->msgid);
        abort();
    }
}
#endif

static void mav_rx(uint32_t now_us)
{
    uint8_t buf[16];
    uint16_t total = 0;
    while (total < MAV_RX_BYTES_PER_TICK) {
        uint16_t n = hal_uart_read(buf, sizeof(buf));
        if (n == 0) {
            break;
        }
        total = (uint16_t)(total + n);
        for (uint16_t i = 0; i < n; i++) {
            uint8_t r = mav_parse(buf[i]);
#ifdef MAV_PARSE_CHECK
            mav_parse_check(buf[i], r);
#endif
            const mavlink_message_t *m = &m_mavlink_buffer[0];
            if (r == MAV_PARSE_DROP) {
                mav_inc(&mav.stats.rx_errors); /* oversized payload or bad flags */
                mav_linkq_error(now_us);
            }
            if (r == MAVLINK_FRAMING_OK) {
                mav_inc(&mav.stats.rx_frames);
                mav_linkq_frame(m->sysid, m->compid, m->seq, now_us);
                mav_auth_msg_t am;
                mav_auth_describe(m, &am);
                mav_gate(m, &am, mav_auth_gate(m, &am));
            } else if (r == MAVLINK_FRAMING_BAD_CRC) {
                mav_entry_t e;
                if (mav_entry_find(m->msgid, &e) >= 0) {
                    mav_inc(&mav.stats.rx_crc_errors);
                    mav_linkq_error(now_us);
                } else {
                    /* Outside the dialect: no CRC extra to check it with, but its sequence
                     * number is the sender's, so it is not loss. */
                    mav_inc(&mav.stats.rx_unknown);
                    mav_linkq_frame(m->sysid, m->compid, m->seq, now_us);
                }
            }
        }
    }
}

/* ---- senders ----------------------------------------------------------------------------- */
/* Every payload this file sends. */
typedef union {
    mavlink_heartbeat_t hb;
    mavlink_sys_status_t sys;
    mavlink_attitude_t att;
    mavlink_raw_imu_t raw;
    mavlink_rc_channels_t rc;
    mavlink_servo_output_raw_t servo;
    mavlink_attitude_target_t tgt;
    mavlink_scaled_imu_t imu;
    mavlink_autopilot_version_t ver;
    mavlink_statustext_t text;
    mavlink_param_value_t pv;
    mavlink_command_ack_t ack;
    mavlink_mission_count_t mc;
    mavlink_message_interval_t mi;
    mavlink_command_long_t cl;
    mavlink_param_error_t perr;
} mav_payload_t;

/* A frame as it goes on the wire, filled on the stack: the header, the payload struct (the
 * structs are the little-endian wire layout) and room for the checksum behind the longest
 * payload. Built in one buffer, the frame is checksummed in one pass and written to the UART
 * ring in one call (three calls a frame and a call a CRC byte were ~600 cycles a tick). The pad
 * puts the header right before the payload where the payload is aligned (1 B on the AVR, 6 on
 * a 64-bit host). */
typedef struct {
    char c;
    mav_payload_t u;
} mav_payload_align_t;
enum {
    MAV_PAYLOAD_ALIGN = offsetof(mav_payload_align_t, u),
    MAV_FRAME_PAD = MAV_PAYLOAD_ALIGN - MAVLINK_NUM_HEADER_BYTES % MAV_PAYLOAD_ALIGN
};
typedef struct {
    uint8_t pad[MAV_FRAME_PAD];
    uint8_t hdr[MAVLINK_NUM_HEADER_BYTES];
    mav_payload_t u;
    uint8_t ck[MAVLINK_NUM_CHECKSUM_BYTES];
} mav_frame_t;
typedef char mav_frame_layout_check[(offsetof(mav_frame_t, u) ==
                                     offsetof(mav_frame_t, hdr) + MAVLINK_NUM_HEADER_BYTES)
                                        ? 1
                                        : -1];

/* CRC-16/MCRF4XX over a block (the frame CRC). On the AVR avr-libc's _crc_ccitt_update, inlined
 * in this one loop (as a function it cost a call per byte). */
#ifdef __AVR__
static __inline__ uint16_t _crc_ccitt_update(uint16_t crc, uint8_t data)
    __attribute__((always_inline));
#endif
static uint16_t mav_crc_block(uint16_t crc, const uint8_t *p, uint8_t n)
{
    while (n-- != 0u) {
#ifdef __AVR__
        crc = _crc_ccitt_update(crc, *p++);
#else
        crc_accumulate(*p++, &crc);
#endif
    }
    return crc;
}

/* One send path for every message, framed by one out-of-line function (the generated
 * mavlink_msg_*_send() functions take every field as an argument and were inlined per message:
 * this path was 2.3 KB smaller on the AVR). The frame _mav_finalize_message_chan_send() writes,
 * without its MAVLink 1 and signing branches (this board sends neither): STX, header, payload
 * without its trailing zeros, CRC over header, payload and the message's CRC extra. */
static void __attribute__((noinline)) mav_send(mav_frame_t *f, uint32_t msgid, uint8_t len,
                                                uint8_t crc_extra)
{
    /* header, payload and checksum are contiguous bytes of the frame */
    uint8_t *b = (uint8_t *)f + offsetof(mav_frame_t, hdr);
    while (len > 1u && b[MAVLINK_NUM_HEADER_BYTES + len - 1u] == 0u) {
        len--;
    }
    b[0] = MAVLINK_STX;
    b[1] = len;
    b[2] = 0;
    b[3] = 0;
    b[4] = MAV_TX_SEQ++;
    b[5] = mavlink_system.sysid;
    b[6] = mavlink_system.compid;
    b[7] = (uint8_t)msgid;
    b[8] = (uint8_t)(msgid >> 8);
    b[9] = (uint8_t)(msgid >> 16);
    uint8_t n = (uint8_t)(MAVLINK_CORE_HEADER_LEN + len);
    b[1u + n] = crc_extra; /* checksummed behind the payload, then overwritten by the CRC */
    uint16_t crc = mav_crc_block(X25_INIT_CRC, &b[1], (uint8_t)(n + 1u));
    b[1u + n] = (uint8_t)crc;
    b[2u + n] = (uint8_t)(crc >> 8);
    /* mav_room() checked the whole frame fits: this never truncates. */
    mav.stats.tx_bytes += hal_uart_write(b, (uint16_t)(n + 3u));
}
#define MAV_SEND(NAME, frame)                                                            \
    mav_send((frame), MAVLINK_MSG_ID_##NAME, MAVLINK_MSG_ID_##NAME##_LEN,               \
             MAVLINK_MSG_ID_##NAME##_CRC)

static void mav_send_statustext(uint8_t severity, mav_text_t *t)
{
    mav_frame_t fr;
    memset(&fr.u.text, 0, sizeof(fr.u.text));
    fr.u.text.severity = severity;
    memcpy(fr.u.text.text, t->s, t->n);
    MAV_SEND(STATUSTEXT, &fr);
}

static void mav_send_param(uint8_t id)
{
    mav_frame_t fr;
    mavlink_param_value_t *y = &fr.u.pv;
    char name[PARAM_NAME_LEN + 1];
    param_name(id, name);
    memcpy(y->param_id, name, PARAM_NAME_LEN);
    y->param_value = param_values[id];
    y->param_count = PARAM_COUNT;
    y->param_index = id;
    y->param_type = (param_type(id) == PARAM_T_INT) ? MAV_PARAM_TYPE_INT32
                                                     : MAV_PARAM_TYPE_REAL32;
    MAV_SEND(PARAM_VALUE, &fr);
}

static uint8_t mav_system_status(const fc_t *f, bool armed)
{
    if (f->calibrating) {
        return MAV_STATE_CALIBRATING;
    }
    if (fs_owns_throttle(&f->fs) || f->fs.phase == FS_GUARD) {
        return MAV_STATE_CRITICAL;
    }
    if (!fc_imu_ok()) { /* no chip, a latched health fault, or being re-initialised */
        return armed ? MAV_STATE_EMERGENCY : MAV_STATE_CRITICAL;
    }
    return armed ? MAV_STATE_ACTIVE : MAV_STATE_STANDBY;
}

/* Out of line: 62 B smaller than inlined at its callers. */
static __attribute__((noinline)) uint16_t mav_u16(uint32_t v)
{
    return (v > 0xFFFFu) ? 0xFFFFu : (uint16_t)v;
}

/* A float into an int16 field, saturated, NaN as 0. The range test reads the exponent bits:
 * three soft-float comparisons per field were ~200 AVR cycles, nine fields a SCALED_IMU. */
static int16_t mav_i16(float v)
{
    uint32_t bits;
    memcpy(&bits, &v, sizeof(bits));
    /* the exponent (the sign bit is shifted out), from the top two bytes: a shift by 23 was a
     * 23-step loop on the AVR */
    uint8_t e = (uint8_t)(((uint8_t)(bits >> 24) << 1) | ((uint8_t)(bits >> 16) >> 7));
    if (e >= 127u + 15u) {             /* |v| >= 32768, infinite or NaN */
        if (e == 0xFFu && (bits & 0x7FFFFFu) != 0u) {
            return 0;
        }
        return (bits & 0x80000000u) ? -32768 : 32767;
    }
    return (int16_t)v; /* |v| < 32768: truncated toward zero, as before */
}

/* Accelerometer counts (+-8 g: 4096 per g) to mG: x * 1000 / 4096 = x * 125 / 512. */
static int16_t mav_acc_mg(int32_t counts)
{
    return (int16_t)((counts * 125) >> 9);
}

/* Gyro counts (+-500 deg/s: 65.5 per deg/s) to mrad/s: x * 0.266462 = x * 17463 / 65536. */
static int16_t mav_gyro_mrad(int32_t counts)
{
    return (int16_t)((counts * 17463) >> 16);
}

/* ATTITUDE_TARGET echoes the offboard door; in stabilize it is sent only when a client asked
 * for it by interval (its quaternion then costs three sin/cos pairs per message). */
static bool mav_attitude_target_wanted(void)
{
    return fc_state()->mode == FC_MODE_OFFBOARD ||
           (mav.override_mask & (1u << MAV_STREAM_ATTITUDE_TARGET)) != 0u;
}

/* Stream (and one-shot) -> message id, payload length and CRC extra. */
typedef struct {
    uint16_t msgid;
    uint8_t len, crc;
} mav_stream_def_t;
#define MAV_STREAM_DEF(NAME) \
    {MAVLINK_MSG_ID_##NAME, MAVLINK_MSG_ID_##NAME##_LEN, MAVLINK_MSG_ID_##NAME##_CRC}
static const mav_stream_def_t mav_stream_defs[MAV_ONESHOT_AUTOPILOT_VERSION + 1] HAL_ROM = {
    MAV_STREAM_DEF(HEARTBEAT),       MAV_STREAM_DEF(SYS_STATUS),  MAV_STREAM_DEF(ATTITUDE),
    MAV_STREAM_DEF(RAW_IMU),         MAV_STREAM_DEF(RC_CHANNELS), MAV_STREAM_DEF(SERVO_OUTPUT_RAW),
    MAV_STREAM_DEF(ATTITUDE_TARGET), MAV_STREAM_DEF(SCALED_IMU),  MAV_STREAM_DEF(AUTOPILOT_VERSION),
};

/* Out of line: 34 B smaller than inlined at its callers. */
static __attribute__((noinline)) void mav_stream_def(uint8_t s, mav_stream_def_t *d)
{
    hal_rom_read(d, &mav_stream_defs[s], sizeof(*d));
}

static int8_t mav_stream_of(uint32_t msgid)
{
    for (uint8_t s = 0; s < MAV_STREAM_COUNT; s++) {
        mav_stream_def_t d;
        mav_stream_def(s, &d);
        if (d.msgid == msgid) {
            return (int8_t)s;
        }
    }
    return -1;
}

static void __attribute__((noinline)) mav_send_stream(uint8_t s)
{
    const fc_t *f = fc_state();
    const uint32_t now = mav.now_us;
    uint32_t ms = now / 1000u;
    mav_stream_def_t d;
    mav_stream_def(s, &d);
    mav_frame_t fr;
    memset(&fr.u, 0, d.len);
    switch (s) {
    case MAV_STREAM_HEARTBEAT: {
        uint8_t base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED;
        base |= (f->mode == FC_MODE_OFFBOARD) ? MAV_MODE_FLAG_GUIDED_ENABLED
                                              : MAV_MODE_FLAG_MANUAL_INPUT_ENABLED;
        bool armed = arm_is_armed(&f->arm);
        if (armed) {
            base |= MAV_MODE_FLAG_SAFETY_ARMED;
        }
        fr.u.hb.custom_mode = (uint32_t)f->mode;
        fr.u.hb.type = MAV_TYPE_QUADROTOR;
        fr.u.hb.autopilot = MAV_AUTOPILOT_GENERIC;
        fr.u.hb.base_mode = base;
        fr.u.hb.system_status = mav_system_status(f, armed);
        fr.u.hb.mavlink_version = 3;
        break;
    }
    case MAV_STREAM_SYS_STATUS: {
        const mav_stats_t *st = &mav.stats;
        mavlink_sys_status_t *y = &fr.u.sys;
        /* load in 0.1 %: mean busy time over the 4 ms frame (0.5 us timer ticks) */
        float frame = (float)HAL_TICK_US * (float)HAL_TIMER_TICKS_PER_US;
        y->load = mav_u16((uint32_t)(fc_busy_mean() / frame * 1000.0f));
        uint16_t lost;
        y->drop_rate_comm = mav_linkq_drop_permyriad(now, &lost); /* last 5 s */
        uint32_t bad = st->rx_crc_errors + st->rx_errors + lost;
        y->voltage_battery = f->bat.valid ? mav_u16((uint32_t)(f->bat.volts * 1000.0f)) : 0xFFFFu;
        /* As ground stations read the bits: the control loops are present, enabled and healthy;
         * there is no fence, so it is never breached (MAVProxy says "fence breach" for a
         * missing GEOFENCE health bit); the pre-arm bit is healthy while arming is possible. */
        uint32_t loops = MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL |
                         MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION |
                         MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | MAV_SYS_STATUS_PREARM_CHECK;
        y->onboard_control_sensors_present = f->sensors_present | loops;
        y->onboard_control_sensors_enabled = f->sensors_enabled | loops;
        uint32_t health = f->sensors_health | loops | MAV_SYS_STATUS_GEOFENCE;
        if (f->calibrating || f->led_state == FC_LED_FAULT) {
            health &= ~(uint32_t)MAV_SYS_STATUS_PREARM_CHECK;
        }
        y->onboard_control_sensors_health = health;
        y->current_battery = -1;
        y->battery_remaining = -1;
        y->errors_comm = mav_u16(bad);
        y->errors_count1 = mav_u16(f->overruns);
        y->errors_count2 = mav_u16(f->mpu.errors);
        y->errors_count3 = mav_u16(f->rc.glitches);
        y->errors_count4 = mav_u16((uint32_t)f->ev_dropped + st->tx_dropped);
        break;
    }
    case MAV_STREAM_ATTITUDE:
        fr.u.att.time_boot_ms = ms;
        fr.u.att.roll = f->att.roll;
        fr.u.att.pitch = f->att.pitch;
        fr.u.att.yaw = f->att.yaw;
        float rate[3];
        fc_gyro_rads(rate);
        memcpy(&fr.u.att.rollspeed, rate, 3 * sizeof(float));
        break;
    case MAV_STREAM_RAW_IMU: {
        /* As read, in body axes and SCALED_IMU units: accelerometer and gyro without trims or
         * bias removal (mG, mrad/s), magnetometer with the factory ASA but before the hard/soft
         * iron calibration (mGauss) -- what a calibration needs. Integer arithmetic: the float
         * version of this message cost ~4,000 AVR cycles. */
        const mpu_t *m = &f->mpu;
        mavlink_raw_imu_t *y = &fr.u.raw;
        y->time_usec = (uint64_t)now;
        /* xacc..zmag: nine consecutive int16 (checked at the top), filled through a copy */
        int16_t v[9];
        for (uint8_t i = 0; i < 3; i++) {
            /* sensor FLU -> body FRD: y and z change sign */
            int32_t a = m->accel[i];
            int32_t g = m->gyro[i];
            if (i != 0u) {
                a = -a;
                g = -g;
            }
            v[i] = mav_acc_mg(a);
            v[3u + i] = mav_gyro_mrad(g);
            /* AK8963 -> body: x_b = y_m, y_b = -x_m, z_b = z_m; 0.15 uT = 1.5 mGauss per count */
            uint8_t k = (i == 0u) ? 1u : (i == 1u) ? 0u : 2u;
            float mg = (float)m->mag[k] * m->mag_asa[k] * 1.5f;
            v[6u + i] = mav_i16((i == 1u) ? -mg : mg);
        }
        memcpy((uint8_t *)y + offsetof(mavlink_raw_imu_t, xacc), v, sizeof v);
        /* cdegC = raw / 340 * 100 + 3653 (MPU6050) or raw / 333.87 * 100 + 2100 (MPU9250) */
        int32_t scale = 19275;
        int16_t zero = 3653;
        if (m->kind == MPU_KIND_9250) {
            scale = 19629;
            zero = 2100;
        }
        y->temperature = (int16_t)((((int32_t)m->temp * scale) >> 16) + zero);
        break;
    }
    case MAV_STREAM_RC_CHANNELS: {
        uint16_t ch[18];
        memset(ch, 0xFF, sizeof(ch)); /* UINT16_MAX: channel not present */
        for (uint8_t i = 0; i < RC_CHANNELS; i++) {
            if (f->rc.seen[i]) {
                ch[i] = f->rc.width_us[i];
            }
        }
        memcpy(&fr.u.rc.chan1_raw, ch, sizeof(ch)); /* chan1 .. chan18 are contiguous */
        fr.u.rc.time_boot_ms = ms;
        fr.u.rc.chancount = RC_CHANNELS;
        fr.u.rc.rssi = 255;
        break;
    }
    case MAV_STREAM_SERVO_OUTPUT:
        fr.u.servo.time_usec = now;
        memcpy(&fr.u.servo.servo1_raw, f->esc_us, 4 * sizeof(uint16_t));
        break;
    case MAV_STREAM_ATTITUDE_TARGET: {
        mavlink_attitude_target_t *y = &fr.u.tgt;
        if (f->mode == FC_MODE_OFFBOARD && f->offb.have) {
            memcpy(y->q, f->offb.q, sizeof(y->q)); /* the tracked target, kept at acceptance */
            y->type_mask = f->offb.type_mask;
        } else {
            float q[4];
            offb_euler_to_quat(f->sp.roll, f->sp.pitch, f->att.yaw, q);
            memcpy(y->q, q, sizeof(q));
            y->type_mask = (uint8_t)(OFFB_MASK_ROLL_RATE_IGNORE | OFFB_MASK_PITCH_RATE_IGNORE);
        }
        float thrust = (f->sp.throttle - 1000.0f) * 0.001f;
        y->thrust = (thrust < 0.0f) ? 0.0f : ((thrust > 1.0f) ? 1.0f : thrust);
        y->time_boot_ms = ms;
        memcpy(&y->body_roll_rate, f->rate_sp, 3 * sizeof(float));
        break;
    }
    case MAV_STREAM_SCALED_IMU:
        /* Calibrated: accelerometer trimmed, gyro without bias, magnetometer W (m - b), in the
         * same units as RAW_IMU (mG, mrad/s, mG). */
        fr.u.imu.time_boot_ms = ms;
        int16_t v[9];
        float acc[3], w[3];
        fc_acc_mps2(acc);
        fc_gyro_rads(w);
        for (uint8_t i = 0; i < 3; i++) {
            v[i] = mav_i16(acc[i] * (1000.0f / UNITS_G));
            v[3 + i] = mav_i16(w[i] * 1000.0f);
            v[6 + i] = mav_i16(compass_cal_mg(&f->compass, i));
        }
        memcpy(&fr.u.imu.xacc, v, sizeof(v)); /* xacc .. zmag are contiguous */
        break;
    default: {
        static const char custom[8] HAL_ROM = {'m', 'e', 'g', 'a', 'f', 'c', 0, 0};
        hal_rom_read(fr.u.ver.flight_custom_version, custom, sizeof(custom));
        fr.u.ver.capabilities = (uint64_t)MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT |
                             (uint64_t)MAV_PROTOCOL_CAPABILITY_MAVLINK2 |
                             (uint64_t)MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET |
                             (uint64_t)MAV_PROTOCOL_CAPABILITY_COMMAND_INT |
                             (uint64_t)131072u /* MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST */;
        fr.u.ver.flight_sw_version = MAV_FW_VERSION;
        fr.u.ver.board_version = 2560u;
        break;
    }
    }
    mav_send(&fr, d.msgid, d.len, d.crc);
}

static void mav_tx_streams(void);
static void __attribute__((noinline)) mav_tx(void)
{
    /* 1. command acknowledgements */
    while (mav.ack_count > 0 && mav_reply_room(MAVLINK_MSG_ID_COMMAND_ACK_LEN)) {
        const mav_ack_t *a = &mav.acks[mav.ack_head];
        mav_frame_t fr;
        uint8_t *y = (uint8_t *)&fr.u.ack;
        memcpy(y, a, 3u);                          /* command, result */
        y[3] = 0;                                  /* progress */
        memcpy(&y[4], (const uint8_t *)a + 3u, 6u); /* result_param2, target system / component */
        MAV_SEND(COMMAND_ACK, &fr);
        mav_ring_pop(&mav.ack_head, MAV_ACK_QUEUE);
    }
    /* 2. parameter replies to reads and sets (and the values a compass calibration wrote) */
    while (mav.param_count < MAV_PARAM_QUEUE) {
        int16_t id = mav_magcal_announce();
        if (id < 0) {
            break;
        }
        mav_queue_param((uint8_t)id);
    }
    while (mav.param_count > 0 && mav_reply_room(MAVLINK_MSG_ID_PARAM_VALUE_LEN)) {
        mav_send_param(mav.params[mav.param_head]);
        mav_ring_pop(&mav.param_head, MAV_PARAM_QUEUE);
    }
    while (mav.perr_count > 0 && mav_reply_room(MAVLINK_MSG_ID_PARAM_ERROR_LEN)) {
        const mav_perr_t *e = &mav.perrs[mav.perr_head];
        mav_frame_t fr;
        mavlink_param_error_t *y = &fr.u.perr;
        memset(y, 0, sizeof(*y));
        y->param_index = e->index;
        y->target_system = e->target_system;
        y->target_component = e->target_component;
        y->error = e->error;
        if (e->index < 0) {
            memcpy(y->param_id, mav.unknown_name, PARAM_NAME_LEN);
        } else if (e->index < (int16_t)PARAM_COUNT) {
            char name[PARAM_NAME_LEN + 1];
            param_name((uint16_t)e->index, name);
            memcpy(y->param_id, name, PARAM_NAME_LEN);
        }
        MAV_SEND(PARAM_ERROR, &fr);
        mav_ring_pop(&mav.perr_head, MAV_PERR_QUEUE);
    }
    /* 3. single replies */
    if (mav.mission_count_due && mav_reply_room(MAVLINK_MSG_ID_MISSION_COUNT_LEN)) {
        mav_frame_t fr;
        fr.u.mc = (mavlink_mission_count_t){0, mav.mission_target_sys, mav.mission_target_comp,
                                            mav.mission_type};
        MAV_SEND(MISSION_COUNT, &fr);
        mav.mission_count_due = false;
    }
    if (mav.interval_due && mav_reply_room(MAVLINK_MSG_ID_MESSAGE_INTERVAL_LEN)) {
        mav_frame_t fr;
        fr.u.mi = (mavlink_message_interval_t){mav.interval_value, mav.interval_msgid};
        MAV_SEND(MESSAGE_INTERVAL, &fr);
        mav.interval_due = false;
    }
    /* 4. status texts: our own notes, then the flight core's events */
    while (mav.note_count > 0 && mav_reply_room(MAVLINK_MSG_ID_STATUSTEXT_LEN)) {
        mav_text_t t;
        t.n = 0;
        uint8_t sev = mav_note_text(&mav.notes[mav.note_head], mav.unknown_name, &t);
        mav_send_statustext(sev, &t);
        mav_ring_pop(&mav.note_head, MAV_NOTE_QUEUE);
    }
    while (mav_setup_text_pending() && mav_room(MAVLINK_MSG_ID_STATUSTEXT_LEN)) {
        mav_text_t t;
        t.n = 0;
        uint8_t sev = mav_setup_text_pop(&t);
        mav_send_statustext(sev, &t);
    }
    float pos;
    if (mav_setup_pos_due(mav.now_us, &pos) && mav_room(MAVLINK_MSG_ID_COMMAND_LONG_LEN)) {
        /* the accelerometer calibration asks the ground station for a vehicle position */
        mav_frame_t fr;
        memset(&fr.u.cl, 0, sizeof(fr.u.cl));
        fr.u.cl.param1 = pos;
        fr.u.cl.command = MAV_SETUP_CMD_ACCELCAL_POS;
        fr.u.cl.target_system = mav.gcs_sysid;
        fr.u.cl.target_component = mav.gcs_compid;
        MAV_SEND(COMMAND_LONG, &fr);
        mav_setup_pos_sent(mav.now_us);
    }
    if (mav.refused_more != 0u && mav.note_count < MAV_NOTE_QUEUE) {
        uint8_t more = mav.refused_more;
        mav.refused_more = 0;
        mav_note_n(MAV_NOTE_MORE_REFUSED, 0, 0, more); /* goes out next tick */
    }
    while (fc_state()->ev_count > 0 && mav_reply_room(MAVLINK_MSG_ID_STATUSTEXT_LEN)) {
        fc_event_t e;
        if (!fc_event_pop(&e)) {
            break;
        }
        mav_text_t t;
        t.n = 0;
        uint8_t sev = mav_event_text(&e, &t);
        mav_send_statustext(sev, &t);
    }
#if FC_ONBOARD_MAGCAL
    /* 4b. compass calibration progress and report (telemetry/mav_magcal.c times them) */
    uint8_t cal = mav_magcal_due(mav.now_us);
    if (cal == MAV_MAGCAL_SEND_PROGRESS && mav_room(MAVLINK_MSG_ID_MAG_CAL_PROGRESS_LEN)) {
        const magcal_t *m = &fc_state()->compass.cal_run;
        uint8_t mask[MAGCAL_MASK_BYTES];
        magcal_mask(m, mask);
        mavlink_msg_mag_cal_progress_send(MAVLINK_COMM_0, 0, 1, mav_magcal_status(), 1,
                                          magcal_completion(m), mask, m->dir[0], m->dir[1],
                                          m->dir[2]);
        mav_magcal_sent(cal, mav.now_us);
    } else if (cal == MAV_MAGCAL_SEND_REPORT && mav_room(MAVLINK_MSG_ID_MAG_CAL_REPORT_LEN)) {
        const magcal_result_t *r = &fc_state()->compass.cal_run.res;
        mavlink_msg_mag_cal_report_send(MAVLINK_COMM_0, 0, 1, mav_magcal_status(),
                                        mav_magcal_autosaved() ? 1 : 0, r->fitness, r->ofs[0],
                                        r->ofs[1], r->ofs[2], r->w[0], r->w[1], r->w[2], r->w[3],
                                        r->w[4], r->w[5], 0.0f, 0, 0, 1.0f);
        mav_magcal_sent(cal, mav.now_us);
    }
#endif
    if (mav.hold_streams) {
        return; /* 5. and 6. next tick: this one carries slow work (mav_hold_streams) */
    }
    mav_tx_streams();
}

/* 5. one-shot requests and periodic streams; the heartbeat is stream 0. At most one periodic
 * message per tick, the heartbeat included: a tick that packed several would overrun the AVR's
 * 4 ms (one ATTITUDE_TARGET alone is ~12,000 cycles of trigonometry; the heartbeat next to
 * SCALED_IMU made the hover's worst tick, ~3,000 cycles more); a stream that waits a tick keeps
 * its schedule, so its rate is unchanged. Out of mav_tx (the replies' frames made its stack
 * frame and register saves dearer) and walked with a bit and pointers: the loop ran ~1,300
 * cycles a pass. */
static void __attribute__((noinline)) mav_tx_streams(void)
{
    const uint32_t now = mav.now_us;
    bool sent_periodic = false;
    uint16_t bit = 1u;
    for (uint8_t s = 0; s <= MAV_ONESHOT_AUTOPILOT_VERSION; s++, bit = (uint16_t)(bit << 1)) {
        bool oneshot = (mav.oneshot_mask & bit) != 0u;
        bool due = false;
        uint32_t *next = &mav.next_us[0];
        uint32_t interval = 0;
        if (s < MAV_STREAM_COUNT) {
            next = &mav.next_us[s];
            interval = mav.interval_us[s];
            if (interval != 0u && (int32_t)(now - *next) >= 0) {
                due = true;
                if (s == MAV_STREAM_ATTITUDE_TARGET && !mav_attitude_target_wanted()) {
                    *next = now + interval;
                    due = false;
                }
            }
        }
        if (!oneshot && (!due || sent_periodic)) {
            continue;
        }
        mav_stream_def_t d;
        mav_stream_def(s, &d);
        if (!mav_room(d.len)) {
            continue; /* stays due: goes out when the ring has drained */
        }
        mav_send_stream(s);
        mav.oneshot_mask &= (uint16_t)~bit;
        if (due) {
            sent_periodic = true;
            *next += interval;
            if ((int32_t)(now - *next) >= 0) {
                *next = now + interval; /* fell behind: no burst */
            }
        }
    }
    /* 6. the parameter download fills what is left */
    while (mav.list_active && mav_room(MAVLINK_MSG_ID_PARAM_VALUE_LEN)) {
        mav_send_param(mav.list_next);
        mav.list_next++;
        if (mav.list_next >= PARAM_COUNT) {
            mav.list_active = false;
        }
    }
}

void mav_hold_streams(bool hold)
{
    mav.hold_streams = hold;
}

void mav_tick(uint32_t now_us)
{
    mav.now_us = now_us;
    mav.frames_this_tick = 0;
    mav.deferred_this_tick = false;
    mav_apply_params();
    mav_setup_tick(now_us);
    if (mav.reply_credit < MAV_REPLY_BURST) {
        mav.reply_credit = (uint16_t)(mav.reply_credit + MAV_REPLY_BYTES_PER_TICK);
    }
    mav_auth_verdict_t v = MAV_AUTH_ALLOW;
    const mavlink_message_t *verified = mav_auth_poll(now_us, &v);
    if (verified != NULL) {
        mav_auth_msg_t am;
        mav_auth_describe(verified, &am); /* as the gate saw it: the same bytes */
        mav_gate(verified, &am, v);
    }
    if (mav_auth_take_gesture_clear()) {
        mav_say(MAV_NOTE_SIGNING, MAV_SIGN_CLEARED_STICKS);
    }
    mav_rx(now_us);
    mav_apply_params(); /* what a handled set or load changed: the answers go out with it */
    mav_tx();
    if (mav.deferred_this_tick) {
        mav.stats.tx_deferred++;
    }
}

void mav_idle(void)
{
    mav_auth_work();
}
