/* mav_text.c - the words of every STATUSTEXT, kept in flash and put together without printf.
 *
 * Pure: events and notes in, a text and its severity out. mav.c sends them.
 */
#include "telemetry/mav_text.h"

#include <math.h>

#include "fc.h"
#include "fc_imu.h"
#include "hal/hal_rom.h"

#define MAV_TEXT(name, s) static const char name[] HAL_ROM = s
MAV_TEXT(mav_s_boot, "megafc booted");
MAV_TEXT(mav_s_armed, "Armed");
MAV_TEXT(mav_s_disarmed, "Disarmed");
MAV_TEXT(mav_s_arm_refused, "Arm refused: ");
MAV_TEXT(mav_s_ar_cal, "gyro calibrating");
MAV_TEXT(mav_s_ar_sensor, "IMU not healthy");
MAV_TEXT(mav_s_ar_throttle, "throttle not low");
MAV_TEXT(mav_s_ar_rc, "no RC signal");
MAV_TEXT(mav_s_ar_failsafe, "failsafe active");
MAV_TEXT(mav_s_ar_battery, "battery low");
MAV_TEXT(mav_s_failsafe, "Failsafe: ");
MAV_TEXT(mav_s_fs_idle, "cleared");
MAV_TEXT(mav_s_fs_guard, "RC lost, levelling");
MAV_TEXT(mav_s_fs_landing, "landing");
MAV_TEXT(mav_s_fs_touchdown, "touchdown, motors idle");
MAV_TEXT(mav_s_fs_landed, "landed, motors off");
MAV_TEXT(mav_s_fs_rx, " (RC lost)");
MAV_TEXT(mav_s_fs_bat, " (battery critical)");
MAV_TEXT(mav_s_crash, "Crash: motors off, disarmed: ");
MAV_TEXT(mav_s_crash_att, "attitude error");
MAV_TEXT(mav_s_crash_inv, "inverted");
MAV_TEXT(mav_s_disarm_refused, "Disarm refused: not landed");
MAV_TEXT(mav_s_disarm_force, " (force: param2 21196)");
MAV_TEXT(mav_s_bat_crit, "Battery critical: landing at ");
MAV_TEXT(mav_s_bat_bad, "Battery reading implausible: compensation fading out");
MAV_TEXT(mav_s_bat_ok, "Battery above low again: ");
MAV_TEXT(mav_s_bat_low, "Battery low: ");
MAV_TEXT(mav_s_volt, " V");
MAV_TEXT(mav_s_gyro_done, "Gyro calibrated");
MAV_TEXT(mav_s_gyro_restart, "Gyro calibration restarted: board moved");
MAV_TEXT(mav_s_imu_fault, "IMU fault: ");
MAV_TEXT(mav_s_imu_absent, "no MPU at 0x68");
MAV_TEXT(mav_s_imu_whoami, "unknown WHO_AM_I");
MAV_TEXT(mav_s_imu_bus, "I2C bus error");
MAV_TEXT(mav_s_imu_mag, "AK8963 magnetometer missing");
MAV_TEXT(mav_s_defaults, "Params at defaults: EEPROM ");
MAV_TEXT(mav_s_ld_magic, "blank");
MAV_TEXT(mav_s_ld_layout, "of another layout");
MAV_TEXT(mav_s_ld_crc, "CRC bad");
MAV_TEXT(mav_s_ld_value, "holds a bad value");
MAV_TEXT(mav_s_level_done, "Level calibrated");
MAV_TEXT(mav_s_level_failed, "Level calibration failed: board not level");
MAV_TEXT(mav_s_offb_lost, "Offboard lost: setpoint timeout");
MAV_TEXT(mav_s_event, "Event ");
MAV_TEXT(mav_s_refused, " refused: ");
MAV_TEXT(mav_s_pr_finite, "not a finite number");
MAV_TEXT(mav_s_pr_range, "out of range ");
MAV_TEXT(mav_s_pr_int, "not an integer");
MAV_TEXT(mav_s_pr_armed, "only while disarmed");
MAV_TEXT(mav_s_no_param, ": no such parameter");
MAV_TEXT(mav_s_param_idx, "Param #");
MAV_TEXT(mav_s_dotdot, "..");
MAV_TEXT(mav_s_eq, "=");
MAV_TEXT(mav_s_cal_armed, "Calibration refused: armed");
MAV_TEXT(mav_s_gyro_refused, "Gyro calibration refused: no IMU");
MAV_TEXT(mav_s_level_refused, "Level calibration refused: no IMU");
MAV_TEXT(mav_s_storage_armed, "Storage refused: armed");
MAV_TEXT(mav_s_saved, "Params saved to EEPROM: ");
MAV_TEXT(mav_s_save_failed, "EEPROM write verify failed");
MAV_TEXT(mav_s_loaded, "Params loaded from EEPROM");
MAV_TEXT(mav_s_load_failed, "EEPROM load failed, values kept: ");
MAV_TEXT(mav_s_reset, "Params reset to defaults (not saved)");
MAV_TEXT(mav_s_offb_refused, "Offboard setpoint refused: ");
MAV_TEXT(mav_s_of_armed, "not armed");
MAV_TEXT(mav_s_of_mode, "not in offboard mode");
MAV_TEXT(mav_s_of_finite, "not finite");
MAV_TEXT(mav_s_of_quat, "quaternion not unit");
MAV_TEXT(mav_s_of_mask, "type mask unsupported");
MAV_TEXT(mav_s_mode_refused, "Offboard mode refused: arm first");
MAV_TEXT(mav_s_mode_offb, "Mode: offboard");
MAV_TEXT(mav_s_mode_stab, "Mode: stabilize");
MAV_TEXT(mav_s_save_soon, "Save refused: one EEPROM write per 2 s");
MAV_TEXT(mav_s_save_same, "Params unchanged: EEPROM not rewritten");
MAV_TEXT(mav_s_pr_type, "param_type does not match");
MAV_TEXT(mav_s_kept, "Params loaded, at default: ");
MAV_TEXT(mav_s_more, " more refused");
MAV_TEXT(mav_s_plus, " (+");
MAV_TEXT(mav_s_close, ")");
MAV_TEXT(mav_s_auth_msg, "Signing: msg ");
MAV_TEXT(mav_s_auth_unsigned, "unsigned");
MAV_TEXT(mav_s_auth_bad, "bad signature");
MAV_TEXT(mav_s_auth_replay, "old timestamp");
MAV_TEXT(mav_s_auth_busy, "verifier busy");
MAV_TEXT(mav_s_auth_nokey, "signed, no key set");
MAV_TEXT(mav_s_sign_set, "Signing key set");
MAV_TEXT(mav_s_sign_cleared, "Signing key cleared");
MAV_TEXT(mav_s_sign_sticks, "Signing key cleared by stick gesture");
MAV_TEXT(mav_s_sign_armed, "Signing setup refused: armed");
MAV_TEXT(mav_s_pr_flight, "in flight only ");
MAV_TEXT(mav_s_mode_owned, "Offboard mode refused: another client flies");
MAV_TEXT(mav_s_mode_not_gcs, "Offboard mode refused: not MAV_GCS_SYSID");
MAV_TEXT(mav_s_mode_failsafe, "Offboard mode refused: RC failsafe");
MAV_TEXT(mav_s_of_owner, "not the offboard owner");
MAV_TEXT(mav_s_offb_end, "Offboard ended: ");
MAV_TEXT(mav_s_oe_sticks, "pilot sticks");
MAV_TEXT(mav_s_oe_aux, "pilot aux switch");
MAV_TEXT(mav_s_oe_rc, "RC lost, failsafe");
MAV_TEXT(mav_s_oe_gcs, "GCS heartbeat lost");
MAV_TEXT(mav_s_auth, "Refused sysid ");
MAV_TEXT(mav_s_auth_gcs, ": only MAV_GCS_SYSID ");
MAV_TEXT(mav_s_auth_cmds, " commands");
MAV_TEXT(mav_s_imu, "IMU ");
MAV_TEXT(mav_s_imu_degraded, "degraded: ");
MAV_TEXT(mav_s_imu_lost, "lost: ");
MAV_TEXT(mav_s_imu_blind, "blind descent: ");
MAV_TEXT(mav_s_imu_cut, "motors stopped: ");
MAV_TEXT(mav_s_imu_c_bus, "reads fail");
MAV_TEXT(mav_s_imu_c_frozen, "data frozen");
MAV_TEXT(mav_s_imu_c_bad, "data implausible");
MAV_TEXT(mav_s_imu_recovered, "IMU recovered after re-init");


static void mav_txt_rom(mav_text_t *t, const char *rom)
{
    for (;;) {
        char c = (char)hal_rom_byte(rom);
        if (c == '\0' || t->n >= MAV_TEXT_LEN) {
            return;
        }
        t->s[t->n++] = c;
        rom++;
    }
}

static void mav_txt_ram(mav_text_t *t, const char *s, uint8_t max)
{
    for (uint8_t i = 0; i < max && s[i] != '\0' && t->n < MAV_TEXT_LEN; i++) {
        t->s[t->n++] = s[i];
    }
}

static void mav_txt_char(mav_text_t *t, char c)
{
    if (t->n < MAV_TEXT_LEN) {
        t->s[t->n++] = c;
    }
}

/* Bytes a peer sent: printable ASCII as is, anything else (escape sequences) as '?'. */
static void mav_txt_peer(mav_text_t *t, const char *s, uint8_t max)
{
    for (uint8_t i = 0; i < max && s[i] != '\0'; i++) {
        unsigned char c = (unsigned char)s[i];
        mav_txt_char(t, (c >= 0x20u && c <= 0x7Eu) ? (char)c : '?');
    }
}

static void mav_txt_uint(mav_text_t *t, uint32_t v, uint8_t min_digits)
{
    char d[10];
    uint8_t k = 0;
    do {
        d[k++] = (char)('0' + (v % 10u));
        v /= 10u;
    } while (v != 0u && k < sizeof(d));
    while (k < min_digits && k < sizeof(d)) {
        d[k++] = '0';
    }
    while (k > 0) {
        mav_txt_char(t, d[--k]);
    }
}

/* Up to four decimals, trailing zeros dropped: 0.072, 25, -0.3. No printf on the AVR. */
static void mav_txt_float(mav_text_t *t, float v)
{
    if (isnan(v)) {
        mav_txt_ram(t, "nan", 3);
        return;
    }
    if (v < 0.0f) {
        mav_txt_char(t, '-');
        v = -v;
    }
    if (isinf(v) || v >= 1e9f) {
        mav_txt_ram(t, "inf", 3);
        return;
    }
    if (v >= 1e5f) {
        mav_txt_uint(t, (uint32_t)(v + 0.5f), 1);
        return;
    }
    /* Scaled so the product stays below 2^24, where a float is still exact: 32767 must not come
     * out as 32767.0016. */
    uint32_t scale = (v < 1000.0f) ? 10000u : 10u;
    uint8_t digits = (v < 1000.0f) ? 4u : 1u;
    uint32_t x = (uint32_t)(v * (float)scale + 0.5f);
    mav_txt_uint(t, x / scale, 1);
    uint32_t frac = x % scale;
    if (frac != 0u) {
        while (frac % 10u == 0u) {
            frac /= 10u;
            digits--;
        }
        mav_txt_char(t, '.');
        mav_txt_uint(t, frac, digits);
    }
}

static const char *mav_arm_text(uint8_t r)
{
    switch (r) {
    case ARM_REFUSED_CALIBRATING:
        return mav_s_ar_cal;
    case ARM_REFUSED_SENSOR:
        return mav_s_ar_sensor;
    case ARM_REFUSED_THROTTLE:
        return mav_s_ar_throttle;
    case ARM_REFUSED_RC:
        return mav_s_ar_rc;
    case ARM_REFUSED_FAILSAFE:
        return mav_s_ar_failsafe;
    case ARM_REFUSED_FLYING:
        return mav_s_disarm_refused;
    default:
        return mav_s_ar_battery;
    }
}

static const char *mav_load_text(uint8_t r)
{
    switch (r) {
    case PARAM_LOAD_BAD_MAGIC:
        return mav_s_ld_magic;
    case PARAM_LOAD_BAD_LAYOUT:
        return mav_s_ld_layout;
    case PARAM_LOAD_BAD_CRC:
        return mav_s_ld_crc;
    default:
        return mav_s_ld_value;
    }
}

uint8_t mav_event_text(const fc_event_t *e, mav_text_t *t)
{
    switch (e->code) {
    case FC_EVT_BOOT:
        mav_txt_rom(t, mav_s_boot);
        return MAV_TEXT_SEV_INFO;
    case FC_EVT_ARMED:
        mav_txt_rom(t, mav_s_armed);
        return MAV_TEXT_SEV_INFO;
    case FC_EVT_DISARMED:
        mav_txt_rom(t, mav_s_disarmed);
        return MAV_TEXT_SEV_INFO;
    case FC_EVT_ARM_REFUSED:
        mav_txt_rom(t, mav_s_arm_refused);
        mav_txt_rom(t, mav_arm_text(e->arg));
        return MAV_TEXT_SEV_WARNING;
    case FC_EVT_FAILSAFE: {
        uint8_t phase = e->arg & 0x0Fu;
        uint8_t cause = (uint8_t)(e->arg >> 4);
        mav_txt_rom(t, mav_s_failsafe);
        mav_txt_rom(t, phase == FS_GUARD       ? mav_s_fs_guard
                       : phase == FS_LANDING   ? mav_s_fs_landing
                       : phase == FS_TOUCHDOWN ? mav_s_fs_touchdown
                       : phase == FS_LANDED    ? mav_s_fs_landed
                                               : mav_s_fs_idle);
        if (phase == FS_LANDING) {
            mav_txt_rom(t, cause == FS_CAUSE_BATTERY ? mav_s_fs_bat : mav_s_fs_rx);
        }
        return phase == FS_IDLE ? MAV_TEXT_SEV_NOTICE : MAV_TEXT_SEV_CRITICAL;
    }
    case FC_EVT_CRASH:
        mav_txt_rom(t, mav_s_crash);
        mav_txt_rom(t, e->arg == CRASH_INVERTED ? mav_s_crash_inv : mav_s_crash_att);
        return MAV_TEXT_SEV_EMERGENCY;
    case FC_EVT_DISARM_REFUSED:
        mav_txt_rom(t, mav_s_disarm_refused);
        if (e->arg == 1u) {
            mav_txt_rom(t, mav_s_disarm_force);
        }
        return MAV_TEXT_SEV_WARNING;
    case FC_EVT_BATTERY_CRIT:
        mav_txt_rom(t, mav_s_bat_crit);
        mav_txt_float(t, (float)(int32_t)(fc_state()->bat.volts * 100.0f) * 0.01f);
        mav_txt_rom(t, mav_s_volt);
        return MAV_TEXT_SEV_CRITICAL;
    case FC_EVT_BATTERY_BAD:
        mav_txt_rom(t, mav_s_bat_bad);
        return MAV_TEXT_SEV_WARNING;
    case FC_EVT_BATTERY_OK:
        mav_txt_rom(t, mav_s_bat_ok);
        mav_txt_float(t, (float)(int32_t)(fc_state()->bat.volts * 100.0f) * 0.01f);
        mav_txt_rom(t, mav_s_volt);
        return MAV_TEXT_SEV_INFO;
    case FC_EVT_LOW_BATTERY:
        mav_txt_rom(t, mav_s_bat_low);
        mav_txt_float(t, (float)(int32_t)(fc_state()->bat.volts * 100.0f) * 0.01f);
        mav_txt_rom(t, mav_s_volt);
        return MAV_TEXT_SEV_WARNING;
    case FC_EVT_GYRO_CAL_DONE:
        mav_txt_rom(t, mav_s_gyro_done);
        return MAV_TEXT_SEV_INFO;
    case FC_EVT_GYRO_CAL_RESTART:
        mav_txt_rom(t, mav_s_gyro_restart);
        return MAV_TEXT_SEV_NOTICE;
    case FC_EVT_IMU_FAULT:
        mav_txt_rom(t, mav_s_imu_fault);
        mav_txt_rom(t, e->arg == MPU_ERR_ABSENT   ? mav_s_imu_absent
                       : e->arg == MPU_ERR_WHOAMI ? mav_s_imu_whoami
                       : e->arg == MPU_ERR_MAG    ? mav_s_imu_mag
                                                  : mav_s_imu_bus);
        return e->arg == MPU_ERR_MAG ? MAV_TEXT_SEV_WARNING : MAV_TEXT_SEV_ERROR;
    case FC_EVT_PARAM_DEFAULTS:
        mav_txt_rom(t, mav_s_defaults);
        mav_txt_rom(t, mav_load_text(e->arg));
        return MAV_TEXT_SEV_WARNING;
    case FC_EVT_PARAM_PARTIAL:
        mav_txt_rom(t, mav_s_kept);
        mav_txt_uint(t, e->arg, 1);
        return MAV_TEXT_SEV_NOTICE;
    case FC_EVT_LEVEL_CAL_DONE:
        mav_txt_rom(t, mav_s_level_done);
        return MAV_TEXT_SEV_INFO;
    case FC_EVT_LEVEL_CAL_FAILED:
        mav_txt_rom(t, mav_s_level_failed);
        return MAV_TEXT_SEV_WARNING;
    case FC_EVT_OFFBOARD_LOST:
        if (e->arg == OFFB_EXIT_TIMEOUT) {
            mav_txt_rom(t, mav_s_offb_lost);
        } else {
            mav_txt_rom(t, mav_s_offb_end);
            mav_txt_rom(t, e->arg == OFFB_EXIT_STICKS ? mav_s_oe_sticks
                           : e->arg == OFFB_EXIT_AUX  ? mav_s_oe_aux
                           : e->arg == OFFB_EXIT_RC_LOST ? mav_s_oe_rc
                                                         : mav_s_oe_gcs);
        }
        return MAV_TEXT_SEV_WARNING;
    case FC_EVT_IMU_HEALTH: {
        uint8_t what = (uint8_t)(e->arg >> 4), cause = (uint8_t)(e->arg & 0x0Fu);
        mav_txt_rom(t, mav_s_imu);
        mav_txt_rom(t, what == FC_IMU_REPORTED_DEGRADED ? mav_s_imu_degraded
                       : what == FC_IMU_REPORTED_LOST   ? mav_s_imu_lost
                       : what == FC_IMU_REPORTED_BLIND  ? mav_s_imu_blind
                                                        : mav_s_imu_cut);
        mav_txt_rom(t, cause == IMUH_CAUSE_FROZEN        ? mav_s_imu_c_frozen
                       : cause == IMUH_CAUSE_IMPLAUSIBLE ? mav_s_imu_c_bad
                                                         : mav_s_imu_c_bus);
        return what == FC_IMU_REPORTED_DEGRADED ? MAV_TEXT_SEV_WARNING : MAV_TEXT_SEV_CRITICAL;
    }
    case FC_EVT_IMU_RECOVERED:
        mav_txt_rom(t, mav_s_imu_recovered);
        return MAV_TEXT_SEV_NOTICE;
    default:
        mav_txt_rom(t, mav_s_event);
        mav_txt_uint(t, e->code, 1);
        return MAV_TEXT_SEV_INFO;
    }
}

static const char *mav_note_rom(uint8_t id)
{
    switch (id) {
    case MAV_T_CAL_ARMED:
        return mav_s_cal_armed;
    case MAV_T_GYRO_REFUSED:
        return mav_s_gyro_refused;
    case MAV_T_LEVEL_REFUSED:
        return mav_s_level_refused;
    case MAV_T_STORAGE_ARMED:
        return mav_s_storage_armed;
    case MAV_T_SAVE_FAILED:
        return mav_s_save_failed;
    case MAV_T_LOADED:
        return mav_s_loaded;
    case MAV_T_RESET:
        return mav_s_reset;
    case MAV_T_MODE_REFUSED:
        return mav_s_mode_refused;
    case MAV_T_MODE_OFFB:
        return mav_s_mode_offb;
    case MAV_T_SAVE_SOON:
        return mav_s_save_soon;
    case MAV_T_SAVE_SAME:
        return mav_s_save_same;
    case MAV_T_MODE_OWNED:
        return mav_s_mode_owned;
    case MAV_T_MODE_NOT_GCS:
        return mav_s_mode_not_gcs;
    case MAV_T_MODE_FAILSAFE:
        return mav_s_mode_failsafe;
    default:
        return mav_s_mode_stab;
    }
}

static const char *mav_offb_text(uint8_t r)
{
    switch (r) {
    case OFFB_ERR_NOT_ARMED:
        return mav_s_of_armed;
    case OFFB_ERR_NOT_OFFBOARD:
        return mav_s_of_mode;
    case OFFB_ERR_NOT_FINITE:
        return mav_s_of_finite;
    case OFFB_ERR_QUATERNION:
        return mav_s_of_quat;
    case OFFB_ERR_NOT_OWNER:
        return mav_s_of_owner;
    default:
        return mav_s_of_mask;
    }
}

uint8_t mav_note_text(const mav_note_t *n, const char *unknown_name, mav_text_t *t)
{
    char name[PARAM_NAME_LEN + 1];
    switch (n->kind) {
    case MAV_NOTE_PARAM_REFUSED:
        param_name(n->id, name);
        mav_txt_ram(t, name, PARAM_NAME_LEN);
        mav_txt_rom(t, mav_s_eq);
        mav_txt_float(t, n->value);
        mav_txt_rom(t, mav_s_refused);
        switch (n->code) {
        case PARAM_ERR_NOT_FINITE:
            mav_txt_rom(t, mav_s_pr_finite);
            break;
        case PARAM_ERR_RANGE:
            mav_txt_rom(t, mav_s_pr_range);
            mav_txt_float(t, param_min(n->id));
            mav_txt_rom(t, mav_s_dotdot);
            mav_txt_float(t, param_max(n->id));
            break;
        case PARAM_ERR_NOT_INT:
            mav_txt_rom(t, mav_s_pr_int);
            break;
        case PARAM_ERR_TYPE:
            mav_txt_rom(t, mav_s_pr_type);
            break;
        case PARAM_ERR_FLIGHT_RANGE:
            mav_txt_rom(t, mav_s_pr_flight);
            mav_txt_float(t, param_flight_min(n->id));
            mav_txt_rom(t, mav_s_dotdot);
            mav_txt_float(t, param_flight_max(n->id));
            break;
        default:
            mav_txt_rom(t, mav_s_pr_armed);
            break;
        }
        return MAV_TEXT_SEV_WARNING;
    case MAV_NOTE_PARAM_UNKNOWN:
        mav_txt_peer(t, unknown_name, PARAM_NAME_LEN);
        mav_txt_rom(t, mav_s_no_param);
        return MAV_TEXT_SEV_WARNING;
    case MAV_NOTE_PARAM_INDEX:
        mav_txt_rom(t, mav_s_param_idx);
        mav_txt_uint(t, (uint32_t)(int32_t)n->value, 1); /* an int16 index: exact in a float */
        mav_txt_rom(t, mav_s_no_param);
        return MAV_TEXT_SEV_WARNING;
    case MAV_NOTE_OFFBOARD:
        mav_txt_rom(t, mav_s_offb_refused);
        mav_txt_rom(t, mav_offb_text(n->code));
        return MAV_TEXT_SEV_WARNING;
    case MAV_NOTE_LOAD_FAILED:
        mav_txt_rom(t, mav_s_load_failed);
        mav_txt_rom(t, mav_load_text(n->code));
        return MAV_TEXT_SEV_WARNING;
    case MAV_NOTE_AUTH:
        mav_txt_rom(t, mav_s_auth);
        mav_txt_uint(t, n->id, 1);
        mav_txt_rom(t, mav_s_auth_gcs);
        mav_txt_float(t, n->value);
        mav_txt_rom(t, mav_s_auth_cmds);
        return MAV_TEXT_SEV_WARNING;
    case MAV_NOTE_SAVED:
        mav_txt_rom(t, mav_s_saved);
        mav_txt_float(t, n->value);
        return MAV_TEXT_SEV_INFO;
    case MAV_NOTE_SIGN_REFUSED:
        mav_txt_rom(t, mav_s_auth_msg);
        mav_txt_uint(t, (uint32_t)n->value, 1);
        mav_txt_rom(t, mav_s_refused);
        mav_txt_rom(t, n->code == 2   ? mav_s_auth_unsigned
                       : n->code == 3 ? mav_s_auth_bad
                       : n->code == 4 ? mav_s_auth_replay
                       : n->code == 5 ? mav_s_auth_busy
                                      : mav_s_auth_nokey);
        if (n->id != 0u) {
            mav_txt_rom(t, mav_s_plus);
            mav_txt_uint(t, n->id, 1);
            mav_txt_rom(t, mav_s_more);
            mav_txt_rom(t, mav_s_close);
        }
        return MAV_TEXT_SEV_WARNING;
    case MAV_NOTE_MORE_REFUSED:
        mav_txt_uint(t, (uint32_t)n->value, 1);
        mav_txt_rom(t, mav_s_more);
        return MAV_TEXT_SEV_WARNING;
    case MAV_NOTE_SIGNING:
        mav_txt_rom(t, n->code == MAV_SIGN_SET       ? mav_s_sign_set
                       : n->code == MAV_SIGN_CLEARED ? mav_s_sign_cleared
                       : n->code == MAV_SIGN_ARMED   ? mav_s_sign_armed
                                                     : mav_s_sign_sticks);
        return n->code == MAV_SIGN_SET ? MAV_TEXT_SEV_NOTICE : MAV_TEXT_SEV_WARNING;
    default:
        mav_txt_rom(t, mav_note_rom(n->code));
        return (n->code == MAV_T_LOADED || n->code == MAV_T_RESET || n->code == MAV_T_MODE_OFFB ||
                n->code == MAV_T_MODE_STAB || n->code == MAV_T_SAVE_SAME)
                   ? MAV_TEXT_SEV_INFO
                   : MAV_TEXT_SEV_WARNING;
    }
}


void mav_text_add_rom(mav_text_t *t, const char *rom)
{
    mav_txt_rom(t, rom);
}

void mav_text_add_float(mav_text_t *t, float v)
{
    mav_txt_float(t, v);
}
