/* mav.h - the MAVLink 2 link on UART0: telemetry streams, parameters, commands, offboard.
 *
 * loop.c calls mav_init() after fc_init(), and in every tick mav_tick(now_us) second, right
 * after fc_tick_start() put the IMU read on the bus, so the link's work overlaps the transfer
 * (the streams carry the state of the previous tick); mav_idle() ends the tick. One tick reads
 * what the UART received (bounded), answers it, and sends what is due as long as the TX ring
 * has room: the link never waits, a full ring only postpones frames to a later tick. Replies
 * go first (COMMAND_ACK, PARAM_VALUE for reads and sets, MISSION_COUNT, STATUSTEXT), then
 * HEARTBEAT, requested one-shot messages, the periodic streams, and last the parameter
 * download.
 *
 * The generated MAVLink headers are included by mav.c only (they keep per-file state).
 * The header is free of macros in declarations so the cffi build can read it.
 */
#ifndef MAV_H
#define MAV_H

#include <stdbool.h>
#include <stdint.h>

enum {
    MAV_COMPID = 1,               /* MAV_COMP_ID_AUTOPILOT1: ground stations want 1 */
    MAV_RX_BYTES_PER_TICK = 96,   /* 115200 baud delivers 46 per 4 ms: room to catch up */
    MAV_TX_FRAMES_PER_TICK = 4,   /* bounds the CPU time of one tick */
    MAV_MIN_INTERVAL_US = 4000,   /* one loop tick: the fastest any stream can go */
    MAV_REPLY_BYTES_PER_TICK = 20,/* replies may use ~5 kB/s of the 11.5: streams keep the rest */
    MAV_REPLY_BURST = 160,        /* reply credit can save up to this many bytes */
    MAV_FW_VERSION = 0x00010000   /* 0.1.0 dev: major << 24 | minor << 16 | patch << 8 | type */
};

/* Streams: periodic messages with a rate of their own. */
typedef enum {
    MAV_STREAM_HEARTBEAT = 0,       /* 1 Hz */
    MAV_STREAM_SYS_STATUS = 1,      /* MAV_RATE_STR */
    MAV_STREAM_ATTITUDE = 2,        /* MAV_RATE_ATT */
    MAV_STREAM_RAW_IMU = 3,         /* MAV_RATE_STR */
    MAV_STREAM_RC_CHANNELS = 4,     /* MAV_RATE_STR */
    MAV_STREAM_SERVO_OUTPUT = 5,    /* MAV_RATE_STR */
    MAV_STREAM_ATTITUDE_TARGET = 6, /* MAV_RATE_STR */
    MAV_STREAM_SCALED_IMU = 7,      /* MAV_RATE_STR: calibrated sensors (mag: m_cal in mG) */
    MAV_STREAM_COUNT = 8
} mav_stream_t;

/* Counters saturate at 2^32 - 1: none wraps back to a clean-looking value. */
typedef struct {
    uint32_t rx_frames;    /* good frames */
    uint32_t rx_crc_errors;/* frames of a handled message whose CRC failed */
    uint32_t rx_unknown;   /* frames of messages outside this firmware's dialect (not loss) */
    uint32_t rx_errors;    /* framing errors: oversized payloads, bad flags */
    uint32_t rx_lost;      /* sequence gaps in the senders' frames (lifetime) */
    uint32_t rx_refused;   /* frames the authorisation gate refused */
    uint32_t tx_frames;
    uint32_t tx_deferred;  /* ticks in which something waited for TX room */
    uint32_t tx_dropped;   /* replies lost to a full reply queue */
    uint32_t tx_bytes;
} mav_stats_t;

void mav_init(void);
void mav_tick(uint32_t now_us);
/* The flight core's tick scheduler (fc_tick_start's result, passed on by loop.c): true for the next
 * mav_tick() when that tick carries slow work (the accelerometer correction, the battery, the
 * safety checks). Periodic streams and the parameter download
 * then wait one tick (their schedules and rates stay); replies and status texts still go. */
void mav_hold_streams(bool hold);
const mav_stats_t *mav_stats(void);
/* Current interval of a stream in us (0 = off). */
uint32_t mav_stream_interval(uint8_t stream);
/* The end of every loop_tick: work that may only use what the tick leaves over (signature
 * hashing, bounded by hal_frame_elapsed_us). */
void mav_idle(void);

#endif
