/* mav_magcal.h - ArduPilot's on-board compass calibration protocol over the flight core's
 * on-board fit (sensors/magcal.h), as MAVProxy's `magcal start|accept|cancel` drives it.
 *
 * MAV_CMD_DO_START_MAG_CAL (42424; param1 mask: 0 or bit 0, param3 autosave) starts collecting
 * while disarmed; MAG_CAL_PROGRESS goes out at 4 Hz while it runs, then MAG_CAL_REPORT at 1 Hz
 * (ten times) with the result: fitness = RMS residual [mG], ofs = MAG_OFS_* (subtracted from
 * the raw reading, so of opposite sign to ArduPilot's added COMPASS_OFS), diag / offdiag = the
 * symmetric MAG_SI_* matrix. With autosave the result goes into the parameters and EEPROM at
 * once; otherwise MAV_CMD_DO_ACCEPT_MAG_CAL (42425) does it, MAV_CMD_DO_CANCEL_MAG_CAL (42426)
 * drops it. Arming cancels a calibration.
 *
 * Free of the generated MAVLink headers: mav.c asks what is due and sends it.
 */
#ifndef MAV_MAGCAL_H
#define MAV_MAGCAL_H

#include <stdbool.h>
#include <stdint.h>

enum {
    MAV_MAGCAL_CMD_START = 42424,
    MAV_MAGCAL_CMD_ACCEPT = 42425,
    MAV_MAGCAL_CMD_CANCEL = 42426,
    MAV_MAGCAL_SEND_NONE = 0,
    MAV_MAGCAL_SEND_PROGRESS = 1,
    MAV_MAGCAL_SEND_REPORT = 2,
    MAV_MAGCAL_REPORTS = 10,
    /* MAVLink's MAV_RESULT and MAG_CAL_STATUS numbers (checked against the generated headers
     * in mav.c) */
    MAV_MAGCAL_RES_ACCEPTED = 0,
    MAV_MAGCAL_RES_DENIED = 2,
    MAV_MAGCAL_RES_FAILED = 4,
    MAV_MAGCAL_ST_RUNNING_ONE = 2,
    MAV_MAGCAL_ST_RUNNING_TWO = 3,
    MAV_MAGCAL_ST_SUCCESS = 4
};

/* True for the three commands; *result gets the MAV_RESULT. */
bool mav_magcal_command(uint16_t command, const float p[7], uint32_t now_us, uint8_t *result);
/* What the link should send now (MAV_MAGCAL_SEND_*); call mav_magcal_sent once it went out. */
uint8_t mav_magcal_due(uint32_t now_us);
void mav_magcal_sent(uint8_t what, uint32_t now_us);
/* MAG_CAL_STATUS of the running or finished calibration. */
uint8_t mav_magcal_status(void);
bool mav_magcal_autosaved(void);
/* After a calibration was applied: the next parameter id to send as PARAM_VALUE, or -1. */
int16_t mav_magcal_announce(void);
void mav_magcal_reset(void);

#endif
