/* motor_test.h - the two ways a disarmed vehicle may drive its motors (pure C, time in).
 *
 * Everywhere else a disarmed vehicle gets 1000 us. The exceptions live here, behind guards that
 * are checked when they start and again every tick:
 *  - motor test (MAVLink DO_MOTOR_TEST): one motor, or several in sequence, at a bounded throttle
 *    for a bounded time;
 *  - ESC throttle-range calibration: a request, then a confirmation carrying the number the
 *    request's acknowledgement gave (so only a ground station that heard the request can confirm),
 *    then the high pulse until the user says the ESCs have beeped (or ESC_CAL_HIGH_US passes),
 *    then the low pulse.
 * Both stop -- back to 1000 us -- on the deadline, on a lost ground-station link, on any arming
 * attempt and when the receiver's throttle is raised. mtest_output() re-checks the deadline
 * itself, so a stalled update cannot hold a pulse.
 */
#ifndef MOTOR_TEST_H
#define MOTOR_TEST_H

#include <stdbool.h>
#include <stdint.h>

enum {
    MTEST_MOTORS = 4,
    MTEST_OFF_US = 1000,
    MTEST_MAX_TIME_S = 30,                 /* longest accepted timeout per motor */
    MTEST_ESC_CONFIRM_US = 15000000,       /* confirmation window after the request */
    MTEST_ESC_HIGH_US = 30000000,          /* longest high phase, then the low pulse */
    MTEST_ESC_LOW_US = 4000000             /* low pulse for the ESCs to store the range */
};

typedef enum {
    MTEST_IDLE = 0,
    MTEST_RUN = 1,         /* motor test */
    MTEST_ESC_PENDING = 2, /* ESC calibration asked for, waiting for the confirmation */
    MTEST_ESC_HIGH = 3,
    MTEST_ESC_LOW = 4
} mtest_phase_t;

typedef enum {
    MTEST_OK = 0,
    MTEST_ERR_ARMED = 1,     /* armed or arming */
    MTEST_ERR_MOTOR = 2,     /* motor number or count out of range */
    MTEST_ERR_TYPE = 3,      /* throttle type not supported (pilot pass-through) */
    MTEST_ERR_THROTTLE = 4,  /* throttle above MOT_TEST_MAX or below 0 */
    MTEST_ERR_TIME = 5,      /* timeout <= 0 or above MTEST_MAX_TIME_S */
    MTEST_ERR_LINK = 6,      /* no ground-station heartbeat */
    MTEST_ERR_RC = 7,        /* receiver throttle not low */
    MTEST_ERR_BUSY = 8,      /* the other procedure is running */
    MTEST_ERR_CONFIRM = 9    /* no pending request, wrong number or window passed */
} mtest_result_t;

typedef enum {
    MTEST_END_NONE = 0,
    MTEST_END_DONE = 1,      /* ran its course */
    MTEST_END_LINK = 2,
    MTEST_END_ARMING = 3,
    MTEST_END_RC = 4,
    MTEST_END_ABORT = 5,     /* asked to stop */
    MTEST_END_CONFIRM = 6    /* ESC calibration never confirmed */
} mtest_end_t;

/* What the guards look at, from the flight core and the link. */
typedef struct {
    bool disarmed;      /* disarmed and no arming gesture in progress */
    bool throttle_low;  /* the (mapped) receiver throttle is low, or there is no receiver */
    bool link_ok;       /* a ground-station heartbeat was heard recently */
} mtest_guard_t;

typedef struct {
    mtest_phase_t phase;
    uint8_t motor;        /* 0-based motor running now */
    uint8_t last;         /* last motor of the sequence */
    uint16_t pulse_us;
    uint32_t step_us;     /* time per motor */
    uint32_t until_us;    /* end of the present step or phase */
    uint16_t nonce;       /* ESC calibration confirmation number */
    uint8_t end;          /* mtest_end_t of the last stop */
} mtest_t;

void mtest_init(mtest_t *m);
bool mtest_active(const mtest_t *m);
/* DO_MOTOR_TEST in whole numbers (the caller converts MAVLink's floats; MTEST_BAD for one
 * that is not a whole number): motor 1-based, type 0 percent / 1 PWM / 2 pilot, pulse_us (the
 * percent already turned into a pulse), time_us per motor (0 = out of range), count (0 or 1:
 * one motor), top_us the MOT_TEST_MAX ceiling as a pulse. */
enum { MTEST_BAD = -32768 };
mtest_result_t mtest_start(mtest_t *m, const mtest_guard_t *g, int16_t motor, int16_t type,
                           int16_t pulse_us, uint32_t time_us, int16_t count, int16_t top_us,
                           uint32_t now_us);
/* ESC calibration request; *nonce is the confirmation number to give to the ground station. */
mtest_result_t mtest_esc_request(mtest_t *m, const mtest_guard_t *g, uint32_t now_us,
                                 uint16_t *nonce);
/* With the request's number: pending -> high pulse (high_us); high -> low pulse. Any other
 * number while pending or running stops the procedure (-1 is the ground station's abort). */
mtest_result_t mtest_esc_confirm(mtest_t *m, const mtest_guard_t *g, int32_t nonce,
                                 uint16_t high_us, uint32_t now_us);
void mtest_stop(mtest_t *m, mtest_end_t why);
/* Per tick: guards and deadlines. Returns the reason when this call ended the procedure. */
mtest_end_t mtest_update(mtest_t *m, const mtest_guard_t *g, uint32_t now_us);
/* The pulses of an active procedure (others at 1000 us); false (esc untouched) when idle. */
bool mtest_output(const mtest_t *m, uint32_t now_us, uint16_t esc[MTEST_MOTORS]);

#endif
