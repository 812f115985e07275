/* fc.c - the flight core, a tick in two parts (fc.h): sensors, estimate, arming, control, ESCs. */
/* AVR: without global common-subexpression elimination this file is ~250 B smaller (measured;
 * the hover's mean pays ~70 cycles, in fc_output and fc_tick_start: flash is the scarcer), and
 * without the loop-count canonicalisation 34 B more (no cycles). */
#if defined(__AVR__)
#pragma GCC optimize("no-gcse")
#pragma GCC optimize("no-tree-loop-ivcanon")
#endif
#include "fc.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "fc_imu.h"
#include "fc_cache.h"
#include "fc_safety.h"
#include "flight/accel_cal.h"
#include "flight/fxq.h"
#include "flight/mixer.h"
#include "flight/units.h"
#include "hal/hal.h"
#include "hal/hal_rom.h"
#include "loop_stage.h"
#include "rx/rc_map.h"
#include "sensors/imu_scale.h"
#include "status/status.h"

/* The one flight-core state; global so the HIL harness can find it by symbol. */
fc_t fc;
uint16_t fc_param_gen; /* fc_cache.h */
uint8_t fc_param_built;
static const fc_setup_hooks_t *fc_hooks; /* wiring, not state: fc_init() keeps it */

#define FC_ESC_OFF_US 1000.0f      /* disarmed, start-up, calibration */
/* The magnetometer samples at 100 Hz; the accelerometer correction is a 10 s loop, so 50 Hz
 * is plenty and saves two atan2f and a sqrtf (~6,000 AVR cycles) on four ticks of five; the
 * battery filter is 1 Hz. */
enum {
    FC_MAG_EVERY = 3,
    FC_ACC_EVERY = 5,
    FC_BAT_EVERY = 5,
    FC_SAFE_EVERY = 5,
    FC_RC_DRAIN_ROUNDS = 4,
    FC_RC_EDGE_BATCH = 16
};

/* fc_tick_start walks the slow work's phases and periods in a row, on one period */
#define FC_FOLLOWS(f, g, n) (offsetof(fc_t, f) == offsetof(fc_t, g) + (n))
typedef char fc_slow_row_check[(FC_FOLLOWS(bat_phase, acc_phase, 1) &&
                                FC_FOLLOWS(safe_phase, acc_phase, 2) &&
                                FC_FOLLOWS(bat_dt_us, acc_dt_us, sizeof(uint32_t)) &&
                                FC_FOLLOWS(safe_dt_us, acc_dt_us, 2 * sizeof(uint32_t)) &&
                                FC_BAT_EVERY == FC_ACC_EVERY && FC_SAFE_EVERY == FC_ACC_EVERY)
                                   ? 1
                                   : -1];
#undef FC_FOLLOWS

const fc_t *fc_state(void)
{
    return &fc;
}

compass_t *fc_compass(void)
{
    return &fc.compass;
}

static float fc_p(param_id_t id)
{
    return param_values[id];
}

bool fc_param_on(param_id_t id)
{
    return fc_p(id) >= 0.5f;
}

/* A parameter in degrees as radians (one copy of the multiplication's call). */
static __attribute__((noinline)) float fc_p_rad(param_id_t id)
{
    return fc_p(id) * UNITS_DEG2RAD;
}

void fc_calibration_start(uint32_t now_us)
{
    fc.calibrating = true;
    fc.cal_start_us = now_us;
    fc.cal_n = 0;
    for (int i = 0; i < 3; i++) {
        fc.cal_sum[i] = fc.cal_acc_sum[i] = 0.0f;
    }
}

/* Microseconds as seconds (a float conversion and multiplication: one copy of the calls). */
static __attribute__((noinline)) float fc_us_s(uint32_t us)
{
    return (float)us * 1e-6f;
}

/* Every ESC the stop pulse. */
static __attribute__((noinline)) void fc_esc_off(void)
{
    for (int i = 0; i < 4; i++) {
        fc.esc_us[i] = (uint16_t)FC_ESC_OFF_US;
    }
}

static void fc_reset_controllers(void)
{
    for (int i = 0; i < 3; i++) {
        pid_reset(&fc.rate_pid[i]);
    }
}

void fc_init(uint32_t now_us)
{
    memset(&fc, 0, sizeof(fc));
    fc.now_us = now_us;
    param_set_armed_lock(false); /* boots disarmed */
    param_init_defaults();
    param_store_init();
    fc.param_load = param_load();
    if (fc.param_load == PARAM_LOAD_PARTIAL) {
        /* an update added rows or changed ranges: the rest of the tune is kept */
        fc_event_push(FC_EVT_PARAM_PARTIAL, param_load_defaulted());
    } else if (fc.param_load != PARAM_LOAD_OK) {
        param_init_defaults(); /* nothing of a bad image is kept */
        fc_event_push(FC_EVT_PARAM_DEFAULTS, (uint8_t)fc.param_load);
    }
    rc_init(&fc.rc);
    att_init(&fc.att);
    compass_init(&fc.compass);
    bat_init(&fc.bat);
    arm_init(&fc.arm);
    fs_init(&fc.fs);
    fc_safety_init(&fc);
    fc_reset_controllers();
    fc.bat_gain = 1.0f;
    fc.bat_gain_q14 = BAT_GAIN_Q14_ONE;
    fc_esc_off();
    hal_esc_write(fc.esc_us);

    fc.imu_status = mpu_init(&fc.mpu);
    imuh_init(&fc.imuh, now_us);
    if (fc.imu_status != MPU_OK) {
        fc_event_push(FC_EVT_IMU_FAULT, (uint8_t)fc.imu_status);
    }
    if (fc.mpu.kind != MPU_KIND_NONE && fc.mpu.healthy) {
        fc_calibration_start(now_us);
    }
    fc_event_push(FC_EVT_BOOT, 0);
}

void fc_setup_hooks(const fc_setup_hooks_t *hooks)
{
    fc_hooks = hooks;
}

/* The accelerometer's calibration as coefficients: the correction takes its counts in integers
 * (g Q26, acal_apply_q) on its tick; the m/s^2 form (fc_acc_mps2) is made for a calibration
 * step and when telemetry reads it. */
static const acal_coeffs_t *fc_acc_coeffs(void)
{
    /* six-position calibration and level trims folded into k * counts - c (accel_cal.h);
     * their parameters change only while disarmed, so an armed tick never pays the rebuild */
    static acal_coeffs_t acc_k;
    static param_cache_t cache;
    if (fc_param_stale(&cache, ARM_IS_ARMED(&fc.arm))) {
        acal_coeffs(&acc_k, &param_values[P_ACC_OFS_X], &param_values[P_ACC_SCL_X],
                    &param_values[P_ACC_TRIM_X]);
    }
    return &acc_k;
}

/* The float copy of the rate setpoint that only telemetry reads (its fastest stream is 50 Hz)
 * is refreshed on one tick of five, not the accelerometer correction's (three conversions). */
static bool fc_copy_tick(void)
{
    return fc.acc_phase == 1u;
}

void fc_gyro_rads(float out[3])
{
    for (int i = 0; i < 3; i++) {
        out[i] = fxq_to_f(fc.gyro_q[i], FXQ_RATE_Q);
    }
}

void fc_acc_mps2(float out[3])
{
    acal_apply(fc_acc_coeffs(), fc.mpu.accel, out);
}

float fc_busy_mean(void)
{
    return ldexpf((float)fc.busy_acc, -6);
}

/* cos(ATT_ACC_TILT), recomputed only when the parameter changes (cosf: ~2000 AVR cycles). */
static float fc_cos_acc_tilt(void)
{
    static float cosine;
    if (fc_param_stale_bit(FC_PC_ACC_TILT)) {
        cosine = cosf(fc_p_rad(P_ATT_ACC_TILT));
    }
    return cosine;
}

static void fc_calibration_step(uint32_t now_us)
{
    /* the sample with the present bias added back (the loop's gyro_q has it removed) */
    int32_t gyro_raw_q[3];
    float gyro_raw[3];
    for (int i = 0; i < 3; i++) {
        gyro_raw_q[i] = fc.gyro_q[i] + fc.gyro_bias_q[i];
        gyro_raw[i] = fxq_to_f(gyro_raw_q[i], FXQ_RATE_Q);
    }
    if (fc.cal_n == 0) {
        memcpy(fc.cal_first, gyro_raw, sizeof(fc.cal_first));
    }
    float move = fc_p_rad(P_GYRO_CAL_MOVE);
    for (int i = 0; i < 3; i++) {
        if (fabsf(gyro_raw[i] - fc.cal_first[i]) > move) {
            fc_event_push(FC_EVT_GYRO_CAL_RESTART, 0); /* board moved: the average is no bias */
            fc_calibration_start(now_us);
            return;
        }
    }
    float acc[3];
    fc_acc_mps2(acc);
    for (int i = 0; i < 3; i++) {
        fc.cal_sum[i] += gyro_raw[i];
        fc.cal_acc_sum[i] += acc[i];
    }
    fc.cal_n++;
    float elapsed = fc_us_s(now_us - fc.cal_start_us);
    if (elapsed < fc_p(P_GYRO_CAL_TIME)) {
        return;
    }
    float acc_mean[3];
    float n = (float)fc.cal_n;
    for (int i = 0; i < 3; i++) {
        fc.gyro_bias_q[i] = fxq_from_f_r(fc.cal_sum[i] / n, FXQ_RATE_Q);
        fc.gyro_q[i] = gyro_raw_q[i] - fc.gyro_bias_q[i];
        acc_mean[i] = fc.cal_acc_sum[i] / n;
    }
    fc.calibrating = false;
    if (fc.cal_level) {
        /* The mean trimmed x/y should read zero on a level board: fold them into the trims. */
        float tx = fc_p(P_ACC_TRIM_X) + acc_mean[0] / UNITS_G;
        float ty = fc_p(P_ACC_TRIM_Y) + acc_mean[1] / UNITS_G;
        fc.cal_level = false;
        if (param_set(P_ACC_TRIM_X, tx) == PARAM_OK && param_set(P_ACC_TRIM_Y, ty) == PARAM_OK) {
            acc_mean[0] = acc_mean[1] = 0.0f;
            fc_event_push(FC_EVT_LEVEL_CAL_DONE, 0);
        } else {
            fc_event_push(FC_EVT_LEVEL_CAL_FAILED, 0);
        }
    }
    /* The averaged accelerometer gives a start attitude without the noise of one sample. */
    att_reset_from_accel(&fc.att, acc_mean);
    compass_heading_reset(&fc.compass);
    fc_event_push(FC_EVT_GYRO_CAL_DONE, 0);
}

/* A stick's deflection outside the deadband, us Q4 (0 inside it). */
static int16_t fc_stick_q(uint16_t width_us, int16_t band_q4)
{
    int16_t d = (int16_t)(((int16_t)width_us - 1500) * MIX_Q_ONE);
    return (d > band_q4) ? (int16_t)(d - band_q4) : ((d < -band_q4) ? (int16_t)(d + band_q4) : 0);
}

/* Stick widths after the endpoint/centre calibration (rx/rc_map.h), updated once per tick
 * after the receiver edges, and per channel only when a new pulse arrived on it (50 Hz: the
 * decoder's updated bits): one mapping is ~300 AVR cycles. A channel without a pulse yet maps
 * to 0, what fc_init leaves. */
static void fc_rc_map_update(void)
{
    static rcmap_t map;
    static param_cache_t cache;
    /* the RC_* parameters change only while disarmed: an armed tick never rebuilds (~5,000
     * AVR cycles of divisions) */
    bool rebuild = fc_param_stale(&cache, ARM_IS_ARMED(&fc.arm));
    if (rebuild) {
        rcmap_build(&map, &param_values[P_RC_ROLL_MIN]);
    }
    uint8_t updated = fc.rc.updated;
    fc.rc.updated = 0u;
    uint8_t bit = 1u;
    for (uint8_t ch = 0; ch < RCMAP_CHANNELS; ch++, bit = (uint8_t)(bit << 1)) {
        if (rebuild || (updated & bit)) {
            fc.rc_mapped[ch] = rcmap_us(&map, ch, fc.rc.width_us[ch]);
        }
    }
}

uint16_t fc_rc_us(uint8_t ch)
{
    return (ch < RCMAP_CHANNELS) ? fc.rc_mapped[ch] : fc.rc.width_us[ch];
}

/* What the stick mapping needs of the parameters, rebuilt when one changed (a division and
 * four multiplications a tick otherwise). */
typedef struct {
    /* the stick mapping in integers: deflection (us Q4 outside the deadband) times a factor,
     * clamped at full stick */
    int16_t band_q4;
    int32_t k_angle;   /* rad Q26 per us Q4, times 2^14 (fxq_mul16 then * 4) */
    int32_t k_yaw;     /* rad/s Q20 per us Q4, times 2^14 */
    int32_t max_angle; /* rad Q26 */
    int32_t max_yaw;   /* rad/s Q20 */
    int16_t thr_max_q4; /* THR_MAX <= 2000 us: 16 bits */
} fc_stick_scale_t;

static const fc_stick_scale_t *fc_stick_scale(void)
{
    static fc_stick_scale_t k;
    if (fc_param_stale_bit(FC_PC_STICK_SCALE)) {
        float band = fc_p(P_RC_DEADBAND);
        float span_q4 = (500.0f - band) * (float)MIX_Q_ONE;
        float max_angle = fc_p_rad(P_ANGLE_MAX);
        float max_yaw = fc_p_rad(P_YAW_RATE_MAX);
        k.band_q4 = (int16_t)fxq_from_f_r(band, MIX_Q_SHIFT);
        k.k_angle = fxq_from_f_r(max_angle / span_q4, FXQ_ANG_Q + 14);
        k.k_yaw = fxq_from_f_r(max_yaw / span_q4, FXQ_RATE_Q + 14);
        k.max_angle = fxq_from_f_r(max_angle, FXQ_ANG_Q);
        k.max_yaw = fxq_from_f_r(max_yaw, FXQ_RATE_Q);
        k.thr_max_q4 = (int16_t)fxq_from_f_r(fc_p(P_THR_MAX), MIX_Q_SHIFT);
    }
    return &k;
}

/* The controllers' setpoints in their Q formats, converted from fc.sp only when its bits
 * changed (fc_control); the stick mapping fills them itself. */
typedef struct {
    uint32_t bits;
    int32_t q;
    bool bad; /* NaN, infinity or out of range: the controllers hold (zero: the +0 cache) */
} fc_q_cache_t;
/* roll, pitch (Q26), yaw rate (Q20); throttle Q4; each starts as the cache of +0 */
static fc_q_cache_t fc_sp_q[3], fc_thr_q;

/* fc.sp's setpoints in a row (one clear in fc_tick_core) */
/* fc.sp starts with roll, pitch, yaw rate in a row (one clear in fc_tick_core) */
typedef char fc_sp_row_check[(offsetof(fc_setpoint_t, pitch) == sizeof(float) &&
                              offsetof(fc_setpoint_t, yaw_rate) == 2 * sizeof(float))
                                 ? 1
                                 : -1];

/* The caches hold the sticks' setpoint (fc_stick_setpoint filled them, nothing converted
 * another since): the sticks' floats are then the caches' bits, and no copy of them is kept. A
 * failsafe's or offboard's setpoint in between is converted from its floats (fc_q_convert), and
 * the sticks' are recomputed after it: the same values. */
static bool fc_sp_sticks;

static float fc_bits_f(uint32_t b)
{
    float f;
    memcpy(&f, &b, sizeof(f));
    return f;
}

static void fc_q_cache_set(fc_q_cache_t *c, float v, int32_t q)
{
    c->bits = units_bits(v);
    c->q = q;
    c->bad = false;
}

/* The stick setpoints change only when a stick pulse (50 Hz) or a parameter does: they are
 * recomputed then, in integers (in float ~25 operations, ~3,000 AVR cycles), and copied on the
 * other four ticks of five. */
static void fc_stick_setpoint(void)
{
    static uint16_t us[4];
    /* the widths compared one by one in registers (an array and memcmp cost a stack frame and
     * a call every tick) */
    uint16_t r = fc_rc_us(RC_CH_ROLL), p = fc_rc_us(RC_CH_PITCH), y = fc_rc_us(RC_CH_YAW),
             t = fc_rc_us(RC_CH_THROTTLE);
    bool stale = fc_param_stale_bit(FC_PC_STICKS);
    if (stale || !fc_sp_sticks || r != us[0] || p != us[1] || y != us[2] || t != us[3]) {
        const uint16_t now[4] = {r, p, y, t};
        const fc_stick_scale_t *k = fc_stick_scale();
        /* roll, pitch (rad Q26), yaw rate (rad/s Q20): one loop, the axes differ in their
         * factors only (and pitch's sign: stick forward, nose down) */
        for (uint8_t i = 0; i < 3u; i++) {
            bool yaw = i == 2u;
            int32_t q = fxq_clamp(
                fxq_mul16(yaw ? k->k_yaw : k->k_angle, fc_stick_q(now[i], k->band_q4)) * 4,
                yaw ? k->max_yaw : k->max_angle);
            q = (i == 1u) ? -q : q;
            fc_q_cache_set(&fc_sp_q[i], fxq_to_f(q, yaw ? FXQ_RATE_Q : FXQ_ANG_Q), q);
        }
        int32_t thr = (int32_t)now[3] * MIX_Q_ONE;
        bool thr_top = thr > k->thr_max_q4;
        fc_q_cache_set(&fc_thr_q, thr_top ? fc_p(P_THR_MAX) : (float)now[3],
                       thr_top ? k->thr_max_q4 : thr);
        memcpy(us, now, sizeof(us));
        fc_sp_sticks = true;
    }
    /* the setpoint is the caches' floats, bit for bit */
    fc.sp.roll = fc_bits_f(fc_sp_q[0].bits);
    fc.sp.pitch = fc_bits_f(fc_sp_q[1].bits);
    fc.sp.yaw_rate = fc_bits_f(fc_sp_q[2].bits);
    fc.sp.throttle = fc_bits_f(fc_thr_q.bits);
}

/* Rate gains per radian: the parameters are per degree (the thesis's units), the loop runs in
 * radians. One loop over an axis's P, I and D rows (RATE_RP_* for roll and pitch, RATE_Y_* for
 * yaw), proportional and derivative gains scaled. */
static void fc_rate_gains(pid_gains_t *g, int axis, float scale)
{
    static const uint8_t rows[2][3] HAL_ROM = {{P_RATE_RP_P, P_RATE_RP_I, P_RATE_RP_D},
                                               {P_RATE_Y_P, P_RATE_Y_I, P_RATE_Y_D}};
    float *k = &g->kp;
    for (uint8_t j = 0; j < 3u; j++) {
        float v = fc_p((param_id_t)hal_rom_byte(&rows[axis == 2][j])) * UNITS_RAD2DEG;
        k[j] = (j == 1u) ? v : v * scale;
    }
    g->i_limit = fc_p(P_RATE_I_MAX);
    g->out_limit = fc_p(P_RATE_OUT_MAX);
}
/* fc_rate_gains fills kp, ki, kd in a row */
#define FC_GAIN_AT(f, n) (offsetof(pid_gains_t, f) == offsetof(pid_gains_t, kp) + (n) * 4u)
typedef char fc_gains_row_check[(FC_GAIN_AT(ki, 1) && FC_GAIN_AT(kd, 2) && sizeof(float) == 4u)
                                    ? 1
                                    : -1];
#undef FC_GAIN_AT

static float fc_clampf(float v, float lo, float hi)
{
    return (v < lo) ? lo : ((v > hi) ? hi : v);
}

/* A degraded IMU delivers a usable sample only every few frames and the controllers then run
 * at that period: loop gain times period must stay well below 2, so proportional and derivative
 * gains shrink with the period (1 up to two frames; 1/8 at one sample in 16). */
static float fc_gain_scale(float dt)
{
    return (dt > 0.0081f) ? 0.008f / dt : 1.0f;
}

/* The controllers' integer coefficients: the angle loop's and the three rate PIDs'. */
typedef struct {
    pid_coeffs_t rate[3];
    int16_t kp_angle; /* 1/s, Q9, with the gain scale */
    int32_t rate_max; /* ANGLE_RATE_MAX, rad/s Q20 */
} fc_ctrl_coeffs_t;

/* Rebuilt only when a parameter changed or the control period did (a whole number of frames):
 * rebuilding costs two divisions and a few dozen float operations, ~4,000 AVR cycles. */
static const fc_ctrl_coeffs_t *fc_ctrl_coeffs(void)
{
    static fc_ctrl_coeffs_t c;
    static uint8_t frames_done;
    bool stale = fc_param_stale_bit(FC_PC_CTRL);
    if (stale || fc.ctrl_frames != frames_done) {
        float dt = (float)fc.ctrl_frames * ((float)HAL_TICK_US * 1e-6f);
        float scale = fc_gain_scale(dt);
        for (int i = 0; i < 3; i++) {
            pid_gains_t g;
            fc_rate_gains(&g, i, scale);
            pid_coeffs(&c.rate[i], &g, dt, fc_p(P_RATE_D_LPF));
        }
        c.kp_angle = fxq_coef(fc_p(P_ANGLE_P) * scale, 9);
        c.rate_max = fxq_from_f_r(fc_p_rad(P_ANGLE_RATE_MAX), FXQ_RATE_Q);
        frames_done = fc.ctrl_frames;
    }
    return &c;
}

/* A float setpoint in a Q format, converted again only when its bits changed (a failsafe or
 * offboard setpoint; the sticks' are filled in by fc_stick_setpoint). False for NaN, infinity
 * or |v| >= lim: the controllers then hold. The unchanged case is decided inline (a compare of
 * the bits; the caches start as +0's), the conversion is a call. */
static bool fc_q_convert(fc_q_cache_t *c, uint32_t b, int q, float lim)
{
    float v; /* the float of the bits (one argument less to set up at each of four calls) */
    memcpy(&v, &b, sizeof(v));
    fc_sp_sticks = false;
    if (b == 0u) { /* +0 */
        c->bits = 0u;
        c->q = 0;
        c->bad = false;
    } else {
        c->bits = b;
        c->bad = !units_finite(v) || units_abs_above(v, lim);
        c->q = c->bad ? 0 : fxq_from_f(v, q);
    }
    return !c->bad;
}

static inline __attribute__((always_inline)) bool fc_q_cached(fc_q_cache_t *c, float v, int q,
                                                              float lim)
{
    uint32_t b = units_bits(v);
    return (b == c->bits) ? !c->bad : fc_q_convert(c, b, q, lim);
}

/* A pulse in us as 1/16 us (inputs are pulses and PID outputs, |v| < 4000 us). ldexpf scales by
 * the exponent alone, and truncation errs by less than 1/16 us: a multiplication, an addition
 * and a comparison less per value than rounding would cost. */
/* (out of line: the mixer limits, the trims and the blind descent each had a copy) */
static __attribute__((noinline)) int32_t fc_q4(float us)
{
    return (int32_t)ldexpf(us, MIX_Q_SHIFT);
}

typedef struct {
    int16_t idle, max, limit; /* ESC_IDLE, ESC_MAX, ESC_LIMIT in 1/16 us (<= 2000 us: 16 bits) */
    mix_frame_t frame;
} fc_mix_limits_t;

/* The mixer's parameters as integers, rebuilt when a parameter changed. */
static const fc_mix_limits_t *fc_mix_limits(void)
{
    static fc_mix_limits_t m;
    if (fc_param_stale_bit(FC_PC_MIX)) {
        static const uint8_t rows[3] HAL_ROM = {P_ESC_IDLE, P_ESC_MAX, P_ESC_LIMIT};
        int16_t *q = &m.idle; /* idle, max, limit in a row (checked below) */
        for (uint8_t i = 0; i < 3u; i++) {
            q[i] = (int16_t)fc_q4(fc_p((param_id_t)hal_rom_byte(&rows[i])));
        }
        m.frame = fc_param_on(P_FRAME) ? MIX_FRAME_PLUS : MIX_FRAME_X;
    }
    return &m;
}

/* fc_mix_limits fills idle, max, limit in a row */
typedef char fc_mix_row_check[(offsetof(fc_mix_limits_t, max) == sizeof(int16_t) &&
                               offsetof(fc_mix_limits_t, limit) == 2 * sizeof(int16_t))
                                  ? 1
                                  : -1];

static void fc_output(int32_t throttle, const int32_t u[3]);


/* Angle loop (P, self-level) -> rate loop (PID) -> mixer -> battery compensation, in fixed
 * point (flight/fxq.h): rates rad/s Q20, angles rad Q26, pulses us Q8 then Q4. */
static void fc_control(void)
{
    fc_q_cache_t *sp_q = fc_sp_q, *thr = &fc_thr_q;
    const fc_ctrl_coeffs_t *c = fc_ctrl_coeffs();
    bool sp_ok = fc_q_cached(&sp_q[0], fc.sp.roll, FXQ_ANG_Q, 8.0f) &&
                 fc_q_cached(&sp_q[1], fc.sp.pitch, FXQ_ANG_Q, 8.0f) &&
                 fc_q_cached(&sp_q[2], fc.sp.yaw_rate, FXQ_RATE_Q, 64.0f);
    bool thr_ok = fc_q_cached(thr, fc.sp.throttle, MIX_Q_SHIFT, 4000.0f);
    int32_t rate_sp_q[3]; /* rad/s Q20 */
    const int32_t *ang = &fc.att.roll_q; /* roll, pitch in a row (checked below) */
    for (int i = 0; i < 2; i++) {
        /* Q26 * Q9 / 2^16 = Q19 */
        rate_sp_q[i] = fxq_clamp(fxq_mul16(sp_q[i].q - ang[i], c->kp_angle) * 2, c->rate_max);
    }
    rate_sp_q[2] = sp_q[2].q;
    if (fc_copy_tick()) {
        for (int i = 0; i < 3; i++) {
            fc.rate_sp[i] = fxq_to_f(rate_sp_q[i], FXQ_RATE_Q);
        }
    }

    /* On the ground with the throttle down, the integrators would only wind up. */
    if (thr_ok && thr->q < (int32_t)ARM_STICK_LOW * MIX_Q_ONE) {
        fc_reset_controllers();
    }
    int32_t u[3];
    if (sp_ok) {
        pid_update3(fc.rate_pid, c->rate, rate_sp_q, fc.gyro_q, u);
    } else {
        for (int i = 0; i < 3; i++) {
            u[i] = fc.rate_pid[i].out; /* a bad setpoint must not poison the integrators: hold */
        }
    }
    for (int i = 0; i < 3; i++) {
        u[i] >>= PID_OUT_Q - MIX_Q_SHIFT;
    }
    fc_output(thr_ok ? thr->q : (int32_t)FC_ESC_OFF_US * MIX_Q_ONE, u);
}

/* fc_control reads the attitude's roll and pitch in a row */
typedef char fc_att_row_check[(offsetof(att_t, pitch_q) == offsetof(att_t, roll_q) + 4u) ? 1 : -1];

/* Collective and the three axis commands (us Q4) -> mixer -> battery compensation -> pulses. */
static void fc_output(int32_t throttle, const int32_t u[3])
{
    /* Mixer and battery compensation in 1/16 us integers (mixer.h). */
    FC_STAGE(MIXER);
    const fc_mix_limits_t *lim = fc_mix_limits();
    int32_t thr = throttle;
    if (thr < lim->idle) {
        thr = lim->idle;
    }
    int32_t motor[4]; /* mixed and limited, before battery compensation */
    mix_apply_q(lim->frame, thr, u[0], u[1], u[2], motor);
    mix_limit_q(motor, lim->idle, lim->max);
    for (int i = 0; i < 4; i++) {
        int32_t q = bat_compensate_q(motor[i], lim->idle, fc.bat_gain_q14);
        q = (q < lim->idle) ? lim->idle : ((q > lim->limit) ? lim->limit : q);
        /* rounded to us in 16 bits: ESC_LIMIT <= 2000 us keeps q + 8 below 2^16 (a 32-bit
         * shift by 4 is a loop on the AVR) */
        fc.esc_us[i] = (uint16_t)((uint16_t)((uint16_t)q + MIX_Q_ONE / 2) >> MIX_Q_SHIFT);
    }
}

/* Integrators start from zero and, without a magnetic heading, heading from 0. Roll and pitch
 * keep the filter's at-rest estimate: it is the accelerometer's attitude already, averaged
 * instead of one noisy sample. A calibration by hand cannot go on in flight. */
static void fc_on_armed(void)
{
    fc_reset_controllers();
    if (!fc.compass.use) {
        att_set_yaw(&fc.att, 0.0f);
    }
    compass_cal_cancel(&fc.compass);
    fc.mode = FC_MODE_STABILIZE;
    fc_event_push(FC_EVT_ARMED, 0);
}

/* The battery reading (1 Hz filter), its states and the compensation gain (fc_safety.c). */
static void fc_update_battery(void)
{
    fc_safety_battery(&fc, fc_us_s(fc.bat_dt_us));
    fc.bat_gain_q14 = bat_comp_gain_q14(fc.bat_gain);
    fc.bat_phase = 0;
    fc.bat_dt_us = 0;
}

/* The integrators averaged over the last ~1.3 s (64 battery ticks): the torque trims the
 * airframe needs (CG offset, motor spread) without the transients of a correction in progress.
 * A blind descent holds them. A sum and one scaling per block: three additions per call. */
static void fc_update_trim(void)
{
    for (int i = 0; i < 3; i++) {
        fc.trim_sum[i] += fc.rate_pid[i].integ;
    }
    if (++fc.trim_n >= 64u) {
        for (int i = 0; i < 3; i++) {
            /* mean of 64, as the blind descent's Q4 commands */
            fc.trim_q4[i] = (int16_t)fc_q4(fxq_to_f(fc.trim_sum[i], PID_INT_Q + 6));
            fc.trim_sum[i] = 0;
        }
        fc.trim_n = 0;
    }
}

/* What the arming checks look at, the same for the sticks and for a ground-station command. */
/* (filled in place: a returned struct was copied once more) */
static void fc_arm_input(arm_input_t *in, uint32_t now_us, bool rc_ok)
{
    in->throttle = fc_rc_us(RC_CH_THROTTLE);
    in->yaw = fc_rc_us(RC_CH_YAW);
    in->rc_ok = rc_ok;
    in->calibrating = fc.calibrating || (fc_hooks && fc_hooks->busy());
    in->sensor_ok = fc_imu_ok();
    in->failsafe = fs_blocks_arming(&fc.fs, now_us);
    in->battery_low = fc.bat.low || fc.bat.under_low;
    in->landed = fc.land.landed || !ARM_IS_ARMED(&fc.arm);
    in->hold_us = fc_safety_arm_hold_us();
}

static uint32_t fc_rx_timeout_us(void)
{
    static uint32_t us;
    if (fc_param_stale_bit(FC_PC_RX_TIMEOUT)) { /* a float multiplication and conversion, once */
        us = (uint32_t)(fc_p(P_FS_RX_TIMEOUT) * 1e6f);
    }
    return us;
}

static void fc_update_arming(uint32_t now_us, bool rc_ok)
{
    arm_input_t in;
    fc_arm_input(&in, now_us, rc_ok);
    bool was_armed = ARM_IS_ARMED(&fc.arm);
    arm_event_t ev = arm_update(&fc.arm, &in, now_us);
    if (ev == ARM_EVT_REFUSED) {
        fc_event_push(FC_EVT_ARM_REFUSED, (uint8_t)fc.arm.last_refusal);
    } else if (ev == ARM_EVT_DISARM_REFUSED) {
        fc_event_push(FC_EVT_DISARM_REFUSED, 0);
    }
    if (ARM_IS_ARMED(&fc.arm) && fc_imu_cut(now_us)) {
        /* Without attitude the vehicle cannot be flown: stop the motors. */
        arm_disarm(&fc.arm);
    }
    /* The failsafe landed, or the crash check tripped: motors off. */
    if (ARM_IS_ARMED(&fc.arm) && (fc.fs.phase == FS_LANDED || fc.crash_kind != CRASH_NONE)) {
        arm_disarm(&fc.arm);
    }
    bool armed = ARM_IS_ARMED(&fc.arm);
    if (armed && !was_armed) {
        fc_on_armed();
    } else if (!armed && was_armed) {
        fc_event_push(FC_EVT_DISARMED, 0);
    }
    param_set_armed_lock(armed);
}

/* (filled in place, as fc_arm_input) */
static void fc_offb_watch(offb_watch_t *w, bool rc_ok)
{
    w->armed = ARM_IS_ARMED(&fc.arm);
    w->rc_ok = rc_ok;
    w->roll_us = fc_rc_us(RC_CH_ROLL); /* calibrated, like every stick reader */
    w->pitch_us = fc_rc_us(RC_CH_PITCH);
    w->yaw_us = fc_rc_us(RC_CH_YAW);
    w->aux_seen = fc.rc.seen[RC_CH_AUX];
    w->aux_us = fc.rc.width_us[RC_CH_AUX];
    w->stick_band_us = fc_p(P_OFFB_STICK_BAND);
    w->setpoint_timeout_s = fc_p(P_OFFB_TIMEOUT);
    w->gcs_timeout_s = fc_p(P_OFFB_GCS_TIMEOUT);
    w->keep_on_rc_loss = fc_param_on(P_OFFB_RC_LOSS);
}

bool fc_tick_start(uint32_t now_us)
{
    /* The IMU transfer goes on the bus first: the tick waits for it before the attitude, and
     * what it costs of the tick is the part the work before that wait does not cover. The
     * transfer runs while the loop does what does not need it: this tick's bookkeeping,
     * telemetry (about the previous tick, between the two parts: loop.c), the receiver, the
     * battery. */
    FC_STAGE(SENSOR);
    fc.sched.imu_reading = fc_imu_read_start();
    FC_STAGE(LOOP);
    fc_param_sync();
    uint32_t elapsed = now_us - fc.now_us; /* the last tick's start */
    bool first = fc.ticks == 0u;
    /* The attitude filter's step from the real tick, clamped (in integers) so a stall or the
     * first tick cannot kick the filters. */
    fc.dt_us = (first || elapsed == HAL_TICK_US) ? HAL_TICK_US
               : (elapsed < 1000u)               ? 1000u
               : (elapsed > 20000u)              ? 20000u
                                                 : elapsed;
    /* The controllers run on whole frames: the ESC pulses change exactly at frame starts, and the
     * few microseconds by which the loop wakes late are not part of the control period. */
    uint32_t frames = (first || elapsed < HAL_TICK_US * 3u / 2u)
                          ? 1u
                          : (elapsed + HAL_TICK_US / 2u) / HAL_TICK_US;
    fc.ctrl_frames = (uint8_t)((frames > 5u) ? 5u : frames);
    fc.ctrl_held_frames = (uint8_t)(fc.ctrl_held_frames + ((frames > 25u) ? 25u : frames));
    fc.now_us = now_us;
    fc.ticks++;

    /* Slow work is spread so no two pieces share a tick: the magnetometer every third tick
     * (its 100 Hz samples), the accelerometer correction (a 10 s loop), the battery (1 Hz
     * filter) and the safety checks at about 50 Hz each, postponed to the next free tick when
     * their turn is taken. The worst tick then carries one of them, not several; and
     * telemetry's periodic messages wait a tick when it carries one (fc_tick_start's result). */
    if (++fc.mag_phase >= FC_MAG_EVERY) {
        fc.mag_phase = 0; /* byte counters: no 32-bit modulo in the loop */
    }
    bool slot_taken = fc.mag_phase == 0 && fc.mpu.mag_present;
    /* the accelerometer correction, the battery, the safety checks in turn (one loop: their
     * phases and periods are in a row in fc_t, and they share one period) */
    uint8_t *phase = &fc.acc_phase;
    uint32_t *dt = &fc.acc_dt_us;
    uint8_t due = 0;
    for (uint8_t k = 0, bit = 1u; k < 3u; k++, bit = (uint8_t)(bit << 1)) {
        dt[k] += fc.dt_us;
        if (++phase[k] >= FC_ACC_EVERY && !slot_taken) {
            due |= bit;
            slot_taken = true;
        }
    }
    bool acc_due = due & 1u, bat_due = due & 2u, safe_due = due & 4u;
    /* A calibration's step takes a tick none of those use. The heading fusion (~2,500 AVR
     * cycles) runs with the accelerometer correction, while the IMU sample is on the bus: that
     * tick holds the streams and the correction leaves room in the transfer (on the free tick
     * the heading met the streams; the battery's float filter alone outlasts the transfer). */
    bool free_tick = fc.mag_phase != 0 && !slot_taken; /* (taken includes the safety step) */

    fc.sched.acc_due = acc_due;
    fc.sched.bat_due = bat_due;
    fc.sched.safe_due = safe_due;
    fc.sched.free_tick = free_tick;
    return due != 0u;
}

/* The receiver's edges since the last tick. Out of line, as are the slow work and the offboard
 * watch below: their buffers and locals would otherwise enlarge fc_tick_core's frame past the
 * AVR's 63-byte displacement, and every spill of the hot path would pay for it. */
static __attribute__((noinline)) void fc_receiver(uint32_t now_us)
{
    hal_rc_edge_t edges[FC_RC_EDGE_BATCH];
    for (uint8_t round = 0; round < FC_RC_DRAIN_ROUNDS; round++) {
        uint8_t n = hal_rc_read_edges(edges, FC_RC_EDGE_BATCH);
        for (uint8_t i = 0; i < n; i++) {
            rc_feed(&fc.rc, edges[i].levels, edges[i].stamp, now_us);
        }
        if (n < FC_RC_EDGE_BATCH) {
            break;
        }
    }
}

/* The slow work fc_tick_start scheduled (at most one piece a tick). */
static __attribute__((noinline)) void fc_slow_work(void)
{
    if (fc.sched.bat_due) {
        FC_STAGE(BATTERY);
        fc_update_battery();
        if (ARM_IS_ARMED(&fc.arm)) {
            fc_update_trim();
        }
    }

    /* The safety checks run while the IMU transfer is still on the bus, on the state the last
     * tick left (its attitude, its accelerometer sums, its setpoints): they used to run right
     * after this tick's propagation, one tick later in the data, and that is all that moves;
     * what they decide (landed, crash, the landing throttle) reaches this tick's control as
     * before. The loop would otherwise spin in the wait for the sample (~2,000 cycles). */
    if (fc.sched.safe_due) {
        FC_STAGE(SLOW);
        att_float_trig(&fc.att); /* cos_tilt and the rates for the checks */
        fc_safety_step(&fc, fc_us_s(fc.safe_dt_us));
        fc.safe_phase = 0;
        fc.safe_dt_us = 0;
    }
    /* The accelerometer correction, too, while the transfer runs: on the last tick's sample
     * (fc.mpu.accel and fc.imu_fresh still hold it) and the attitude that tick propagated, the
     * state it used to correct right after that propagation; only that tick's control ran
     * without it (a 10 s filter, one 4 ms step later). */
    if (fc.sched.acc_due && fc.imu_fresh) { /* else the correction is due again next tick */
        if (!fc.calibrating) {
            FC_STAGE(SLOW);
            int32_t acc_q[3];
            acal_apply_q(fc_acc_coeffs(), fc.mpu.accel, acc_q);
            att_config_t cfg = {fc_p(P_ATT_TAU), fc_p(P_ATT_ACC_WIN), fc_cos_acc_tilt()};
            att_correct(&fc.att, acc_q, fc.acc_dt_us, &cfg);
            /* and the heading fusion, on the same tick and state (fc_tick_start) */
            FC_STAGE(ESTIMATE);
            compass_heading(&fc.compass, &fc.att);
        }
        fc.acc_phase = 0;
        fc.acc_dt_us = 0;
    }
}

/* Offboard: the pilot always wins (sticks, aux switch); a lost receiver hands over to the
 * receiver failsafe (unless OFFB_RC_LOSS keeps a fresh stream flying); a stale stream or a
 * silent commanding station ends it too. */
static __attribute__((noinline)) void fc_offboard_watch(bool rc_ok, uint32_t now_us)
{
    offb_watch_t w;
    fc_offb_watch(&w, rc_ok);
    offb_exit_t why = offb_check(&fc.offb, &w, now_us);
    if (why != OFFB_STAY) {
        if (why != OFFB_EXIT_DISARMED) {
            fc_event_push(FC_EVT_OFFBOARD_LOST, (uint8_t)why);
        }
        fc.mode = FC_MODE_STABILIZE;
    }
}

void fc_tick_core(uint32_t now_us)
{
    fc_param_sync(); /* the link ran since fc_tick_start: sets, loads */
    FC_STAGE(RECEIVER);
    fc_receiver(now_us);
    fc_rc_map_update();
    if (fc.sched.bat_due || fc.sched.safe_due || fc.sched.acc_due) {
        fc_slow_work();
    }
    /* The receiver verdict needs nothing of the sample: taken before its wait, while the
     * transfer still runs. */
    FC_STAGE(CONTROL);
    bool rc_ok = rc_sticks_fresh(&fc.rc, now_us, fc_rx_timeout_us());

    FC_STAGE(SENSOR);
    fc.imu_fresh = fc.sched.imu_reading && fc_imu_read_finish(now_us);
    if (fc.imu_fresh) {
        /* Sensor axes (FLU) -> body FRD (docs/conventions.md): the gyro in integers every
         * tick (sensors/imu_scale.h), bias removed. */
        imus_gyro_q(fc.mpu.gyro, fc.gyro_bias_q, fc.gyro_q);
        FC_STAGE(ESTIMATE);
        if (fc.calibrating) {
            fc_calibration_step(now_us);
        } else {
            /* The real time since the last usable sample: a missed read loses no rotation. */
            uint32_t gap = fc.imuh.gap_us;
            gap = (gap <= HAL_TICK_US * 3u / 2u) ? fc.dt_us
                  : (gap < 1000u)                ? 1000u
                  : (gap > FC_IMU_GAP_MAX_US)    ? FC_IMU_GAP_MAX_US
                                                 : gap;
            att_propagate(&fc.att, fc.gyro_q, gap);
            vert_accumulate(&fc.vert, fc.mpu.accel);
        }
    }
    if (fc.sched.free_tick) {
        compass_tick(&fc.compass);
    }
    /* The magnetometer is read behind the control computation; not while the IMU is being
     * re-initialised, whose register writes (fc_imu_disarmed, below) need the bus free. */
    FC_STAGE(SLOW);
    bool mag_started =
        fc.mag_phase == 0 && fc.imu_reinit_stage == 0u && mpu_read_mag_start(&fc.mpu);

    FC_STAGE(CONTROL);
    if (fc.mode == FC_MODE_OFFBOARD) {
        fc_offboard_watch(rc_ok, now_us);
    }
    bool offboard = fc.mode == FC_MODE_OFFBOARD;
    fs_phase_t before = fc.fs.phase;
    fs_input_t fsi = {rc_ok || offboard, ARM_IS_ARMED(&fc.arm), fc.bat.crit, fc.land.landed,
                      fc.vert.acc_up_lpf};
    fs_phase_t phase = fc_safety_fs_update(&fc.fs, &fsi, now_us);
    if (phase != before) {
        fc_event_push(FC_EVT_FAILSAFE, FC_EVT_FS_ARG(phase, fc.fs.cause));
    }
    fc_update_arming(now_us, rc_ok);

    if (phase != FS_IDLE && phase != FS_LANDED) {
        /* Level; GUARD holds the throttle. A battery landing leaves the pilot roll, pitch and
         * yaw while the receiver works (to steer clear of obstacles). */
        if (fc.fs.cause == FS_CAUSE_BATTERY && rc_ok && !offboard) {
            fc_stick_setpoint();
        } else {
            memset(&fc.sp, 0, 3 * sizeof(float)); /* roll, pitch, yaw rate: +0 (fc_sp_row_check) */
        }
        if (fs_owns_throttle(&fc.fs)) {
            fc.sp.throttle = fc.fs.throttle_us;
        }
    } else if (offboard) {
        (void)offb_setpoint(&fc.offb, fc.att.yaw, fc_p(P_ANGLE_P),
                            fc_p_rad(P_YAW_RATE_MAX), &fc.sp.roll, &fc.sp.pitch,
                            &fc.sp.yaw_rate, &fc.sp.throttle);
        fc.sp.throttle = fc_clampf(fc.sp.throttle, FC_ESC_OFF_US, fc_p(P_THR_MAX));
    } else if (rc_ok) {
        fc_stick_setpoint();
    }

    /* The controllers run on usable samples only, over the frames since they last ran: a
     * missed read holds the pulses instead of feeding the PID a stale gyro. */
    if (ARM_IS_ARMED(&fc.arm) && fc.imu_blind) {
        /* No attitude at all: hold the integrators' trims and sink (fc_imu.c). */
        int32_t trim_q[3];
        for (uint8_t i = 0; i < 3u; i++) {
            trim_q[i] = fc.trim_q4[i];
        }
        fc_output(fc_q4(fc.imu_blind_thr), trim_q);
    } else if (ARM_IS_ARMED(&fc.arm)) {
        if (fc.imu_fresh) {
            if (fc.ctrl_held_frames > 1u) { /* reads were missed: the period since the last run */
                uint8_t n = (fc.ctrl_held_frames > FC_IMU_GAP_MAX_FRAMES) ? FC_IMU_GAP_MAX_FRAMES
                                                                         : fc.ctrl_held_frames;
                fc.ctrl_frames = n;
            }
            fc.ctrl_held_frames = 0;
            fc_control();
        }
    } else {
        fc_imu_disarmed(now_us);
        fc.ctrl_held_frames = 0;
        /* Whatever arrived, a disarmed vehicle gets the stop pulse. */
        fc_esc_off();
        /* The one exception, behind its own guards: a motor test or ESC calibration that a
         * ground station started and confirmed (flight/motor_test.h). */
        if (fc_hooks) {
            (void)fc_hooks->motor_output(fc.esc_us, now_us);
        }
        fc_reset_controllers();
    }
    FC_STAGE(ESC);
    hal_esc_write(fc.esc_us);
    FC_STAGE(SLOW);
    if (mag_started && mpu_read_mag_finish(&fc.mpu) && fc.mpu.mag_fresh) {
        compass_sample(&fc.compass, &fc.mpu);
    }
    FC_STAGE(STATUS);
    status_update(rc_ok);
}

void fc_loop_record(uint16_t busy_ticks, uint8_t frames)
{
    if (frames > 1) {
        fc.overruns += (uint32_t)(frames - 1);
    }
    fc.busy_last = busy_ticks;
    if (busy_ticks > fc.busy_max) {
        fc.busy_max = busy_ticks;
    }
    /* Exponential mean over ~64 ticks, kept in 1/64 timer ticks as an integer (three float
     * operations a tick otherwise); the float copy telemetry reads is refreshed every 16th. */
    /* (a >> 6 as (a >> 8) * 4 plus bits 6 and 7: a byte move and two doublings, not a
     * six-step shift loop) */
    uint32_t a = fc.busy_acc;
    fc.busy_acc = a + (uint32_t)busy_ticks - ((a >> 8) * 4u + ((uint8_t)a >> 6));
}

/* The commands' entry (not the tick's): the generation check out of line. */
static __attribute__((noinline)) void fc_command_sync(void)
{
    fc_param_sync();
}

arm_result_t fc_arm_request(bool arm, float param2, uint32_t now_us)
{
    fc_command_sync();
    arm_input_t in;
    fc_arm_input(&in, now_us, rc_sticks_fresh(&fc.rc, now_us, fc_rx_timeout_us()));
    bool was_armed = ARM_IS_ARMED(&fc.arm);
    arm_result_t r = arm_request(&fc.arm, arm, param2, &in, now_us);
    if (r == ARM_REFUSED_FLYING) {
        fc_event_push(FC_EVT_DISARM_REFUSED, 1);
        return r;
    }
    if (r != ARM_OK) {
        fc_event_push(FC_EVT_ARM_REFUSED, (uint8_t)r);
        return r;
    }
    if (arm && !was_armed) {
        fc_on_armed();
    } else if (!arm && was_armed) {
        fc_event_push(FC_EVT_DISARMED, 0);
    }
    param_set_armed_lock(ARM_IS_ARMED(&fc.arm));
    return r;
}

bool fc_gyro_calibrate(uint32_t now_us)
{
    if (ARM_IS_ARMED(&fc.arm) || fc.mpu.kind == MPU_KIND_NONE) {
        return false;
    }
    fc_calibration_start(now_us);
    return true;
}

bool fc_level_calibrate(uint32_t now_us)
{
    if (!fc_gyro_calibrate(now_us)) {
        return false;
    }
    fc.cal_level = true;
    return true;
}

/* Offboard mode and setpoints, for telemetry (MAVLink DO_SET_MODE / SET_ATTITUDE_TARGET). */
fc_mode_result_t fc_set_mode(fc_mode_t mode, uint8_t sysid, uint32_t now_us)
{
    fc_command_sync();
    if (mode == FC_MODE_OFFBOARD) {
        uint8_t gcs = (uint8_t)fc_p(P_MAV_GCS_SYSID);
        if (!ARM_IS_ARMED(&fc.arm)) {
            return FC_MODE_REFUSED_DISARMED;
        }
        if (gcs != 0u && sysid != gcs) {
            return FC_MODE_REFUSED_NOT_GCS;
        }
        if (fc.mode == FC_MODE_OFFBOARD && sysid != fc.offb.owner) {
            return FC_MODE_REFUSED_OWNED; /* one client at a time */
        }
        bool rc_ok = rc_sticks_fresh(&fc.rc, now_us, fc_rx_timeout_us());
        if (fc.fs.phase != FS_IDLE || (!rc_ok && !fc_param_on(P_OFFB_RC_LOSS))) {
            return FC_MODE_REFUSED_FAILSAFE; /* the receiver failsafe flies until landed */
        }
        if (fc.mode != FC_MODE_OFFBOARD) {
            offb_enter(&fc.offb, sysid, fc.rc.seen[RC_CH_AUX], fc.rc.width_us[RC_CH_AUX],
                       now_us); /* the watchdogs run from here */
        }
    }
    fc.mode = mode;
    return FC_MODE_OK;
}

offb_result_t fc_offboard_setpoint(const float q[4], const float rates[3], float thrust,
                                   uint8_t type_mask, uint8_t sysid, uint32_t now_us)
{
    return offb_accept(&fc.offb, q, rates, thrust, type_mask, ARM_IS_ARMED(&fc.arm),
                       fc.mode == FC_MODE_OFFBOARD, fc_p_rad(P_OFFB_MAX_TILT), sysid,
                       now_us);
}

void fc_gcs_heartbeat(uint8_t sysid, uint32_t now_us)
{
    offb_heartbeat(&fc.offb, sysid, now_us);
}
