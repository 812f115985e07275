/* mav_magcal.c - the compass calibration commands and the timing of their reports. */
#include "telemetry/mav_magcal.h"

#include <math.h>

#include "config/param.h"
#include "fc.h"

#if FC_ONBOARD_MAGCAL

enum {
    MAV_MAGCAL_PROGRESS_US = 250000,
    MAV_MAGCAL_REPORT_US = 1000000
};

static struct {
    uint32_t next_us;
    uint8_t reports_left;
    bool autosaved;
    bool reported_state; /* the finished run has had its report sequence started */
    uint8_t announce;    /* calibration parameters still to be sent as PARAM_VALUE */
    bool save_pending;   /* EEPROM save waiting for the store's rate limit */
} mmc;

static compass_t *mav_magcal_compass(void)
{
    return fc_compass();
}

void mav_magcal_reset(void)
{
    mmc.next_us = 0;
    mmc.reports_left = 0;
    mmc.autosaved = false;
    mmc.reported_state = false;
    mmc.announce = 0;
}

static void mav_magcal_try_save(uint32_t now_us)
{
    if (mmc.save_pending && param_save(now_us) != PARAM_SAVE_TOO_SOON) {
        mmc.save_pending = false;
    }
}

static bool mav_magcal_save(compass_t *c, uint32_t now_us)
{
    if (!compass_cal_apply(c)) {
        return false;
    }
    mmc.save_pending = true; /* the store refuses writes too close together: retried */
    mav_magcal_try_save(now_us);
    mmc.autosaved = true;
    mmc.announce = COMPASS_CAL_PARAMS; /* ground stations' parameter caches follow */
    return true;
}

int16_t mav_magcal_announce(void)
{
    if (mmc.announce == 0u) {
        return -1;
    }
    mmc.announce--;
    return (int16_t)compass_cal_param((uint8_t)(COMPASS_CAL_PARAMS - 1u - mmc.announce));
}

bool mav_magcal_command(uint16_t command, const float p[7], uint32_t now_us, uint8_t *result)
{
    compass_t *c = mav_magcal_compass();
    const fc_t *f = fc_state();
    switch (command) {
    case MAV_MAGCAL_CMD_START: {
        uint32_t mask = isfinite(p[0]) && p[0] >= 0.0f ? (uint32_t)p[0] : 0xFFu;
        if (arm_is_armed(&f->arm)) {
            *result = MAV_MAGCAL_RES_DENIED;
        } else if ((mask != 0u && (mask & 1u) == 0u) ||
                   !compass_cal_start(c, f->mpu.mag_present, p[2] == 1.0f)) {
            *result = MAV_MAGCAL_RES_FAILED; /* no such magnetometer */
        } else {
            mav_magcal_reset();
            mmc.next_us = now_us;
            *result = MAV_MAGCAL_RES_ACCEPTED;
        }
        return true;
    }
    case MAV_MAGCAL_CMD_ACCEPT:
        if (c->cal_run.state == MAGCAL_SUCCESS) {
            *result = (mmc.autosaved || mav_magcal_save(c, now_us)) ? MAV_MAGCAL_RES_ACCEPTED
                                                             : MAV_MAGCAL_RES_FAILED;
            mmc.reports_left = 0;
        } else {
            *result = MAV_MAGCAL_RES_FAILED;
        }
        return true;
    case MAV_MAGCAL_CMD_CANCEL:
        compass_cal_cancel(c);
        mmc.reports_left = 0;
        *result = MAV_MAGCAL_RES_ACCEPTED;
        return true;
    default:
        return false;
    }
}

uint8_t mav_magcal_due(uint32_t now_us)
{
    compass_t *c = mav_magcal_compass();
    uint8_t st = c->cal_run.state;
    mav_magcal_try_save(now_us);
    if (st == MAGCAL_IDLE) {
        return MAV_MAGCAL_SEND_NONE;
    }
    if ((st == MAGCAL_SUCCESS || st == MAGCAL_FAILED) && !mmc.reported_state) {
        mmc.reported_state = true;
        mmc.reports_left = MAV_MAGCAL_REPORTS;
        mmc.next_us = now_us;
        if (st == MAGCAL_SUCCESS && c->cal_autosave && !arm_is_armed(&fc_state()->arm)) {
            (void)mav_magcal_save(c, now_us);
        }
    }
    if ((int32_t)(now_us - mmc.next_us) < 0) {
        return MAV_MAGCAL_SEND_NONE;
    }
    if (st == MAGCAL_COLLECTING || st == MAGCAL_SOLVING) {
        return MAV_MAGCAL_SEND_PROGRESS;
    }
    return (mmc.reports_left > 0u) ? MAV_MAGCAL_SEND_REPORT : MAV_MAGCAL_SEND_NONE;
}

void mav_magcal_sent(uint8_t what, uint32_t now_us)
{
    if (what == MAV_MAGCAL_SEND_PROGRESS) {
        mmc.next_us = now_us + MAV_MAGCAL_PROGRESS_US;
    } else if (what == MAV_MAGCAL_SEND_REPORT) {
        mmc.next_us = now_us + MAV_MAGCAL_REPORT_US;
        if (mmc.reports_left > 0u) {
            mmc.reports_left--;
        }
    }
}

uint8_t mav_magcal_status(void)
{
    const magcal_t *m = &fc_state()->compass.cal_run;
    switch (m->state) {
    case MAGCAL_COLLECTING:
        return MAV_MAGCAL_ST_RUNNING_ONE;
    case MAGCAL_SOLVING:
        return MAV_MAGCAL_ST_RUNNING_TWO;
    case MAGCAL_SUCCESS:
        return MAV_MAGCAL_ST_SUCCESS;
    case MAGCAL_FAILED:
        return m->fail;
    default:
        return 0;
    }
}

bool mav_magcal_autosaved(void)
{
    return mmc.autosaved;
}

#else /* no on-board calibration in this build: the commands are UNSUPPORTED */

bool mav_magcal_command(uint16_t command, const float p[7], uint32_t now_us, uint8_t *result)
{
    (void)command;
    (void)p;
    (void)now_us;
    (void)result;
    return false;
}

uint8_t mav_magcal_due(uint32_t now_us)
{
    (void)now_us;
    return MAV_MAGCAL_SEND_NONE;
}

void mav_magcal_sent(uint8_t what, uint32_t now_us)
{
    (void)what;
    (void)now_us;
}

uint8_t mav_magcal_status(void)
{
    return 0;
}

bool mav_magcal_autosaved(void)
{
    return false;
}

void mav_magcal_reset(void)
{
}

int16_t mav_magcal_announce(void)
{
    return -1;
}

#endif
