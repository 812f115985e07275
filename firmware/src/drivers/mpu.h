/* mpu.h - InvenSense MPU6050 / MPU9250 (+ AK8963 magnetometer) over hal I2C.
 *
 * Raw values are in the sensor's own axes (see docs/conventions.md); the flight core maps them to
 * the body frame. Every bus call is bounded; failures are counted and reported, never waited on.
 */
#ifndef MPU_H
#define MPU_H

#include <stdbool.h>
#include <stdint.h>

enum {
    MPU_ADDR = 0x68,
    MPU_AK8963_ADDR = 0x0C,
    MPU_WHOAMI_6050 = 0x68,
    MPU_WHOAMI_9250 = 0x71,
    MPU_WHOAMI_9255 = 0x73,
    MPU_AK8963_WIA = 0x48,
    MPU_UNHEALTHY_AFTER = 10 /* consecutive failed reads before the sensor is called unhealthy */
};

typedef enum { MPU_KIND_NONE = 0, MPU_KIND_6050 = 1, MPU_KIND_9250 = 2 } mpu_kind_t;

typedef enum {
    MPU_OK = 0,
    MPU_ERR_ABSENT = 1,     /* no answer at 0x68 */
    MPU_ERR_WHOAMI = 2,     /* answered with an unknown identity */
    MPU_ERR_BUS = 3,        /* NACK or timeout during configuration */
    MPU_ERR_MAG = 4,        /* MPU9250 found but its AK8963 did not come up (IMU still usable) */
    MPU_IN_PROGRESS = 5     /* mpu_setup_step: call again after the wait */
} mpu_status_t;

/* The AK8963's stages follow the MPU's, each after a 1 ms wait: none of them busy-waits, so a
 * re-initialisation in the loop never holds a tick. */
enum {
    MPU_SETUP_RESET = 0,
    MPU_SETUP_CONFIGURE = 1,
    MPU_SETUP_MAG_RESET = 2,
    MPU_SETUP_MAG_FUSE = 3,
    MPU_SETUP_MAG_ASA = 4,
    MPU_SETUP_MAG_MODE = 5,
    MPU_SETUP_MAG_CHECK = 6
};

typedef struct {
    mpu_kind_t kind;
    uint8_t whoami;
    bool mag_present;
    float mag_asa[3];      /* factory sensitivity adjustment factors */
    int16_t accel[3];      /* raw counts, sensor axes */
    int16_t gyro[3];
    int16_t temp;
    int16_t mag[3];        /* raw counts, AK8963 axes, before ASA */
    bool mag_fresh;        /* set by a read that got new magnetometer data */
    bool healthy;
    uint8_t consecutive_errors;
    uint32_t reads;
    uint32_t errors;       /* failed bus transactions of any kind */
    uint8_t mag_errors;    /* failed magnetometer transfers, saturating (status: any at all) */
    uint16_t mag_overflows;/* AK8963 HOFL: field beyond range, sample dropped (tests) */
    uint8_t xfer[14];      /* bus buffer of a started read */
    uint8_t pending;       /* MPU_PENDING_* of the started read, 0 if none */
    uint8_t setup_stage;   /* MPU_SETUP_* of a staged (re-)initialisation */
    uint16_t reinits;      /* re-initialisations started after a fault */
} mpu_t;

enum { MPU_PENDING_NONE = 0, MPU_PENDING_IMU = 1, MPU_PENDING_MAG = 2 };

/* Detects and configures: +-500 deg/s, +-8 g, DLPF ~42 Hz, 1 kHz internal; AK8963 16-bit
 * continuous 100 Hz through the bypass. */
mpu_status_t mpu_init(mpu_t *m);
/* The same configuration in stages for a running loop: mpu_reinit_begin() recovers the bus and
 * keeps the counters; then mpu_setup_step() until it stops answering MPU_IN_PROGRESS, waiting
 * *wait_us between calls (the chip reset needs 100 ms). The AK8963 part blocks ~4 ms. */
void mpu_reinit_begin(mpu_t *m);
mpu_status_t mpu_setup_step(mpu_t *m, uint32_t *wait_us);
/* 14-byte burst read of accel, temperature, gyro. False on a bus failure (old values kept). */
bool mpu_read(mpu_t *m);
/* Reads the AK8963 when it has data ready. False on a bus failure. */
bool mpu_read_mag(mpu_t *m);
/* The same two reads split so the loop can compute while the bus works: start, do other
 * work, then finish (which waits, bounded, for the transfer). One read at a time. */
bool mpu_read_start(mpu_t *m);
bool mpu_read_finish(mpu_t *m);
bool mpu_read_mag_start(mpu_t *m);
bool mpu_read_mag_finish(mpu_t *m);

#endif
