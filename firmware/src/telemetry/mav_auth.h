/* mav_auth.h - who may change the vehicle's state over MAVLink: the one gate.
 *
 * mav.c fills a mav_auth_msg_t for every received frame and asks mav_auth_allows() before its
 * dispatch. Reading is open to everyone (HEARTBEAT, parameter reads and lists, mission list,
 * message requests); everything that changes state (arming, modes, PARAM_SET, setpoints,
 * RC override, calibration, storage, stream rates: every other COMMAND_LONG/INT) is taken only
 * from MAV_GCS_SYSID, or from anyone while it is 0. Message signing adds its check here.
 */
#ifndef MAV_AUTH_H
#define MAV_AUTH_H

#include <stdbool.h>
#include <stdint.h>

/* What the gate looks at: the frame's header and, for commands, the command id. */
typedef struct {
    uint32_t msgid;
    uint16_t command; /* COMMAND_LONG / COMMAND_INT only, else 0 */
    uint8_t sysid, compid;
} mav_auth_msg_t;

/* MAVLink ids the gate knows (equal to the generated ones; mav.c checks). */
enum {
    MAV_AUTH_MSG_HEARTBEAT = 0,
    MAV_AUTH_MSG_PARAM_REQUEST_READ = 20,
    MAV_AUTH_MSG_PARAM_REQUEST_LIST = 21,
    MAV_AUTH_MSG_MISSION_REQUEST_LIST = 43,
    MAV_AUTH_MSG_COMMAND_INT = 75,
    MAV_AUTH_MSG_COMMAND_LONG = 76,
    MAV_AUTH_CMD_GET_MESSAGE_INTERVAL = 510,
    MAV_AUTH_CMD_REQUEST_MESSAGE = 512,
    MAV_AUTH_CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520
};

void mav_auth_init(void);
/* True when msg may be acted on. */
bool mav_auth_allows(const mav_auth_msg_t *msg);
/* A refusal is said at most once a second (and at once for a new sender): true when this one
 * should be. */
bool mav_auth_should_say(uint8_t sysid, uint32_t now_us);
/* The sysid that may command (MAV_GCS_SYSID), 0 = anyone. */
uint8_t mav_auth_gcs(void);

#endif
