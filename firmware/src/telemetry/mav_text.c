/* mav_text.c - the words of every STATUSTEXT, kept in flash and put together without printf.
 *
 * Pure: events and notes in, a text and its severity out. mav.c sends them. Most texts are a
 * recipe in flash (mav_text_def_t: prefix, a word picked by a code, a number, a suffix); the
 * few that need more are put together by hand below. The switch-per-text version of this file
 * was 1.6 KB larger on the AVR.
 */
#include "telemetry/mav_text.h"

#include <string.h>

#include "fc.h"
#include "fc_imu.h"
#include "hal/hal_rom.h"
#include "mav_text_gen.h"

/* Each text is written readably here; gen_text.py reads these lines and the compiler takes
 * MAV_TEXT_DEF_<name> (build/mavlink/mav_text_gen.h) instead: the encoded text, or, for a text
 * that ends another, a pointer into that one. */
#define MAV_TEXT(name, s) MAV_TEXT_DEF_##name
#define MAV_TEXT_SHARED(name, s) MAV_TEXT_DEF_##name
static const char mav_dict[] HAL_ROM = MAV_TEXT_DICT;
MAV_TEXT(mav_s_boot, "megafc booted");
MAV_TEXT(mav_s_armed, "Armed");
MAV_TEXT(mav_s_disarmed, "Disarmed");
MAV_TEXT(mav_s_arm_refused, "Arm refused: ");
MAV_TEXT_SHARED(mav_text_gyro_calibrating, "gyro calibrating"); /* shared: mav_text.h */
#define mav_s_ar_cal mav_text_gyro_calibrating
MAV_TEXT(mav_s_ar_sensor, "IMU not healthy");
MAV_TEXT_SHARED(mav_text_throttle_not_low, "throttle not low");
#define mav_s_ar_throttle mav_text_throttle_not_low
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
MAV_TEXT(mav_s_bat_bad, "Battery implausible: compensation fading out");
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
/* The four offboard-mode refusals follow mav_s_mode_no (mav_note_text). */
MAV_TEXT(mav_s_mode_refused, "arm first");
MAV_TEXT(mav_s_mode_offb, "Mode: offboard");
MAV_TEXT(mav_s_mode_stab, "Mode: stabilize");
MAV_TEXT(mav_s_save_soon, "Save refused: wait 2 s");
MAV_TEXT(mav_s_save_same, "Params unchanged, not rewritten");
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
MAV_TEXT(mav_s_auth_nokey, "no key set");
MAV_TEXT(mav_s_sign_set, "Signing key set");
MAV_TEXT(mav_s_sign_cleared, "Signing key cleared");
MAV_TEXT(mav_s_sign_sticks, "Signing key cleared (sticks)");
MAV_TEXT(mav_s_sign_armed, "Signing refused: armed");
MAV_TEXT(mav_s_pr_flight, "in flight only ");
MAV_TEXT(mav_s_mode_owned, "another client flies");
MAV_TEXT(mav_s_mode_not_gcs, "not MAV_GCS_SYSID");
MAV_TEXT(mav_s_mode_failsafe, "RC failsafe");
MAV_TEXT(mav_s_mode_no, "Offboard mode refused: ");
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
MAV_TEXT(mav_s_empty, "");
MAV_TEXT(mav_s_nan, "nan");
MAV_TEXT(mav_s_inf, "inf");



/* mav_txt_char and mav_txt_ram out of line: inlined where they are called they cost 80 B. */
static __attribute__((noinline)) void mav_txt_char(mav_text_t *t, char c)
{
    if (t->n < MAV_TEXT_LEN) {
        t->s[t->n++] = c;
    }
}

/* A flash text spelled out (gen_text.py's encoding: a byte from MAV_TEXT_PAIR_FIRST is a
 * character and a space, one from MAV_TEXT_DICT_FIRST a word of MAV_TEXT_DICT, which holds only
 * the first kind). A full text reads on to the end and keeps nothing more. */
static void mav_txt_rom(mav_text_t *t, const char *rom)
{
    if (rom == NULL) {
        return;
    }
    for (;;) {
        uint8_t c = hal_rom_byte(rom++);
        if (c == 0u) {
            return;
        }
        if (c >= MAV_TEXT_PAIR_FIRST) {
            mav_txt_char(t, (char)(c - (MAV_TEXT_PAIR_FIRST - MAV_TEXT_PAIR_LOW)));
            c = ' ';
        } else if (c >= MAV_TEXT_DICT_FIRST) {
            const char *w = mav_dict;
            for (uint8_t k = (uint8_t)(c - MAV_TEXT_DICT_FIRST); k != 0u; k--) {
                while (hal_rom_byte(w++) != 0u) {
                }
            }
            mav_txt_rom(t, w);
            continue;
        }
        mav_txt_char(t, (char)c);
    }
}

/* Bytes from RAM, at most max; with peer set, anything but printable ASCII (escape sequences
 * a peer sent) becomes '?'. */
static __attribute__((noinline)) void mav_txt_ram(mav_text_t *t, const char *s, uint8_t max,
                                                  bool peer)
{
    for (uint8_t i = 0; i < max && s[i] != '\0'; i++) {
        unsigned char c = (unsigned char)s[i];
        mav_txt_char(t, (!peer || (c >= 0x20u && c <= 0x7Eu)) ? (char)c : '?');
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

/* IEEE-754 single bits of 1e9, 1e5 and 1000: a non-negative float orders as its bits do, so
 * the range tests below are integer comparisons, not soft-float calls. */
#define MAV_TXT_BITS_1E9 0x4E6E6B28u
#define MAV_TXT_BITS_1E5 0x47C35000u
#define MAV_TXT_BITS_1E3 0x447A0000u

/* Up to four decimals, trailing zeros dropped: 0.072, 25, -0.3. No printf on the AVR. */
static void mav_txt_float(mav_text_t *t, float v)
{
    uint32_t b;
    memcpy(&b, &v, sizeof(b));
    uint32_t mag = b & 0x7FFFFFFFu;
    if (mag > 0x7F800000u) { /* NaN */
        mav_txt_rom(t, mav_s_nan);
        return;
    }
    if ((b & 0x80000000u) != 0u && mag != 0u) { /* below zero (-0 prints as 0) */
        mav_txt_char(t, '-');
        v = -v;
    }
    if (mag >= MAV_TXT_BITS_1E9) { /* infinite, or 1e9 and beyond */
        mav_txt_rom(t, mav_s_inf);
        return;
    }
    if (mag >= MAV_TXT_BITS_1E5) {
        mav_txt_uint(t, (uint32_t)(v + 0.5f), 1);
        return;
    }
    /* Scaled so the product stays below 2^24, where a float is still exact: 32767 must not come
     * out as 32767.0016. */
    bool small = mag < MAV_TXT_BITS_1E3;
    uint32_t scale = small ? 10000u : 10u;
    uint8_t digits = small ? 4u : 1u;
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

/* ---- word tables (flash), each indexed by a code minus its first value --------------------- */
#define MAV_WORDS(name, ...) static const char *const name[] HAL_ROM = {__VA_ARGS__}
#define MAV_PICK(t) (t), (uint8_t)(sizeof(t) / sizeof((t)[0]))
/* arm_result_t from ARM_REFUSED_CALIBRATING */
MAV_WORDS(mav_w_arm, mav_s_ar_cal, mav_s_ar_sensor, mav_s_ar_throttle, mav_s_ar_rc,
          mav_s_ar_failsafe, mav_s_ar_battery, mav_s_disarm_refused);
/* fs_phase_t from FS_IDLE */
MAV_WORDS(mav_w_fs, mav_s_fs_idle, mav_s_fs_guard, mav_s_fs_landing, mav_s_fs_touchdown,
          mav_s_fs_landed);
/* crash_kind_t from CRASH_ATTITUDE */
MAV_WORDS(mav_w_crash, mav_s_crash_att, mav_s_crash_inv);
/* 1: the ground station asked (the force code would have done it) */
MAV_WORDS(mav_w_disarm, mav_s_empty, mav_s_disarm_force);
/* mpu error from MPU_ERR_ABSENT */
MAV_WORDS(mav_w_imu_fault, mav_s_imu_absent, mav_s_imu_whoami, mav_s_imu_bus, mav_s_imu_mag);
/* param_load_t from PARAM_LOAD_BAD_MAGIC */
MAV_WORDS(mav_w_load, mav_s_ld_magic, mav_s_ld_layout, mav_s_ld_crc, mav_s_ld_value);
/* offb_exit_t from OFFB_EXIT_STICKS */
MAV_WORDS(mav_w_offb_exit, mav_s_oe_sticks, mav_s_oe_aux, mav_s_oe_rc, mav_s_oe_gcs);
/* FC_IMU_REPORTED_* from DEGRADED, then imuh_cause_t from IMUH_CAUSE_BUS */
MAV_WORDS(mav_w_imu_what, mav_s_imu_degraded, mav_s_imu_lost, mav_s_imu_blind, mav_s_imu_cut);
MAV_WORDS(mav_w_imu_cause, mav_s_imu_c_bus, mav_s_imu_c_frozen, mav_s_imu_c_bad);
/* offb_result_t from OFFB_ERR_NOT_ARMED */
MAV_WORDS(mav_w_offb, mav_s_of_armed, mav_s_of_mode, mav_s_of_finite, mav_s_of_quat, mav_s_of_mask,
          mav_s_of_owner);
/* mav_auth_verdict_t from 2 (unsigned) */
MAV_WORDS(mav_w_auth, mav_s_auth_unsigned, mav_s_auth_bad, mav_s_auth_replay, mav_s_auth_busy,
          mav_s_auth_nokey);
/* mav_sign_note_t from MAV_SIGN_SET */
MAV_WORDS(mav_w_sign, mav_s_sign_set, mav_s_sign_cleared, mav_s_sign_sticks, mav_s_sign_armed);
/* mav_text_id_t from MAV_T_CAL_ARMED */
MAV_WORDS(mav_w_note, mav_s_cal_armed, mav_s_gyro_refused, mav_s_level_refused,
          mav_s_storage_armed, mav_s_save_failed, mav_s_loaded, mav_s_reset, mav_s_mode_refused,
          mav_s_mode_offb, mav_s_mode_stab, mav_s_save_soon, mav_s_save_same, mav_s_mode_owned,
          mav_s_mode_not_gcs, mav_s_mode_failsafe);
/* param_result_t from PARAM_ERR_NOT_FINITE (the range ones get their bounds after) */
MAV_WORDS(mav_w_param, mav_s_pr_finite, mav_s_pr_range, mav_s_pr_int, mav_s_pr_armed,
          mav_s_pr_flight, mav_s_pr_type);

const char *mav_text_pick(const char *const *table, uint8_t n, int16_t i)
{
    if (i < 0 || i >= (int16_t)n) {
        i = (int16_t)(n - 1u);
    }
    const char *p;
    hal_rom_read(&p, &table[i], sizeof(p));
    return p;
}

uint8_t mav_text_compose(const mav_text_def_t *def, uint8_t arg, float value, mav_text_t *t)
{
    mav_text_def_t d;
    hal_rom_read(&d, def, sizeof(d));
    mav_txt_rom(t, d.prefix);
    if (d.words != NULL) {
        mav_txt_rom(t, mav_text_pick(d.words, d.n_words, (int16_t)(arg - d.first)));
    }
    if (d.value == MAV_TEXT_VAL_FLOAT) {
        mav_txt_float(t, value);
    } else if (d.value == MAV_TEXT_VAL_UINT) {
        mav_txt_uint(t, (uint32_t)value, 1);
    }
    mav_txt_rom(t, d.suffix);
    return d.sev;
}

/* ---- flight-core events -------------------------------------------------------------------- */
#define MAV_DEF(prefix, words, first, value, suffix, sev) \
    {prefix, words, first, suffix, MAV_TEXT_VAL_##value, MAV_TEXT_SEV_##sev}
#define MAV_NONE NULL, 0
/* by event code; codes 20.. follow 16 (MAV_EVT_HIGH) */
enum { MAV_EVT_HIGH = FC_EVT_CRASH - FC_EVT_PARAM_PARTIAL - 1 };
static const mav_text_def_t mav_event_defs[] HAL_ROM = {
    MAV_DEF(mav_s_event, MAV_NONE, 0, UINT, NULL, INFO), /* 0 and any unknown code */
    MAV_DEF(mav_s_boot, MAV_NONE, 0, NONE, NULL, INFO),
    MAV_DEF(mav_s_armed, MAV_NONE, 0, NONE, NULL, INFO),
    MAV_DEF(mav_s_disarmed, MAV_NONE, 0, NONE, NULL, INFO),
    MAV_DEF(mav_s_arm_refused, MAV_PICK(mav_w_arm), ARM_REFUSED_CALIBRATING, NONE, NULL, WARNING),
    MAV_DEF(mav_s_failsafe, MAV_PICK(mav_w_fs), FS_IDLE, NONE, NULL, CRITICAL),
    MAV_DEF(mav_s_bat_low, MAV_NONE, 0, FLOAT, mav_s_volt, WARNING),
    MAV_DEF(mav_s_gyro_done, MAV_NONE, 0, NONE, NULL, INFO),
    MAV_DEF(mav_s_gyro_restart, MAV_NONE, 0, NONE, NULL, NOTICE),
    MAV_DEF(mav_s_imu_fault, MAV_PICK(mav_w_imu_fault), MPU_ERR_ABSENT, NONE, NULL, ERROR),
    MAV_DEF(mav_s_defaults, MAV_PICK(mav_w_load), PARAM_LOAD_BAD_MAGIC, NONE, NULL, WARNING),
    MAV_DEF(mav_s_level_done, MAV_NONE, 0, NONE, NULL, INFO),
    MAV_DEF(mav_s_offb_end, MAV_PICK(mav_w_offb_exit), OFFB_EXIT_STICKS, NONE, NULL, WARNING),
    MAV_DEF(mav_s_level_failed, MAV_NONE, 0, NONE, NULL, WARNING),
    MAV_DEF(mav_s_imu, MAV_PICK(mav_w_imu_what), FC_IMU_REPORTED_DEGRADED, NONE, NULL, CRITICAL),
    MAV_DEF(mav_s_imu_recovered, MAV_NONE, 0, NONE, NULL, NOTICE),
    MAV_DEF(mav_s_kept, MAV_NONE, 0, UINT, NULL, NOTICE),
    MAV_DEF(mav_s_crash, MAV_PICK(mav_w_crash), CRASH_ATTITUDE, NONE, NULL, EMERGENCY),
    MAV_DEF(mav_s_disarm_refused, MAV_PICK(mav_w_disarm), 0, NONE, NULL, WARNING),
    MAV_DEF(mav_s_bat_crit, MAV_NONE, 0, FLOAT, mav_s_volt, CRITICAL),
    MAV_DEF(mav_s_bat_bad, MAV_NONE, 0, NONE, NULL, WARNING),
    MAV_DEF(mav_s_bat_ok, MAV_NONE, 0, FLOAT, mav_s_volt, INFO),
};
static const mav_text_def_t mav_offb_lost_def HAL_ROM =
    MAV_DEF(mav_s_offb_lost, MAV_NONE, 0, NONE, NULL, WARNING);

uint8_t mav_event_text(const fc_event_t *e, mav_text_t *t)
{
    uint8_t code = e->code, arg = e->arg;
    uint8_t i = (code <= FC_EVT_PARAM_PARTIAL) ? code
                : (code >= FC_EVT_CRASH && code <= FC_EVT_BATTERY_OK)
                    ? (uint8_t)(code - MAV_EVT_HIGH)
                    : 0u;
    float value = (i == 0u) ? (float)code : (float)arg;
    if (code == FC_EVT_LOW_BATTERY || code == FC_EVT_BATTERY_CRIT || code == FC_EVT_BATTERY_OK) {
        value = (float)(int32_t)(fc_state()->bat.volts * 100.0f) * 0.01f; /* V, two decimals */
    }
    const mav_text_def_t *def = &mav_event_defs[i];
    if (code == FC_EVT_OFFBOARD_LOST && arg == OFFB_EXIT_TIMEOUT) {
        def = &mav_offb_lost_def;
    }
    uint8_t phase = arg & 0x0Fu;
    if (code == FC_EVT_FAILSAFE || code == FC_EVT_IMU_HEALTH) {
        arg = (code == FC_EVT_FAILSAFE) ? phase : (uint8_t)(arg >> 4);
    }
    uint8_t sev = mav_text_compose(def, arg, value, t);
    switch (code) {
    case FC_EVT_FAILSAFE:
        if (phase == FS_LANDING) {
            mav_txt_rom(t, (e->arg >> 4) == FS_CAUSE_BATTERY ? mav_s_fs_bat : mav_s_fs_rx);
        }
        return phase == FS_IDLE ? MAV_TEXT_SEV_NOTICE : sev;
    case FC_EVT_IMU_FAULT:
        return arg == MPU_ERR_MAG ? MAV_TEXT_SEV_WARNING : sev;
    case FC_EVT_IMU_HEALTH:
        mav_txt_rom(t, mav_text_pick(MAV_PICK(mav_w_imu_cause), (int16_t)(phase - IMUH_CAUSE_BUS)));
        return arg == FC_IMU_REPORTED_DEGRADED ? MAV_TEXT_SEV_WARNING : sev;
    default:
        return sev;
    }
}

/* ---- telemetry notes ----------------------------------------------------------------------- */
/* by mav_note_kind_t (PARAM_REFUSED and AUTH are put together in mav_note_text) */
static const mav_text_def_t mav_note_defs[] HAL_ROM = {
    [MAV_NOTE_TEXT] = MAV_DEF(NULL, MAV_PICK(mav_w_note), MAV_T_CAL_ARMED, NONE, NULL, WARNING),
    [MAV_NOTE_PARAM_REFUSED] = MAV_DEF(mav_s_eq, MAV_NONE, 0, FLOAT, mav_s_refused, WARNING),
    [MAV_NOTE_PARAM_UNKNOWN] = MAV_DEF(mav_s_no_param, MAV_NONE, 0, NONE, NULL, WARNING),
    [MAV_NOTE_PARAM_INDEX] = MAV_DEF(mav_s_param_idx, MAV_NONE, 0, UINT, mav_s_no_param, WARNING),
    [MAV_NOTE_OFFBOARD] = MAV_DEF(mav_s_offb_refused, MAV_PICK(mav_w_offb), OFFB_ERR_NOT_ARMED, NONE,
                                  NULL, WARNING),
    [MAV_NOTE_LOAD_FAILED] = MAV_DEF(mav_s_load_failed, MAV_PICK(mav_w_load), PARAM_LOAD_BAD_MAGIC,
                                     NONE, NULL, WARNING),
    [MAV_NOTE_SAVED] = MAV_DEF(mav_s_saved, MAV_NONE, 0, FLOAT, NULL, INFO),
    [MAV_NOTE_AUTH] = MAV_DEF(mav_s_auth_gcs, MAV_NONE, 0, FLOAT, mav_s_auth_cmds, WARNING),
    [MAV_NOTE_SIGN_REFUSED] = MAV_DEF(mav_s_auth_msg, MAV_NONE, 0, UINT, mav_s_refused, WARNING),
    [MAV_NOTE_MORE_REFUSED] = MAV_DEF(NULL, MAV_NONE, 0, UINT, mav_s_more, WARNING),
    [MAV_NOTE_SIGNING] = MAV_DEF(NULL, MAV_PICK(mav_w_sign), MAV_SIGN_SET, NONE, NULL, WARNING),
};
/* MAV_NOTE_TEXT texts that start with mav_s_mode_no */
#define MAV_NOTE_MODE_NO ((1u << MAV_T_MODE_REFUSED) | (1u << MAV_T_MODE_OWNED) | \
                          (1u << MAV_T_MODE_NOT_GCS) | (1u << MAV_T_MODE_FAILSAFE))
/* MAV_NOTE_TEXT texts said at INFO (the rest are refusals: WARNING) */
#define MAV_NOTE_INFO ((1u << MAV_T_LOADED) | (1u << MAV_T_RESET) | (1u << MAV_T_MODE_OFFB) | \
                       (1u << MAV_T_MODE_STAB) | (1u << MAV_T_SAVE_SAME))

uint8_t mav_note_text(const mav_note_t *n, const char *unknown_name, mav_text_t *t)
{
    char name[PARAM_NAME_LEN + 1];
    uint8_t kind = n->kind;
    if (kind > MAV_NOTE_SIGNING) {
        kind = MAV_NOTE_TEXT;
    }
    /* what comes before the recipe */
    if (kind == MAV_NOTE_PARAM_REFUSED) {
        param_name(n->id, name);
        mav_txt_ram(t, name, PARAM_NAME_LEN, false);
    } else if (kind == MAV_NOTE_PARAM_UNKNOWN) {
        mav_txt_ram(t, unknown_name, PARAM_NAME_LEN, true);
    } else if (kind == MAV_NOTE_AUTH) {
        mav_txt_rom(t, mav_s_auth);
        mav_txt_uint(t, n->id, 1);
    } else if (kind == MAV_NOTE_TEXT && n->code < 16u && (MAV_NOTE_MODE_NO & (1u << n->code))) {
        mav_txt_rom(t, mav_s_mode_no);
    }
    uint8_t sev = mav_text_compose(&mav_note_defs[kind], n->code, n->value, t);
    switch (kind) {
    case MAV_NOTE_PARAM_REFUSED: {
        uint8_t r = n->code;
        mav_txt_rom(t, mav_text_pick(MAV_PICK(mav_w_param), (int16_t)(r - PARAM_ERR_NOT_FINITE)));
        if (r == PARAM_ERR_RANGE || r == PARAM_ERR_FLIGHT_RANGE) {
            bool flight = r == PARAM_ERR_FLIGHT_RANGE;
            mav_txt_float(t, flight ? param_flight_min(n->id) : param_min(n->id));
            mav_txt_rom(t, mav_s_dotdot);
            mav_txt_float(t, flight ? param_flight_max(n->id) : param_max(n->id));
        }
        break;
    }
    case MAV_NOTE_SIGN_REFUSED:
        mav_txt_rom(t, mav_text_pick(MAV_PICK(mav_w_auth), (int16_t)(n->code - 2)));
        if (n->id != 0u) {
            mav_txt_rom(t, mav_s_plus);
            mav_txt_uint(t, n->id, 1);
            mav_txt_rom(t, mav_s_more);
            mav_txt_rom(t, mav_s_close);
        }
        break;
    case MAV_NOTE_SIGNING:
        return n->code == MAV_SIGN_SET ? MAV_TEXT_SEV_NOTICE : sev;
    case MAV_NOTE_TEXT:
        return (n->code < 16u && (MAV_NOTE_INFO & (1u << n->code)) != 0u) ? MAV_TEXT_SEV_INFO
                                                                          : sev;
    default:
        break;
    }
    return sev;
}

void mav_text_add_rom(mav_text_t *t, const char *rom)
{
    mav_txt_rom(t, rom);
}

void mav_text_add_float(mav_text_t *t, float v)
{
    mav_txt_float(t, v);
}
