/* mav_setup.c - setup commands: accelerometer calibration, ESC calibration, motor test, reboot.
 *
 * Kept apart from mav.c (framing, parameters, streams): mav.c hands over the commands, the
 * ground station's HEARTBEATs and COMMAND_ACKs, and sends what this module queues (texts and the
 * accelerometer position requests). The generated MAVLink headers are not included here: the
 * few numbers needed are MAVLink's own, and mav.c checks them against the headers.
 */
#include "telemetry/mav_setup.h"

#include <math.h>
#include <string.h>

#include "config/param.h"
#include "fc.h"
#include "hal/hal.h"
#include "hal/hal_rom.h"
#include "mav_text_gen.h"

/* MAVLink numbers (common.xml / ardupilotmega.xml); mav.c asserts they match. */
enum {
    SETUP_RESULT_ACCEPTED = 0,
    SETUP_RESULT_TEMPORARILY_REJECTED = 1,
    SETUP_RESULT_DENIED = 2,
    SETUP_RESULT_UNSUPPORTED = 3,
    SETUP_CMD_DO_MOTOR_TEST = 209,
    SETUP_CMD_PREFLIGHT_CALIBRATION = 241,
    SETUP_CMD_REBOOT = 246
};
#define SETUP_POS_SUCCESS 16777215.0f
#define SETUP_POS_FAILED 16777216.0f

/* Text codes of the queue. */
enum {
    ST_PLACE = 0,        /* arg: position */
    ST_ACAL_OK = 1,      /* value: worst |a| error, g */
    ST_ACAL_FAILED = 2,  /* arg: acal_fail_t */
    ST_ACAL_REFUSED = 3, /* arg: refusal */
    ST_MOT_REFUSED = 4,  /* arg: mtest_result_t */
    ST_ESC_REFUSED = 5,  /* arg: mtest_result_t */
    ST_MOT_START = 6,    /* arg: motor (1-based), value: pulse */
    ST_MOT_END = 7,      /* arg: mtest_end_t */
    ST_ESC_ASK = 8,
    ST_ESC_HIGH = 9,     /* value: pulse */
    ST_ESC_LOW = 10,
    ST_ESC_END = 11,     /* arg: mtest_end_t */
    ST_REBOOT = 12,
    ST_REBOOT_REFUSED = 13,
    ST_POS_WRONG = 14    /* value: position given */
};

/* Refusals of the accelerometer calibration (ST_ACAL_REFUSED). */
enum { SR_ARMED = 0, SR_NO_IMU = 1, SR_GYRO = 2, SR_BUSY = 3 };

static mav_setup_t setup;

/* readable texts, encoded by gen_text.py (as mav_text.c's MAV_TEXT) */
#define SETUP_TEXT(name, s) MAV_TEXT_DEF_##name
SETUP_TEXT(st_place, "Place vehicle ");
SETUP_TEXT(st_press, " and press any key.");
SETUP_TEXT(st_p_level, "level");
SETUP_TEXT(st_p_left, "on its LEFT side");
SETUP_TEXT(st_p_right, "on its RIGHT side");
SETUP_TEXT(st_p_down, "nose DOWN");
SETUP_TEXT(st_p_up, "nose UP");
SETUP_TEXT(st_p_back, "on its BACK");
SETUP_TEXT(st_acal_ok, "Accel calibrated, saved; error g ");
SETUP_TEXT(st_acal_failed, "Accel cal FAILED: ");
SETUP_TEXT(st_af_timeout, "timeout");
SETUP_TEXT(st_af_position, "wrong position");
SETUP_TEXT(st_af_fit, "out of bounds");
SETUP_TEXT(st_af_cancel, "cancelled");
SETUP_TEXT(st_acal_refused, "Accel cal refused: ");
SETUP_TEXT(st_armed, "armed");
SETUP_TEXT(st_no_imu, "no IMU");
#define st_gyro_cal mav_text_gyro_calibrating
SETUP_TEXT(st_busy, "busy");
SETUP_TEXT(st_mot_refused, "Motor test refused: ");
SETUP_TEXT(st_esc_refused, "ESC cal refused: ");
SETUP_TEXT(st_mr_motor, "bad motor number");
SETUP_TEXT(st_mr_type, "throttle type");
SETUP_TEXT(st_mr_thr, "throttle above MOT_TEST_MAX");
SETUP_TEXT(st_mr_time, "bad timeout");
SETUP_TEXT(st_mr_link, "no GCS heartbeat");
#define st_mr_rc mav_text_throttle_not_low
SETUP_TEXT(st_mr_confirm, "no matching request");
SETUP_TEXT(st_mot_start, "Motor test: motor ");
SETUP_TEXT(st_at, " at ");
SETUP_TEXT(st_us, " us");
SETUP_TEXT(st_battery, " us, connect battery");
SETUP_TEXT(st_mot_end, "Motor test ended: ");
SETUP_TEXT(st_esc_end, "ESC cal ended: ");
SETUP_TEXT(st_e_done, "done, 1000 us");
SETUP_TEXT(st_e_link, "link lost, 1000 us");
SETUP_TEXT(st_e_arming, "arming attempt, 1000 us");
SETUP_TEXT(st_e_rc, "throttle raised, 1000 us");
SETUP_TEXT(st_e_abort, "stopped, 1000 us");
SETUP_TEXT(st_e_confirm, "not confirmed");
SETUP_TEXT(st_esc_ask, "ESC cal: props off? Confirm within 15 s");
SETUP_TEXT(st_esc_high, "ESC cal: high ");
SETUP_TEXT(st_esc_low, "ESC cal: low pulse");
SETUP_TEXT(st_reboot, "Rebooting");
SETUP_TEXT(st_reboot_refused, "Reboot refused: armed");
SETUP_TEXT(st_pos_wrong, "Accel cal: not waiting for position ");

static void setup_text(uint8_t code, uint8_t arg, float value)
{
    if (setup.text_count >= MAV_SETUP_TEXTS) {
        return; /* a full queue drops the newest: the ACK still carries the result */
    }
    mav_setup_text_t *s = &setup.texts[(setup.text_head + setup.text_count) % MAV_SETUP_TEXTS];
    s->code = code;
    s->arg = arg;
    s->value = value;
    setup.text_count++;
}

/* The texts without a number (most): the zero once here, not at every call. */
static __attribute__((noinline)) void setup_say(uint8_t code, uint8_t arg)
{
    setup_text(code, arg, 0.0f);
}

void mav_setup_init(void)
{
    memset(&setup, 0, sizeof(setup));
    mtest_init(&setup.mtest);
}

const mav_setup_t *mav_setup_state(void)
{
    return &setup;
}

bool mav_setup_calibrating(void)
{
    return acal_active(&setup.acal);
}

/* Out of line: 8 B smaller. */
static __attribute__((noinline)) bool setup_link_ok(uint32_t now_us)
{
    return setup.gcs_seen && (uint32_t)(now_us - setup.gcs_heartbeat_us) < MAV_SETUP_LINK_US;
}

static mtest_guard_t setup_guard(uint32_t now_us)
{
    const fc_t *f = fc_state();
    mtest_guard_t g;
    /* an arming gesture being held counts as an arming attempt already */
    g.disarmed = f->arm.state == ARM_DISARMED && !f->arm.gesture_held;
    uint32_t rx_timeout = (uint32_t)(param_values[P_FS_RX_TIMEOUT] * 1e6f);
    bool rc = rc_fresh(&f->rc, RC_CH_THROTTLE, now_us, rx_timeout);
    g.throttle_low = !rc || fc_rc_us(RC_CH_THROTTLE) < ARM_STICK_LOW;
    g.link_ok = setup_link_ok(now_us);
    return g;
}

static void setup_ask_position(uint8_t pos)
{
    setup_say(ST_PLACE, pos);
    setup.pos_value = (float)(pos + 1u);
    setup.pos_due = true;
    setup.pos_repeat = true;
}

static void setup_acal_finished(void)
{
    acal_t *a = &setup.acal;
    setup.pos_repeat = false;
    setup.pos_due = true;
    if (a->phase == ACAL_SUCCESS) {
        for (uint8_t i = 0; i < 3; i++) {
            (void)param_set((uint16_t)(P_ACC_OFS_X + i), a->ofs[i]);
            (void)param_set((uint16_t)(P_ACC_SCL_X + i), a->scl[i]);
        }
        (void)param_set(P_ACC_TRIM_X, a->trim[0]);
        (void)param_set(P_ACC_TRIM_Y, a->trim[1]);
        /* Disarmed: the EEPROM write may skip frames, the ESCs stay at 1000. Saves are rate
         * limited (EEPROM endurance): one refused as too soon is retried each tick. */
        setup.save_pending = true;
        setup.pos_value = SETUP_POS_SUCCESS;
        setup_text(ST_ACAL_OK, 0, a->worst_g);
    } else {
        setup.pos_value = SETUP_POS_FAILED;
        setup_say(ST_ACAL_FAILED, a->fail);
    }
}

static __attribute__((noinline)) void setup_tick(uint32_t now_us)
{
    const fc_t *f = fc_state();
    if (setup.save_pending && param_save(now_us) != PARAM_SAVE_TOO_SOON) {
        setup.save_pending = false;
    }
    if (acal_active(&setup.acal)) {
        if (f->arm.state != ARM_DISARMED) {
            acal_cancel(&setup.acal);
            setup_acal_finished();
        } else {
            if (acal_update(&setup.acal, f->mpu.accel, f->mpu.gyro, now_us)) {
                if (acal_active(&setup.acal)) {
                    setup_ask_position(setup.acal.pos);
                } else {
                    setup_acal_finished();
                }
            }
        }
    }
    if (mtest_active(&setup.mtest)) {
        bool esc = setup.mtest.phase != MTEST_RUN;
        mtest_guard_t g = setup_guard(now_us);
        mtest_phase_t before = setup.mtest.phase;
        mtest_end_t end = mtest_update(&setup.mtest, &g, now_us);
        if (end != MTEST_END_NONE) {
            setup_say(esc ? ST_ESC_END : ST_MOT_END, (uint8_t)end);
        } else if (before == MTEST_ESC_HIGH && setup.mtest.phase == MTEST_ESC_LOW) {
            setup_say(ST_ESC_LOW, 0);
        }
    }
    if (setup.reboot_due && (int32_t)(now_us - setup.reboot_at_us) >= 0) {
        setup.reboot_due = false;
        if (f->arm.state == ARM_DISARMED) {
            setup.reboots++;
            hal_reboot(); /* the board does not come back from here; the SIL re-initialises */
        }
    }
}

/* Every tick: nothing to do unless a save waits, a procedure runs or a reboot is due, tested on
 * the state bytes before any register is saved (what acal_active and mtest_active test). */
void mav_setup_tick(uint32_t now_us)
{
    if (!setup.save_pending && setup.acal.phase != ACAL_WAITING &&
        setup.acal.phase != ACAL_SAMPLING && setup.mtest.phase == MTEST_IDLE &&
        !setup.reboot_due) {
        return;
    }
    setup_tick(now_us);
}

static uint8_t setup_mtest_result(mtest_result_t r)
{
    /* if-chain, not a switch: gcc turns that switch into a lookup table in SRAM (.data) */
    if (r == MTEST_OK) {
        return SETUP_RESULT_ACCEPTED;
    }
    if (r == MTEST_ERR_TYPE) {
        return SETUP_RESULT_UNSUPPORTED;
    }
    return (r == MTEST_ERR_LINK || r == MTEST_ERR_RC || r == MTEST_ERR_BUSY)
               ? SETUP_RESULT_TEMPORARILY_REJECTED
               : SETUP_RESULT_DENIED;
}

/* A MAVLink float parameter rounded to a whole number; MTEST_BAD for NaN, infinity or beyond
 * +-30000 (so a pulse from it fails its range check). */
static int16_t setup_round(float v)
{
    return (v >= -30000.0f && v <= 30000.0f) ? (int16_t)(v + ((v < 0.0f) ? -0.5f : 0.5f))
                                             : (int16_t)MTEST_BAD;
}

/* Every float below 2^24 is exact, so a whole one within +-0xFFFFFF (the 24-bit message ids)
 * survives the cast; checked before it (a cast of NaN or 1e10 is undefined in C). |v| < 2^24
 * is the biased exponent below 127 + 24 (NaN and infinity have 255), read from the top two
 * bytes as mav.c's mav_i16 does: no soft-float comparison. */
void mav_setup_cmd_whole(mav_cmd_t *c)
{
    for (uint8_t i = 0; i < 7u; i++) {
        float v = c->p[i];
        uint32_t bits;
        memcpy(&bits, &v, sizeof(bits));
        uint8_t e = (uint8_t)(((uint8_t)(bits >> 24) << 1) | ((uint8_t)(bits >> 16) >> 7));
        int32_t k = MAV_SETUP_NOT_WHOLE;
        if (e < 127u + 24u && (float)(int32_t)v == v) {
            k = (int32_t)v;
        }
        c->w[i] = k;
    }
}

/* A parameter that must be whole (motor number, count, type) as mtest takes it: MTEST_BAD for
 * anything else or beyond +-30000 (as setup_round). */
/* Out of line: 24 B smaller than inlined at its three callers. */
static __attribute__((noinline)) int16_t setup_i16(int32_t w)
{
    return (w >= -30000 && w <= 30000) ? (int16_t)w : (int16_t)MTEST_BAD;
}

static uint8_t setup_motor_test(const mav_cmd_t *c, uint32_t now_us)
{
    const float *p = c->p;
    if (acal_active(&setup.acal)) {
        setup_say(ST_MOT_REFUSED, MTEST_ERR_BUSY);
        return SETUP_RESULT_TEMPORARILY_REJECTED;
    }
    mtest_guard_t g = setup_guard(now_us);
    int16_t type = setup_i16(c->w[1]);
    /* percent of the 1000..2000 us range, or a pulse width */
    int16_t pulse = setup_round((type == 0) ? 1000.0f + p[2] * 10.0f : p[2]);
    uint32_t time_us = (p[3] > 0.0f && p[3] <= (float)MTEST_MAX_TIME_S)
                           ? (uint32_t)(p[3] * 1e6f) : 0u;
    int16_t top = (int16_t)(MTEST_OFF_US + 10 * (int16_t)param_values[P_MOT_TEST_MAX]);
    mtest_result_t r = mtest_start(&setup.mtest, &g, setup_i16(c->w[0]), type, pulse, time_us,
                                   setup_i16(c->w[4]), top, now_us);
    if (r != MTEST_OK) {
        setup_say(ST_MOT_REFUSED, (uint8_t)r);
    } else {
        setup_text(ST_MOT_START, (uint8_t)(setup.mtest.motor + 1u), (float)setup.mtest.pulse_us);
    }
    return setup_mtest_result(r);
}

/* PREFLIGHT_CALIBRATION param7 = 1: request (param6 = 0) or confirmation (param6 = number). */
static uint8_t setup_esc_cal(const mav_cmd_t *c, uint32_t now_us, int32_t *param2)
{
    if (acal_active(&setup.acal)) {
        setup_say(ST_ESC_REFUSED, MTEST_ERR_BUSY);
        return SETUP_RESULT_TEMPORARILY_REJECTED;
    }
    mtest_guard_t g = setup_guard(now_us);
    mtest_result_t r;
    if (c->w[5] == 0) {
        uint16_t nonce = 0;
        r = mtest_esc_request(&setup.mtest, &g, now_us, &nonce);
        if (r == MTEST_OK) {
            *param2 = (int32_t)nonce;
            setup_say(ST_ESC_ASK, 0);
        }
    } else {
        mtest_phase_t before = setup.mtest.phase;
        uint16_t high = (uint16_t)param_values[P_ESC_LIMIT];
        /* the number is below 65536; -1 aborts; anything else is a wrong number */
        int32_t nonce = (c->w[5] >= -1 && c->w[5] <= 65535) ? c->w[5] : -2;
        r = mtest_esc_confirm(&setup.mtest, &g, nonce, high, now_us);
        if (r == MTEST_OK) {
            if (before == MTEST_ESC_PENDING) {
                setup_text(ST_ESC_HIGH, 0, (float)high);
            } else {
                setup_say(ST_ESC_LOW, 0);
            }
        } else if (before != MTEST_IDLE && !mtest_active(&setup.mtest)) {
            setup_say(ST_ESC_END, MTEST_END_ABORT);
            return (c->w[5] == -1) ? SETUP_RESULT_ACCEPTED : SETUP_RESULT_DENIED; /* abort */
        }
    }
    if (r != MTEST_OK) {
        setup_say(ST_ESC_REFUSED, (uint8_t)r);
    }
    return setup_mtest_result(r);
}

static uint8_t setup_accel_cal(uint32_t now_us)
{
    const fc_t *f = fc_state();
    uint8_t why = 0xFF, result = SETUP_RESULT_DENIED;
    if (f->arm.state != ARM_DISARMED) {
        why = SR_ARMED;
    } else if (f->mpu.kind == MPU_KIND_NONE || !f->mpu.healthy) {
        why = SR_NO_IMU;
    } else if (f->calibrating) {
        why = SR_GYRO;
        result = SETUP_RESULT_TEMPORARILY_REJECTED;
    } else if (mtest_active(&setup.mtest)) {
        why = SR_BUSY;
        result = SETUP_RESULT_TEMPORARILY_REJECTED;
    }
    if (why != 0xFF) {
        setup_say(ST_ACAL_REFUSED, why);
        return result;
    }
    acal_start(&setup.acal, now_us); /* a new start replaces a running calibration */
    setup_ask_position(setup.acal.pos);
    return SETUP_RESULT_ACCEPTED;
}

static bool setup_zero(const int32_t *w, uint8_t n)
{
    for (uint8_t i = 0; i < n; i++) {
        if (w[i] != 0) {
            return false;
        }
    }
    return true;
}

static uint8_t setup_reboot(const int32_t w[7], uint32_t now_us)
{
    if (w[0] == 0) {
        return SETUP_RESULT_ACCEPTED; /* "do nothing" for the autopilot */
    }
    if (w[0] != 1) {
        return SETUP_RESULT_UNSUPPORTED; /* shutdown, bootloader: not on this board */
    }
    if (fc_state()->arm.state != ARM_DISARMED) {
        setup_say(ST_REBOOT_REFUSED, 0);
        return SETUP_RESULT_DENIED;
    }
    mtest_stop(&setup.mtest, MTEST_END_ABORT);
    acal_cancel(&setup.acal);
    setup.reboot_due = true;
    setup.reboot_at_us = now_us + MAV_SETUP_REBOOT_DELAY_US;
    setup_say(ST_REBOOT, 0);
    return SETUP_RESULT_ACCEPTED;
}

bool mav_setup_command(const mav_cmd_t *c, uint32_t now_us, uint8_t *result, int32_t *param2)
{
    const int32_t *w = c->w;
    switch (c->command) {
    case SETUP_CMD_DO_MOTOR_TEST:
        *result = setup_motor_test(c, now_us);
        return true;
    case SETUP_CMD_REBOOT:
        *result = setup_reboot(w, now_us);
        return true;
    case MAV_SETUP_CMD_ACCELCAL_POS: {
        float pos = c->p[0];
        bool ok = isfinite(pos) && pos >= 1.0f && pos <= (float)ACAL_POSITIONS &&
                  acal_in_place(&setup.acal, (uint8_t)(pos - 1.0f), now_us);
        if (ok) {
            setup.pos_repeat = false;
        } else {
            setup_text(ST_POS_WRONG, 0, pos);
        }
        *result = ok ? SETUP_RESULT_ACCEPTED : SETUP_RESULT_DENIED;
        return true;
    }
    case SETUP_CMD_PREFLIGHT_CALIBRATION:
        /* accelerometer six-position: param5 = 1, nothing else */
        if (w[4] == 1 && setup_zero(w, 4) && setup_zero(&w[5], 2)) {
            *result = setup_accel_cal(now_us);
            return true;
        }
        /* ESC calibration: param7 = 1, param6 the confirmation number, nothing else */
        if (w[6] == 1 && setup_zero(w, 5)) {
            *result = setup_esc_cal(c, now_us, param2);
            return true;
        }
        return false;
    default:
        return false;
    }
}

void mav_setup_heartbeat(uint32_t now_us)
{
    setup.gcs_seen = true;
    setup.gcs_heartbeat_us = now_us;
}

void mav_setup_gcs_ack(uint16_t command, uint8_t result, uint32_t now_us)
{
    (void)command; /* MAVProxy puts its own step counter here */
    /* ArduPilot's convention: result 1 (TEMPORARILY_REJECTED) means "vehicle in place". */
    if (result == SETUP_RESULT_TEMPORARILY_REJECTED &&
        acal_in_place(&setup.acal, setup.acal.pos, now_us)) {
        setup.pos_repeat = false;
    }
}

void mav_setup_arming_attempt(void)
{
    if (mtest_active(&setup.mtest)) {
        bool esc = setup.mtest.phase != MTEST_RUN;
        mtest_stop(&setup.mtest, MTEST_END_ARMING);
        setup_say(esc ? ST_ESC_END : ST_MOT_END, MTEST_END_ARMING);
    }
}

bool mav_setup_motor_output(uint16_t esc[4], uint32_t now_us)
{
    if (fc_state()->arm.state != ARM_DISARMED) {
        return false;
    }
    return mtest_output(&setup.mtest, now_us, esc);
}

static __attribute__((noinline)) bool setup_pos_due(uint32_t now_us, float *pos)
{
    if (!setup.pos_due && !(setup.pos_repeat && acal_active(&setup.acal) &&
                            setup.acal.phase == ACAL_WAITING &&
                            (int32_t)(now_us - setup.pos_next_us) >= 0)) {
        return false;
    }
    *pos = setup.pos_value;
    return true;
}

/* Asked every tick: the common answer before any register is saved (~30 cycles a tick). */
bool mav_setup_pos_due(uint32_t now_us, float *pos)
{
    return (setup.pos_due || setup.pos_repeat) && setup_pos_due(now_us, pos);
}

void mav_setup_pos_sent(uint32_t now_us)
{
    setup.pos_due = false;
    setup.pos_next_us = now_us + MAV_SETUP_POS_REPEAT_US;
}

bool mav_setup_text_pending(void)
{
    return setup.text_count > 0;
}

/* Text choices as tables in flash (a switch would become a pointer table in SRAM). */
static const char *const setup_pos_texts[ACAL_POSITIONS] HAL_ROM = {
    st_p_level, st_p_left, st_p_right, st_p_down, st_p_up, st_p_back};
/* by mtest_result_t, from MTEST_ERR_ARMED */
static const char *const setup_mtest_texts[] HAL_ROM = {
    st_armed, st_mr_motor, st_mr_type, st_mr_thr, st_mr_time, st_mr_link, st_mr_rc,
    st_busy, st_mr_confirm};
/* by mtest_end_t, from MTEST_END_DONE */
static const char *const setup_end_texts[] HAL_ROM = {
    st_e_done, st_e_link, st_e_arming, st_e_rc, st_e_abort, st_e_confirm};
/* by acal_fail_t, from ACAL_FAIL_TIMEOUT */
static const char *const setup_fail_texts[] HAL_ROM = {
    st_af_timeout, st_af_position, st_af_fit, st_af_cancel};
/* by SR_* */
static const char *const setup_refusal_texts[] HAL_ROM = {st_armed, st_no_imu, st_gyro_cal,
                                                          st_busy};

/* How each queued text is put together (telemetry/mav_text.h recipes). */
#define SETUP_WORDS(t) (t), (uint8_t)(sizeof(t) / sizeof((t)[0]))
#define SETUP_DEF(prefix, words, first, value, suffix, sev) \
    {prefix, words, first, suffix, MAV_TEXT_VAL_##value, MAV_TEXT_SEV_##sev}
#define SETUP_NONE NULL, 0
static const mav_text_def_t setup_text_defs[] HAL_ROM = {
    [ST_PLACE] = SETUP_DEF(st_place, SETUP_WORDS(setup_pos_texts), 0, NONE, st_press, INFO),
    [ST_ACAL_OK] = SETUP_DEF(st_acal_ok, SETUP_NONE, 0, FLOAT, NULL, INFO),
    [ST_ACAL_FAILED] = SETUP_DEF(st_acal_failed, SETUP_WORDS(setup_fail_texts), ACAL_FAIL_TIMEOUT,
                                 NONE, NULL, WARNING),
    [ST_ACAL_REFUSED] = SETUP_DEF(st_acal_refused, SETUP_WORDS(setup_refusal_texts), 0, NONE, NULL,
                                  WARNING),
    [ST_MOT_REFUSED] = SETUP_DEF(st_mot_refused, SETUP_WORDS(setup_mtest_texts), MTEST_ERR_ARMED,
                                 NONE, NULL, WARNING),
    [ST_ESC_REFUSED] = SETUP_DEF(st_esc_refused, SETUP_WORDS(setup_mtest_texts), MTEST_ERR_ARMED,
                                 NONE, NULL, WARNING),
    [ST_MOT_START] = SETUP_DEF(st_at, SETUP_NONE, 0, FLOAT, st_us, NOTICE), /* after the motor */
    [ST_MOT_END] = SETUP_DEF(st_mot_end, SETUP_WORDS(setup_end_texts), MTEST_END_DONE, NONE, NULL,
                             WARNING),
    [ST_ESC_ASK] = SETUP_DEF(st_esc_ask, SETUP_NONE, 0, NONE, NULL, WARNING),
    [ST_ESC_HIGH] = SETUP_DEF(st_esc_high, SETUP_NONE, 0, FLOAT, st_battery, WARNING),
    [ST_ESC_LOW] = SETUP_DEF(st_esc_low, SETUP_NONE, 0, NONE, NULL, NOTICE),
    [ST_ESC_END] = SETUP_DEF(st_esc_end, SETUP_WORDS(setup_end_texts), MTEST_END_DONE, NONE, NULL,
                             WARNING),
    [ST_REBOOT] = SETUP_DEF(st_reboot, SETUP_NONE, 0, NONE, NULL, NOTICE),
    [ST_REBOOT_REFUSED] = SETUP_DEF(st_reboot_refused, SETUP_NONE, 0, NONE, NULL, WARNING),
    [ST_POS_WRONG] = SETUP_DEF(st_pos_wrong, SETUP_NONE, 0, FLOAT, NULL, WARNING),
};

uint8_t mav_setup_text_pop(mav_text_t *t)
{
    mav_setup_text_t s = setup.texts[setup.text_head];
    setup.text_head = (uint8_t)((setup.text_head + 1u) % MAV_SETUP_TEXTS);
    setup.text_count--;
    if (s.code == ST_MOT_START) {
        mav_text_add_rom(t, st_mot_start); /* the motor, then the pulse */
        mav_text_add_float(t, (float)s.arg);
    }
    uint8_t sev = mav_text_compose(&setup_text_defs[s.code], s.arg, s.value, t);
    bool done = (s.code == ST_MOT_END || s.code == ST_ESC_END) && s.arg == MTEST_END_DONE;
    return done ? (uint8_t)MAV_TEXT_SEV_INFO : sev;
}
