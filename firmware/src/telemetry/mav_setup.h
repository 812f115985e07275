/* mav_setup.h - the setup commands of a configurator, behind small hooks in mav.c and fc.c.
 *
 *  - six-position accelerometer calibration: PREFLIGHT_CALIBRATION param5 = 1; the board asks for
 *    each position with ACCELCAL_VEHICLE_POS (a COMMAND_LONG to the ground station) and a
 *    "Place vehicle ..." STATUSTEXT; the ground station answers with COMMAND_ACK result 1
 *    (MAVProxy's accelcal) or ACCELCAL_VEHICLE_POS with the position (QGroundControl's way);
 *  - ESC calibration: PREFLIGHT_CALIBRATION param7 = 1 asks (the ACK's result_param2 carries a
 *    confirmation number), the same command with param6 = that number confirms (high pulse),
 *    and once more goes to the low pulse; see flight/motor_test.h;
 *  - DO_MOTOR_TEST (209), PREFLIGHT_REBOOT_SHUTDOWN (246).
 * The link to the ground station counts as alive while its HEARTBEATs arrive
 * (MAV_SETUP_LINK_US); motor test and ESC calibration need it.
 */
#ifndef MAV_SETUP_H
#define MAV_SETUP_H

#include <stdbool.h>
#include <stdint.h>

#include "flight/accel_cal.h"
#include "flight/motor_test.h"
#include "telemetry/mav_text.h"

enum {
    MAV_SETUP_LINK_US = 3000000,     /* ground-station heartbeat timeout */
    MAV_SETUP_REBOOT_DELAY_US = 200000, /* time for the ACK to leave before the reset */
    MAV_SETUP_POS_REPEAT_US = 1000000,  /* position requests repeat while unanswered */
    MAV_SETUP_TEXTS = 4,
    MAV_SETUP_CMD_ACCELCAL_POS = 42429  /* MAV_CMD_ACCELCAL_VEHICLE_POS (ardupilotmega) */
};

typedef struct {
    uint8_t code, arg;
    float value;
} mav_setup_text_t;

typedef struct {
    acal_t acal;
    mtest_t mtest;
    uint32_t gcs_heartbeat_us;
    bool gcs_seen;
    bool reboot_due;
    bool save_pending; /* a calibration result waits for the EEPROM save rate limit */
    uint32_t reboot_at_us;
    uint16_t reboots;       /* reboot requests carried out (the native HAL returns) */
    bool pos_due;           /* an ACCELCAL_VEHICLE_POS to send */
    bool pos_repeat;        /* ...and again every MAV_SETUP_POS_REPEAT_US until answered */
    float pos_value;
    uint32_t pos_next_us;
    mav_setup_text_t texts[MAV_SETUP_TEXTS];
    uint8_t text_head, text_count;
} mav_setup_t;

/* A COMMAND_LONG / COMMAND_INT as the handlers see it: param1..param7 as sent, and each as the
 * whole number it is (mav_setup_cmd_whole), so the many "param is 0 / 1 / 2" checks are integer
 * comparisons instead of a soft-float call each. */
#define MAV_SETUP_NOT_WHOLE INT32_MIN
typedef struct {
    uint16_t command;
    float p[7];
    int32_t w[7]; /* p[i] if it is a whole number within +-0xFFFFFF, else MAV_SETUP_NOT_WHOLE */
} mav_cmd_t;
/* Fills c->w from c->p. */
void mav_setup_cmd_whole(mav_cmd_t *c);

void mav_setup_init(void);
/* Once per tick from mav_tick, before the received bytes are handled. */
void mav_setup_tick(uint32_t now_us);
/* A COMMAND_LONG / COMMAND_INT this module owns: true, with the ACK's result and param2. */
bool mav_setup_command(const mav_cmd_t *c, uint32_t now_us, uint8_t *result, int32_t *param2);
void mav_setup_heartbeat(uint32_t now_us);
/* A COMMAND_ACK from the ground station (MAVProxy's accelcal answers with these). */
void mav_setup_gcs_ack(uint16_t command, uint8_t result, uint32_t now_us);
/* Any arming request: a motor test or ESC calibration stops at once. */
void mav_setup_arming_attempt(void);
/* The disarmed loop's one exception to 1000 us; false (esc untouched) when nothing runs. */
bool mav_setup_motor_output(uint16_t esc[4], uint32_t now_us);
/* The accelerometer calibration holds the vehicle like the gyro calibration: no arming. */
bool mav_setup_calibrating(void);

/* For mav_tx: the ACCELCAL_VEHICLE_POS due now (param1), and the status texts. */
bool mav_setup_pos_due(uint32_t now_us, float *pos);
void mav_setup_pos_sent(uint32_t now_us);
bool mav_setup_text_pending(void);
uint8_t mav_setup_text_pop(mav_text_t *t);

const mav_setup_t *mav_setup_state(void);

#endif
