/* imu_scale.h - MPU counts -> body-frame rates, in integers (the axis map of
 * docs/conventions.md: sensor FLU -> body FRD). */
#ifndef IMU_SCALE_H
#define IMU_SCALE_H

#include <stdint.h>

enum {
    IMUS_RATE_Q = 20, /* rad/s * 2^20, the rate PIDs' format (flight/pid.h) */
    /* rad/s Q20 per count at +-500 deg/s (65.5 LSB per deg/s), times 2^7: 279.3986 * 128 */
    IMUS_GYRO_K_Q7 = 35763
};

/* Gyro counts (sensor axes) -> body FRD rad/s Q20, minus bias (rad/s Q20): one 16 x 16 bit
 * multiplication per axis instead of a conversion, a multiplication and a subtraction in float
 * (~400 AVR cycles each). */
void imus_gyro_q(const int16_t counts[3], const int32_t bias[3], int32_t out[3]);

#endif
