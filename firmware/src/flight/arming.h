/* arming.h - the chapter-4 start/stop Moore machine plus refusals and disarm guards.
 *
 * DISARMED --(throttle low, yaw left, held ARM_HOLD)--> STARTING --(throttle low, yaw centre)-->
 * ARMED --(throttle low, yaw right, held ARM_HOLD, landed)--> DISARMED. A one-frame glitch of
 * either gesture does nothing. The same checks guard an arm command from the ground station; a
 * ground-station disarm in flight is refused unless the vehicle is landed or the command carries
 * the MAVLink force code (param2 = 21196).
 */
#ifndef ARMING_H
#define ARMING_H

#include <stdbool.h>
#include <stdint.h>

typedef enum { ARM_DISARMED = 0, ARM_STARTING = 1, ARM_ARMED = 2 } arm_state_t;

typedef enum {
    ARM_OK = 0,
    ARM_REFUSED_CALIBRATING = 1,
    ARM_REFUSED_SENSOR = 2,
    ARM_REFUSED_THROTTLE = 3,
    ARM_REFUSED_RC = 4,       /* no receiver signal */
    ARM_REFUSED_FAILSAFE = 5,
    ARM_REFUSED_BATTERY = 6,  /* battery below BAT_LOW */
    ARM_REFUSED_FLYING = 7    /* disarm refused: not landed (force code absent) */
} arm_result_t;

typedef enum {
    ARM_EVT_NONE = 0,
    ARM_EVT_ARMED = 1,
    ARM_EVT_DISARMED = 2,
    ARM_EVT_REFUSED = 3,      /* gesture completed but a check failed: see last_refusal */
    ARM_EVT_DISARM_REFUSED = 4 /* disarm gesture held in flight: ignored */
} arm_event_t;

enum { ARM_STICK_LOW = 1050, ARM_STICK_HIGH = 1950, ARM_YAW_CENTRE_LO = 1450,
       ARM_YAW_CENTRE_HI = 1550 };

/* MAV_CMD_COMPONENT_ARM_DISARM param2 that forces a disarm in flight (MAVLink). */
#define ARM_FORCE_CODE 21196.0f

typedef struct {
    uint16_t throttle, yaw; /* us */
    bool rc_ok;
    bool calibrating;
    bool sensor_ok;
    bool failsafe;
    bool battery_low;       /* filtered voltage below BAT_LOW (a battery is present) */
    bool landed;            /* land detector */
    uint32_t hold_us;       /* ARM_HOLD: how long a stick gesture must be held */
} arm_input_t;

typedef struct {
    arm_state_t state;
    arm_result_t last_refusal;
    uint32_t armed_at_us;
    uint16_t refusals;
    uint32_t gesture_since_us; /* start of the gesture being held */
    bool gesture_held;         /* a gesture is being held (since gesture_since_us) */
    bool disarm_refused;       /* this held disarm gesture was already refused */
} arm_t;

void arm_init(arm_t *a);
arm_result_t arm_check(const arm_input_t *in);
/* One loop step of the stick machine. */
arm_event_t arm_update(arm_t *a, const arm_input_t *in, uint32_t now_us);
/* Arm or disarm on request (ground station); arming runs the same checks as the gesture.
 * Disarming while armed needs in->landed or param2 == ARM_FORCE_CODE. */
arm_result_t arm_request(arm_t *a, bool arm, float param2, const arm_input_t *in,
                         uint32_t now_us);
/* Disarm unconditionally (the core's own safety cuts: failsafe landed, crash, IMU loss). */
void arm_disarm(arm_t *a);
bool arm_is_armed(const arm_t *a);
/* The same test where a call would cost more than it does (the flight core asks ~15 times a
 * tick); a macro, so the SIL's declarations (preprocessed headers) see only the function. */
#define ARM_IS_ARMED(a) ((a)->state == ARM_ARMED)
const char *arm_result_str(arm_result_t r);

#endif
