/* arming.h - the chapter-4 start/stop Moore machine plus refusals.
 *
 * DISARMED --(throttle low, yaw left)--> STARTING --(throttle low, yaw centre)--> ARMED
 * ARMED --(throttle low, yaw right)--> DISARMED. The same checks guard an arm command from the
 * ground station.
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
    ARM_REFUSED_BATTERY = 6   /* reserved for a battery check */
} arm_result_t;

typedef enum {
    ARM_EVT_NONE = 0,
    ARM_EVT_ARMED = 1,
    ARM_EVT_DISARMED = 2,
    ARM_EVT_REFUSED = 3       /* gesture completed but a check failed: see last_refusal */
} arm_event_t;

enum { ARM_STICK_LOW = 1050, ARM_STICK_HIGH = 1950, ARM_YAW_CENTRE_LO = 1450,
       ARM_YAW_CENTRE_HI = 1550 };

typedef struct {
    uint16_t throttle, yaw; /* us */
    bool rc_ok;
    bool calibrating;
    bool sensor_ok;
    bool failsafe;
} arm_input_t;

typedef struct {
    arm_state_t state;
    arm_result_t last_refusal;
    uint32_t armed_at_us;
    uint16_t refusals;
} arm_t;

void arm_init(arm_t *a);
arm_result_t arm_check(const arm_input_t *in);
/* One loop step of the stick machine. */
arm_event_t arm_update(arm_t *a, const arm_input_t *in, uint32_t now_us);
/* Arm or disarm on request (ground station); arming runs the same checks as the gesture. */
arm_result_t arm_request(arm_t *a, bool arm, const arm_input_t *in, uint32_t now_us);
bool arm_is_armed(const arm_t *a);
const char *arm_result_str(arm_result_t r);

#endif
