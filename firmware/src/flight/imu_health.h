/* imu_health.h - does the IMU give data a flight controller can fly on?
 *
 * Pure C, time passed in. Every tick the flight core hands over the outcome of the IMU read and,
 * when the bus delivered, the raw 14 bytes (ACCEL_XOUT_H..GYRO_ZOUT_L). A sample is usable when
 * the bus delivered it and it is plausible: not the same 14 bytes as the sample before (a
 * working MPU's noise never repeats all of them), not all zero (a chip that reset), not all ones
 * (a bus floating high) and not saturated on every axis.
 *
 * Level: OK; DEGRADED when at least IMU_FAIL_RATE of the last IMUH_WINDOW reads were unusable
 * (usable samples still arrive: the vehicle can fly on them); LOST when no usable sample came
 * for IMU_LOST_TIME. The cause says why (bus, frozen, implausible). A fault is latched: it is
 * cleared only by imuh_rearm() (after the flight core re-initialised the chip on the ground) and
 * then IMUH_CLEAR_GOOD usable samples in a row.
 */
#ifndef IMU_HEALTH_H
#define IMU_HEALTH_H

#include <stdbool.h>
#include <stdint.h>

typedef enum { IMUH_OK = 0, IMUH_DEGRADED = 1, IMUH_LOST = 2 } imuh_level_t;

typedef enum {
    IMUH_CAUSE_NONE = 0,
    IMUH_CAUSE_BUS = 1,         /* reads fail on the bus (NACK, timeout) */
    IMUH_CAUSE_FROZEN = 2,      /* the same 14 bytes again and again */
    IMUH_CAUSE_IMPLAUSIBLE = 3  /* all zero, all ones or saturated on every axis */
} imuh_cause_t;

enum {
    IMUH_SAMPLE_LEN = 14,
    IMUH_WINDOW = 32,       /* reads in the failure-rate window: 128 ms at 250 Hz */
    IMUH_CLEAR_GOOD = 250,  /* usable samples in a row (1 s) that clear a re-armed fault */
    IMUH_TICK_US = 4000     /* the gap of a first sample */
};

typedef struct {
    uint32_t history;       /* last IMUH_WINDOW reads, bit set = unusable (bit 0 newest) */
    uint8_t bad_in_window;  /* bits set in history */
    uint8_t last[IMUH_SAMPLE_LEN];
    bool have_last;
    bool have_good;
    uint32_t last_good_us;  /* when the last usable sample arrived */
    uint32_t gap_us;        /* time since the usable sample before this one (valid if usable) */
    imuh_cause_t last_cause;/* why the latest unusable read was unusable */
    imuh_level_t level;     /* now */
    imuh_cause_t cause;     /* of the latched fault */
    bool fault;             /* latched: DEGRADED or LOST was reached */
    bool rearmed;           /* the chip was re-initialised: good data may clear the fault */
    uint16_t good_run;      /* usable samples in a row */
    uint16_t frozen;        /* frozen samples seen (tests) */
} imuh_t;

void imuh_init(imuh_t *h, uint32_t now_us);
/* One read: read_ok = the bus delivered raw (14 bytes; ignored otherwise). fail_limit is the
 * number of unusable reads in the window that makes DEGRADED (imuh_fail_limit), lost_us the time
 * without a usable sample that makes LOST. Integer work only: it runs every tick on the AVR.
 * Returns true when this sample is usable; then h->gap_us is the time since the previous usable
 * one (what the attitude must integrate over). */
bool imuh_update(imuh_t *h, bool read_ok, const uint8_t *raw, uint32_t now_us, uint8_t fail_limit,
                 uint32_t lost_us);
/* IMU_FAIL_RATE as a count of the window, rounded up (0.25 -> 8 of 32), at least 1. */
uint8_t imuh_fail_limit(float fail_rate);
/* The chip has been re-initialised: from now on IMUH_CLEAR_GOOD usable samples in a row clear
 * the latched fault (they are also what a re-initialisation must produce). */
void imuh_rearm(imuh_t *h, uint32_t now_us);
/* Failure rate of the window in percent (for the text). */
uint8_t imuh_fail_percent(const imuh_t *h);

#endif
