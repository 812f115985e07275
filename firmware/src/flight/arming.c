/* arming.c - stick arming state machine (thesis ch. 4 "STRT/STP sequence") with refusals,
 * gesture hold times and disarm guards. */
/* AVR: the Chaitin-Briggs register allocator gives this file smaller code (measured: 12 B, no
 * cycles lost in the hover). */
#if defined(__AVR__)
#pragma GCC optimize("ira-algorithm=CB")
#endif
#include "flight/arming.h"

#include <string.h>

void arm_init(arm_t *a)
{
    memset(a, 0, sizeof(*a)); /* ARM_DISARMED, ARM_OK, zero times and counts */
}

arm_result_t arm_check(const arm_input_t *in)
{
    if (in->calibrating) {
        return ARM_REFUSED_CALIBRATING;
    }
    if (!in->sensor_ok) {
        return ARM_REFUSED_SENSOR;
    }
    if (in->failsafe) {
        return ARM_REFUSED_FAILSAFE;
    }
    if (in->battery_low) {
        return ARM_REFUSED_BATTERY;
    }
    if (!in->rc_ok) {
        return ARM_REFUSED_RC;
    }
    if (in->throttle >= ARM_STICK_LOW) {
        return ARM_REFUSED_THROTTLE;
    }
    return ARM_OK;
}

/* True once `active` has held without a break for hold_us. */
static bool arm_held(arm_t *a, bool active, const arm_input_t *in, uint32_t now_us)
{
    if (!active) {
        a->gesture_held = false;
        a->disarm_refused = false;
        return false;
    }
    if (!a->gesture_held) {
        a->gesture_held = true;
        a->gesture_since_us = now_us;
    }
    return (uint32_t)(now_us - a->gesture_since_us) >= in->hold_us;
}

arm_event_t arm_update(arm_t *a, const arm_input_t *in, uint32_t now_us)
{
    if (!in->rc_ok) {
        /* A stale stick reading must not complete a gesture; an armed vehicle is left to the
         * failsafe, which decides when to cut. */
        if (a->state == ARM_STARTING) {
            a->state = ARM_DISARMED;
        }
        a->gesture_held = false;
        return ARM_EVT_NONE;
    }
    bool low = in->throttle < ARM_STICK_LOW;
    switch (a->state) {
    case ARM_DISARMED:
        if (arm_held(a, low && in->yaw < ARM_STICK_LOW, in, now_us)) {
            a->state = ARM_STARTING;
            a->gesture_held = false;
        }
        break;
    case ARM_STARTING:
        if (!low) {
            a->state = ARM_DISARMED; /* throttle raised mid-gesture: start over */
        } else if (in->yaw >= ARM_YAW_CENTRE_LO && in->yaw <= ARM_YAW_CENTRE_HI) {
            arm_result_t r = arm_check(in);
            if (r != ARM_OK) {
                a->state = ARM_DISARMED;
                a->last_refusal = r;
                a->refusals++;
                return ARM_EVT_REFUSED;
            }
            a->state = ARM_ARMED;
            a->armed_at_us = now_us;
            return ARM_EVT_ARMED;
        }
        break;
    case ARM_ARMED:
        if (arm_held(a, low && in->yaw > ARM_STICK_HIGH, in, now_us)) {
            if (in->landed) {
                arm_disarm(a);
                return ARM_EVT_DISARMED;
            }
            if (!a->disarm_refused) {
                a->disarm_refused = true; /* said once per held gesture */
                a->last_refusal = ARM_REFUSED_FLYING;
                return ARM_EVT_DISARM_REFUSED;
            }
        }
        break;
    }
    return ARM_EVT_NONE;
}

arm_result_t arm_request(arm_t *a, bool arm, float param2, const arm_input_t *in,
                         uint32_t now_us)
{
    if (!arm) {
        if (a->state == ARM_ARMED && !in->landed && param2 != ARM_FORCE_CODE) {
            a->last_refusal = ARM_REFUSED_FLYING;
            a->refusals++;
            return ARM_REFUSED_FLYING;
        }
        arm_disarm(a);
        return ARM_OK;
    }
    if (a->state == ARM_ARMED) {
        return ARM_OK;
    }
    /* The ground station passes the same checks as the sticks, the receiver included: armed
     * without a receiver, the receiver failsafe would start its landing on the bench. */
    arm_result_t r = arm_check(in);
    if (r != ARM_OK) {
        a->last_refusal = r;
        a->refusals++;
        return r;
    }
    a->state = ARM_ARMED;
    a->armed_at_us = now_us;
    a->gesture_held = false;
    return ARM_OK;
}

void arm_disarm(arm_t *a)
{
    a->state = ARM_DISARMED;
    a->gesture_held = false;
    a->disarm_refused = false;
}

bool arm_is_armed(const arm_t *a)
{
    return ARM_IS_ARMED(a);
}

const char *arm_result_str(arm_result_t r)
{
    switch (r) {
    case ARM_OK:
        return "ok";
    case ARM_REFUSED_CALIBRATING:
        return "calibrating";
    case ARM_REFUSED_SENSOR:
        return "sensor fault";
    case ARM_REFUSED_THROTTLE:
        return "throttle not low";
    case ARM_REFUSED_RC:
        return "no rc signal";
    case ARM_REFUSED_FAILSAFE:
        return "failsafe";
    case ARM_REFUSED_BATTERY:
        return "battery low";
    case ARM_REFUSED_FLYING:
        return "not landed";
    }
    return "?";
}
