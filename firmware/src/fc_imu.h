/* fc_imu.h - IMU health inside the flight core (fc_imu.c); called from the tick only. */
#ifndef FC_IMU_H
#define FC_IMU_H

#include <stdbool.h>
#include <stdint.h>

/* What has been said about the present IMU episode (STATUSTEXT once per step). */
enum {
    FC_IMU_REPORTED_NONE = 0,
    FC_IMU_REPORTED_DEGRADED = 1, /* = IMUH_DEGRADED */
    FC_IMU_REPORTED_LOST = 2,     /* = IMUH_LOST */
    FC_IMU_REPORTED_BLIND = 3,    /* blind descent started */
    FC_IMU_REPORTED_CUT = 4       /* motors stopped */
};

/* Upper bound of the time one attitude step integrates (beyond it the IMU is lost anyway). */
enum { FC_IMU_GAP_MAX_FRAMES = 25 };
#define FC_IMU_GAP_MAX_US 100000u

/* IMU present, no latched fault, not being re-initialised: what arming and the health bits
 * ask. */
bool fc_imu_ok(void);
/* Starts this tick's read; false when no read is made (re-initialising, no chip). */
bool fc_imu_read_start(void);
/* Finishes it, runs the health check and reports; true when the sample is usable. */
bool fc_imu_read_finish(uint32_t now_us);
/* Armed, every tick: true when the motors must stop now (bus silent, or the blind descent is
 * over); starts the blind descent for frozen or implausible data. */
bool fc_imu_cut(uint32_t now_us);
/* Disarmed, every tick: re-initialises a faulted IMU in stages. */
void fc_imu_disarmed(uint32_t now_us);

/* fc.c: restart the gyro calibration (after a re-initialisation). */
void fc_calibration_start(uint32_t now_us);

#endif
