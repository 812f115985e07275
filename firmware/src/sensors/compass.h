/* compass.h - the flight core's magnetometer: calibration applied, heading fused, on-board
 * calibration fed.
 *
 * Units: milligauss (mG) everywhere, body FRD axes, the units of RAW_IMU/SCALED_IMU's mag
 * fields (1 mG = 0.1 uT). Calibration: m_cal = W (m_raw - b), b = MAG_OFS_*, W the symmetric
 * MAG_SI_* matrix; MAG_FIELD is the calibrated field strength |m_cal| and 0 means "not
 * calibrated": the heading then stays gyro-only, as it does with MAG_TAU = 0 or no magnetometer.
 */
#ifndef COMPASS_H
#define COMPASS_H

#include <stdbool.h>
#include <stdint.h>

#include "config/param.h"
#include "drivers/mpu.h"
#include "flight/attitude.h"
#include "flight/heading.h"
#include "sensors/magcal.h"

/* The on-board calibration (sensors/magcal.c behind MAVLink's DO_START_MAG_CAL) costs about
 * 8 KB of flash and 560 B of SRAM. A build without the room sets FC_ONBOARD_MAGCAL 0 (see
 * firmware/avr.mk): the commands then answer UNSUPPORTED; the calibration itself, its use for
 * the heading and the host's `megafc magcal` are unchanged. */
#ifndef FC_ONBOARD_MAGCAL
#define FC_ONBOARD_MAGCAL 1
#endif

typedef struct {
    int32_t cal_q[3];    /* mG Q13, calibrated: what the heading takes */
    int16_t mq[9];       /* counts -> calibrated mG, Q13: W * (axis map, ASA, 1.5 mG) */
    int32_t oq[3];       /* W * offsets, mG Q13 */
    bool q_built;        /* mq/oq hold the present parameters */
    bool fresh;          /* raw/cal hold a sample the heading has not used yet */
    bool use;            /* calibrated and enabled: the heading may use the magnetometer */
    bool healthy;        /* the last samples were inside the field window */
    hdg_config_t hcfg;
    param_cache_t cache; /* of hcfg, use and q_built (mq/oq come from MAG_OFS_*, MAG_SI_*) */
    hdg_t hdg;
#if FC_ONBOARD_MAGCAL
    float raw[3];        /* mG, body axes, factory ASA applied, before calibration (filled only
                          * while an on-board calibration collects) */
    magcal_t cal_run;    /* on-board calibration */
    bool cal_autosave;
#endif
} compass_t;

/* After the parameters are loaded. */
void compass_init(compass_t *c);
/* Re-reads the MAG_* parameters when any parameter changed (a generation compare otherwise). */
void compass_refresh(compass_t *c);
/* A new AK8963 sample: raw counts to calibrated mG body axes in integers (one 3 x 3 product of
 * int16s; in float ~27 operations, ~3,500 AVR cycles), and (collecting) the on-board
 * calibration's sample. */
void compass_sample(compass_t *c, const mpu_t *m);
/* Axis i of the last calibrated sample in mG (cal_q as a float, for telemetry). */
float compass_cal_mg(const compass_t *c, uint8_t i);
/* Fuses the last fresh sample into yaw (call on a tick of its own, see fc.c). */
void compass_heading(compass_t *c, att_t *a);
/* Yaw was reset (gyro calibration): the next sample sets it outright. */
void compass_heading_reset(compass_t *c);
/* One bounded step of an on-board calibration solve, when one is running. */
void compass_tick(compass_t *c);
/* An on-board calibration is collecting samples (the vehicle is being turned by hand). */
bool compass_cal_collecting(const compass_t *c);

/* On-board calibration (telemetry: MAV_CMD_DO_START/ACCEPT/CANCEL_MAG_CAL). */
bool compass_cal_start(compass_t *c, bool present, bool autosave);
void compass_cal_cancel(compass_t *c);
/* Writes a successful result into the parameters (not yet to EEPROM); false if there is none
 * or a value is refused. */
bool compass_cal_apply(compass_t *c);
enum { COMPASS_CAL_PARAMS = 10 };
/* Parameter id of the i-th value a calibration writes (MAG_OFS_*, MAG_SI_*, MAG_FIELD). */
uint8_t compass_cal_param(uint8_t i);

#endif
