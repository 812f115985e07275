/* offboard.h - attitude setpoints from a host controller (MAVLink SET_ATTITUDE_TARGET).
 *
 * Pure C like the rest of flight/: the telemetry glue decodes the message and calls
 * offb_accept(); the flight core calls offb_check() every tick and, while it says OFFB_STAY,
 * takes the setpoint from offb_setpoint() instead of the sticks. When no setpoint has been
 * accepted for OFFB_TIMEOUT seconds (offb_fresh()) offb_check() ends offboard mode: the sticks
 * take over when the receiver is alive, otherwise the receiver failsafe levels the vehicle and
 * descends.
 */
#ifndef OFFBOARD_H
#define OFFBOARD_H

#include <stdbool.h>
#include <stdint.h>

typedef enum {
    OFFB_OK = 0,
    OFFB_ERR_NOT_ARMED = 1,    /* setpoints only while armed ... */
    OFFB_ERR_NOT_OFFBOARD = 2, /* ... and in offboard mode entered by command */
    OFFB_ERR_NOT_FINITE = 3,   /* a NaN or infinite field */
    OFFB_ERR_QUATERNION = 4,   /* | |q| - 1 | > 1e-3 */
    OFFB_ERR_TYPE_MASK = 5,    /* a combination this controller cannot track */
    OFFB_ERR_NOT_OWNER = 6     /* from a peer other than the one that entered offboard */
} offb_result_t;

/* Why offboard ends (offb_check); the pilot always wins. */
typedef enum {
    OFFB_STAY = 0,
    OFFB_EXIT_DISARMED = 1,
    OFFB_EXIT_TIMEOUT = 2,  /* no setpoint for OFFB_TIMEOUT */
    OFFB_EXIT_STICKS = 3,   /* roll, pitch or yaw stick beyond OFFB_STICK_BAND */
    OFFB_EXIT_AUX = 4,      /* the aux switch (channel 5) was moved */
    OFFB_EXIT_RC_LOST = 5,  /* receiver lost: the receiver failsafe flies (OFFB_RC_LOSS 0) */
    OFFB_EXIT_GCS_LOST = 6  /* the commanding peer's HEARTBEAT stopped for OFFB_GCS_TIMEOUT */
} offb_exit_t;

enum { OFFB_AUX_MOVE_US = 250 }; /* an aux change this large is a switch flip, not jitter */

/* What offb_check looks at every tick. */
typedef struct {
    bool armed;
    bool rc_ok;                        /* receiver fresh; the stick widths are valid then */
    uint16_t roll_us, pitch_us, yaw_us;
    bool aux_seen;                     /* channel 5 fitted (pulses seen) */
    uint16_t aux_us;
    float stick_band_us;               /* OFFB_STICK_BAND */
    float setpoint_timeout_s;          /* OFFB_TIMEOUT */
    float gcs_timeout_s;               /* OFFB_GCS_TIMEOUT */
    bool keep_on_rc_loss;              /* OFFB_RC_LOSS = 1 */
} offb_watch_t;

/* Supported type masks (ATTITUDE_TARGET_TYPEMASK): roll and pitch body rates ignored (bits 0, 1
 * set), attitude and throttle used (bits 6, 7 clear), no thrust vector (bit 5 clear). Yaw comes
 * either from body_yaw_rate (bit 2 clear: the quaternion's yaw is ignored) or from the
 * quaternion's yaw through the angle gain (bit 2 set). */
enum {
    OFFB_MASK_ROLL_RATE_IGNORE = 1,
    OFFB_MASK_PITCH_RATE_IGNORE = 2,
    OFFB_MASK_YAW_RATE_IGNORE = 4,
    OFFB_MASK_THRUST_BODY_SET = 32,
    OFFB_MASK_THROTTLE_IGNORE = 64,
    OFFB_MASK_ATTITUDE_IGNORE = 128
};

#define OFFB_QUAT_TOL 1e-3f

typedef struct {
    float roll, pitch, yaw; /* rad, ZYX Euler angles of the (tilt-clamped) target */
    float q[4];             /* the same target as a quaternion (w, x, y, z), for the echo */
    float yaw_rate;         /* rad/s, used when !track_yaw */
    float thrust;           /* 0..1 */
    bool track_yaw;         /* yaw from the quaternion (mask bit 2 set) */
    uint8_t type_mask;      /* as received */
    bool have;              /* a setpoint was accepted since offb_enter() */
    uint32_t last_us;       /* when the last setpoint was accepted (or offboard entered) */
    uint16_t accepted;      /* setpoints taken (tests, the lab) */
    uint8_t owner;          /* sysid that entered offboard: only its setpoints are taken */
    bool hb_seen;           /* the owner's HEARTBEAT arrived since entry: its watchdog runs */
    uint32_t hb_us;
    bool aux_known;         /* aux position at entry (or when first seen) */
    uint16_t aux_ref_us;
} offb_t;

void offb_init(offb_t *o);
/* Entering offboard mode for peer owner: forgets the old setpoint, starts the watchdog from
 * now_us and notes the aux switch position (aux_seen: channel 5 fitted). */
void offb_enter(offb_t *o, uint8_t owner, bool aux_seen, uint16_t aux_us, uint32_t now_us);
/* A HEARTBEAT from sysid (the owner's keeps its link watchdog alive). */
void offb_heartbeat(offb_t *o, uint8_t sysid, uint32_t now_us);
/* Every tick in offboard: OFFB_STAY, or why offboard must end now. */
offb_exit_t offb_check(offb_t *o, const offb_watch_t *w, uint32_t now_us);
/* Validates, clamps (tilt to max_tilt_rad, thrust to 0..1) and stores one setpoint.
 * q = (w, x, y, z), body-to-NED; rates in rad/s (only the yaw rate is used). */
offb_result_t offb_accept(offb_t *o, const float q[4], const float rates[3], float thrust,
                          uint8_t type_mask, bool armed, bool offboard, float max_tilt_rad,
                          uint8_t sysid, uint32_t now_us);
/* ZYX Euler angles -> unit quaternion (w, x, y, z). */
void offb_euler_to_quat(float roll, float pitch, float yaw, float q[4]);
/* The watchdog: true while the last accepted setpoint (or the entry into offboard) is younger
 * than timeout_s. */
bool offb_fresh(const offb_t *o, uint32_t now_us, float timeout_s);
/* The setpoint to track: roll and pitch in rad, yaw rate in rad/s (the yaw error times angle_p
 * when tracking yaw; either way limited to +-yaw_rate_max), throttle in us (1000 + 1000 * thrust).
 * False (outputs untouched) before the first setpoint after offb_enter(): the flight core then
 * keeps the setpoint it had. */
bool offb_setpoint(const offb_t *o, float yaw_now, float angle_p, float yaw_rate_max,
                   float *roll, float *pitch, float *yaw_rate, float *throttle);

#endif
