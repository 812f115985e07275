/* mav_auth.c - the MAVLink command gate (MAV_GCS_SYSID). */
#include "telemetry/mav_auth.h"

#include "config/param.h"

enum { MAV_AUTH_SAY_EVERY_US = 1000000u };

static uint32_t mav_auth_said_us;
static uint8_t mav_auth_said_sysid;
static bool mav_auth_said;

void mav_auth_init(void)
{
    mav_auth_said = false;
}

uint8_t mav_auth_gcs(void)
{
    return (uint8_t)param_values[P_MAV_GCS_SYSID];
}

/* Messages and commands that only read: open to every peer. */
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
    if (mav_auth_said && sysid == mav_auth_said_sysid &&
        (uint32_t)(now_us - mav_auth_said_us) < MAV_AUTH_SAY_EVERY_US) {
        return false;
    }
    mav_auth_said = true;
    mav_auth_said_sysid = sysid;
    mav_auth_said_us = now_us;
    return true;
}
