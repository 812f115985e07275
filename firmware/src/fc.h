/* fc.h - the flight core: fc_init() once; per 4 ms frame fc_tick_start() and fc_tick_core(),
 * in the order loop.c sets (the link runs between them, over the IMU transfer).
 *
 * All state lives in one fc_t so telemetry, the SIL and tests read the same thing the loop uses;
 * what is derived from parameters is cached next to its user (config/param.h: param_cache_t).
 * Time is always passed in; nothing here reads a clock. The core includes nothing of
 * telemetry/: what it needs from outside comes through fc_setup_hooks_t.
 */
#ifndef FC_H
#define FC_H

#include <stdbool.h>
#include <stdint.h>

#include "config/param.h"
#include "drivers/mpu.h"
#include "flight/arming.h"
#include "flight/attitude.h"
#include "flight/battery.h"
#include "flight/crash.h"
#include "flight/failsafe.h"
#include "flight/imu_health.h"
#include "flight/land.h"
#include "flight/offboard.h"
#include "flight/pid.h"
#include "flight/vertical.h"
#include "rx/rc_map.h"
#include "rx/rx.h"
#include "sensors/compass.h"

/* Values are ArduCopter's custom_mode numbers (STABILIZE 0, GUIDED_NOGPS 20), so ground stations
 * that decode a quadrotor's HEARTBEAT (pymavlink, MAVProxy, QGroundControl) name them right. */
typedef enum { FC_MODE_STABILIZE = 0, FC_MODE_OFFBOARD = 20 } fc_mode_t;

typedef enum {
    FC_LED_CALIBRATING = 0, /* 10 Hz blink */
    FC_LED_READY = 1,       /* 1 Hz blink: disarmed, arming possible */
    FC_LED_ARMED = 2,       /* steady on */
    FC_LED_LOW_BATTERY = 3, /* double flash every second */
    FC_LED_FAULT = 4        /* 3 Hz blink: sensor fault, arming refused */
} fc_led_state_t;

/* Sensor bits, same meaning as MAVLink's MAV_SYS_STATUS_SENSOR so telemetry maps them 1:1. */
enum {
    FC_SENSOR_GYRO = 0x01,
    FC_SENSOR_ACCEL = 0x02,
    FC_SENSOR_MAG = 0x04,
    FC_SENSOR_RC = 0x10000,
    FC_SENSOR_BATTERY = 0x2000000
};

/* Events for the ground station (STATUSTEXT), drained by telemetry. */
typedef enum {
    FC_EVT_BOOT = 1,
    FC_EVT_ARMED = 2,
    FC_EVT_DISARMED = 3,
    FC_EVT_ARM_REFUSED = 4,   /* arg: arm_result_t */
    FC_EVT_FAILSAFE = 5,      /* arg: fs_phase_t */
    FC_EVT_LOW_BATTERY = 6,
    FC_EVT_GYRO_CAL_DONE = 7,
    FC_EVT_GYRO_CAL_RESTART = 8,
    FC_EVT_IMU_FAULT = 9,     /* arg: mpu_status_t */
    FC_EVT_PARAM_DEFAULTS = 10, /* arg: param_load_t */
    FC_EVT_LEVEL_CAL_DONE = 11,
    FC_EVT_OFFBOARD_LOST = 12,   /* arg: offb_exit_t */
    FC_EVT_LEVEL_CAL_FAILED = 13, /* trims out of range: the board was not level */
    FC_EVT_IMU_HEALTH = 14,   /* arg: FC_IMU_REPORTED_* << 4 | imuh_cause_t */
    FC_EVT_IMU_RECOVERED = 15, /* a re-initialised IMU read good data: fault cleared */
    FC_EVT_PARAM_PARTIAL = 16, /* arg: values at default (new, missing or out of range) */
    /* failsafes and guards (fc_safety.c) */
    FC_EVT_CRASH = 20,          /* arg: crash_kind_t; motors off */
    FC_EVT_DISARM_REFUSED = 21, /* arg: 0 sticks, 1 ground station; not landed */
    FC_EVT_BATTERY_CRIT = 22,
    FC_EVT_BATTERY_BAD = 23,    /* implausible reading in flight: compensation fades */
    FC_EVT_BATTERY_OK = 24      /* low warning cleared (above BAT_LOW + BAT_HYST) */
} fc_event_code_t;

/* FC_EVT_FAILSAFE arg: the phase in the low nibble, the cause (fs_cause_t) in the high one. */
#define FC_EVT_FS_ARG(phase, cause) ((uint8_t)((unsigned)(phase) | ((unsigned)(cause) << 4)))

enum { FC_EVENT_QUEUE = 8 };

typedef struct {
    uint8_t code;
    uint8_t arg;
} fc_event_t;

typedef struct {
    float roll, pitch;  /* rad */
    float yaw_rate;     /* rad/s */
    float throttle;     /* us */
} fc_setpoint_t;

/* What fc_tick_start() decided for this tick, carried to fc_tick_core(). */
typedef struct {              /* bits: one byte for the five */
    uint8_t imu_reading : 1;  /* this tick's IMU read was started */
    uint8_t acc_due : 1, bat_due : 1, safe_due : 1; /* slow work this tick carries (at most one) */
    uint8_t free_tick : 1;    /* none of it and no magnetometer read: a calibration's step */
    uint8_t imu_started : 1;  /* the read's transfer is on the bus (fc_imu.c) */
} fc_sched_t;

typedef struct {
    uint32_t now_us;
    uint32_t dt_us;           /* measured between ticks, clamped (the attitude filter) */
    uint32_t ticks;
    fc_sched_t sched;

    /* loop timing, recorded by the entry point (0.5 us timer ticks) */
    uint32_t overruns;
    uint16_t busy_last, busy_max;
    uint32_t busy_acc;        /* the mean busy time * 64 (exponential, ~64 ticks) */

    rc_t rc;
    uint16_t rc_mapped[RCMAP_CHANNELS]; /* stick widths after rx/rc_map.h, per tick */
    mpu_t mpu;
    mpu_status_t imu_status;
    imuh_t imuh;              /* IMU health (fc_imu.c) */
    bool imu_fresh;           /* this tick brought a usable sample */
    uint8_t imu_reported;     /* FC_IMU_REPORTED_* of the present episode */
    uint8_t imu_reinit_stage; /* 0 = none, else a staged re-initialisation runs */
    uint32_t imu_reinit_at_us;/* next re-initialisation step or attempt */
    bool imu_blind;           /* blind descent (frozen or implausible data in flight) */
    uint32_t imu_blind_since_us;
    float imu_blind_thr;      /* us, collective of the blind descent */
    int16_t trim_q4[3];       /* us Q4, rate integrators averaged over ~1.3 s (held when blind;
                               * |RATE_I_MAX| <= 400 us fits) */
    int32_t trim_sum[3];      /* sums of the integrators, us Q16 (flight/pid.h) */
    uint8_t trim_n;
    uint8_t ctrl_held_frames; /* frames since the controllers last ran */
    uint8_t ctrl_frames;      /* the controllers' period in whole frames (1..16) */
    att_t att;
    bat_t bat;
    arm_t arm;
    fs_t fs;
    vert_t vert;          /* vertical acceleration/speed, learned hover (fc_safety.c) */
    land_t land;          /* land detector */
    crash_t crash;
    crash_kind_t crash_kind; /* set by the crash check: the core disarms */
    pid_state_t rate_pid[3];

    /* sensors in body FRD: the loop's integers and float copies in SI units */
    int32_t gyro_q[3];   /* rad/s Q20 (flight/fxq.h), bias removed: what the loop uses */
    int32_t gyro_bias_q[3]; /* rad/s Q20, the gyro calibration's mean */
    compass_t compass;   /* magnetometer: calibration, heading, on-board calibration */

    /* gyro calibration */
    bool calibrating;
    uint32_t cal_start_us;
    bool cal_level;       /* this calibration also trims the accelerometer level */
    float cal_sum[3];
    float cal_acc_sum[3];
    float cal_first[3];
    uint16_t cal_n;

    fc_mode_t mode;
    offb_t offb;          /* offboard setpoints (telemetry: SET_ATTITUDE_TARGET) */
    fc_setpoint_t sp;
    float rate_sp[3];     /* rad/s, the angle loop's output (a copy for telemetry) */
    uint16_t esc_us[4];   /* what was written */
    float bat_gain;
    uint16_t bat_gain_q14; /* bat_gain for the integer mixer path (16384 = 1) */

    uint32_t sensors_present, sensors_enabled, sensors_health;
    fc_led_state_t led_state;
    bool led_on;
    uint16_t led_ms;      /* LED pattern time, 0..STATUS_LED_CYCLE_MS (status/status.h) */
    uint8_t mag_phase;    /* ticks since the last magnetometer read */
    /* the slow work's phases and periods, in fc_tick_start's order (it walks them in a row) */
    uint8_t acc_phase;    /* ticks since the last accelerometer correction */
    uint8_t bat_phase;    /* ticks since the last battery update */
    uint8_t safe_phase;   /* ticks since the last safety step (fc_safety.c) */
    uint32_t acc_dt_us;   /* since the last accelerometer correction */
    uint32_t bat_dt_us;   /* since the last battery update (integers: no float addition a tick) */
    uint32_t safe_dt_us;  /* since the last safety step */
    param_load_t param_load;

    fc_event_t events[FC_EVENT_QUEUE];
    uint8_t ev_head, ev_count;
    uint16_t ev_dropped;
} fc_t;

/* A ground-station procedure outside the core that holds arming while it runs and, while
 * disarmed, may drive the motors behind its own guards (motor test, ESC calibration:
 * flight/motor_test.h). The entry point connects it (loop.c); without it nothing holds arming
 * and a disarmed vehicle always gets the stop pulse. */
typedef struct {
    bool (*busy)(void);
    /* Disarmed, every tick: may overwrite the stop pulses; true when it did. */
    bool (*motor_output)(uint16_t esc_us[4], uint32_t now_us);
} fc_setup_hooks_t;
void fc_setup_hooks(const fc_setup_hooks_t *hooks);

void fc_init(uint32_t now_us);
/* One tick in two parts: the start (tick timing, which slow work this tick carries, the IMU
 * read put on the bus) and the core (receiver, estimate, arming, control, ESCs, status).
 * fc_tick_start() is true when this tick carries slow work (accelerometer correction, battery,
 * safety checks): the link's periodic messages should then wait a tick. */
bool fc_tick_start(uint32_t now_us);
void fc_tick_core(uint32_t now_us);
/* Called by the entry point after each tick with the busy time and frames elapsed. */
void fc_loop_record(uint16_t busy_ticks, uint8_t frames);
/* Telemetry's float forms of the loop's integers, converted when read (the loop keeps none):
 * the gyro in rad/s (body FRD, bias removed), the accelerometer in m/s^2 (trimmed) and the
 * mean busy time in timer ticks. */
void fc_gyro_rads(float out[3]);
void fc_acc_mps2(float out[3]);
float fc_busy_mean(void);
const fc_t *fc_state(void);
/* The magnetometer, for the calibration protocol (telemetry/mav_magcal.c). */
compass_t *fc_compass(void);

/* Commands (ground station). */
/* param2: MAV_CMD_COMPONENT_ARM_DISARM's; ARM_FORCE_CODE forces a disarm in flight. */
arm_result_t fc_arm_request(bool arm, float param2, uint32_t now_us);
/* Restarts the start-up gyro calibration; refused (false) while armed. */
bool fc_gyro_calibrate(uint32_t now_us);
/* Starts a calibration that, besides the gyro bias, trims the accelerometer so the board's
 * present attitude reads level (the board must sit level and still); refused while armed. */
bool fc_level_calibrate(uint32_t now_us);
/* A stick channel's receiver width after the endpoint/centre calibration and reversal (RC_*
 * parameters), what setpoints and the arming checks use; 0 before the first pulse. */
uint16_t fc_rc_us(uint8_t ch);

/* Offboard (see flight/offboard.h): entering FC_MODE_OFFBOARD needs the vehicle
 * armed and the request from MAV_GCS_SYSID (when set); the sender becomes the owner, and while
 * it flies nobody else may enter. Leaving is always allowed. A setpoint is taken only while
 * armed, in offboard mode and from the owner. */
typedef enum {
    FC_MODE_OK = 0,
    FC_MODE_REFUSED_DISARMED = 1,
    FC_MODE_REFUSED_NOT_GCS = 2,
    FC_MODE_REFUSED_OWNED = 3,
    FC_MODE_REFUSED_FAILSAFE = 4 /* receiver failsafe engaged, or no receiver (OFFB_RC_LOSS 0) */
} fc_mode_result_t;
fc_mode_result_t fc_set_mode(fc_mode_t mode, uint8_t sysid, uint32_t now_us);
offb_result_t fc_offboard_setpoint(const float q[4], const float rates[3], float thrust,
                                   uint8_t type_mask, uint8_t sysid, uint32_t now_us);
/* A HEARTBEAT from a peer (the offboard owner's keeps offboard alive). */
void fc_gcs_heartbeat(uint8_t sysid, uint32_t now_us);

/* The event queue (status/events.c): full, an event is dropped and counted (ev_dropped). */
bool fc_event_pop(fc_event_t *out);
void fc_event_push(uint8_t code, uint8_t arg);

#endif
