/* imu_scale.c - MPU counts -> body-frame rates in integers (sensors/imu_scale.h). */
#include "sensors/imu_scale.h"

/* counts * K / 2^7 with K < 2^16: |counts| <= 2^15, the product below 2^31. The division is a
 * floor (below 1e-6 rad/s), taken as floor(x / 2^8) * 2 plus bit 7 of x: the same value
 * (x = 2^8 q + r, 0 <= r < 2^8), a byte move and one doubling where a 32-bit shift by 7 is a
 * seven-step loop on the AVR. */
static int32_t imus_scale(int16_t c)
{
    int32_t x = (int32_t)c * (int32_t)(uint16_t)IMUS_GYRO_K_Q7;
    return (x >> 8) * 2 + (int32_t)((uint8_t)x >> 7);
}

void imus_gyro_q(const int16_t counts[3], const int32_t bias[3], int32_t out[3])
{
    for (uint8_t i = 0; i < 3u; i++) {
        int32_t v = imus_scale(counts[i]);
        /* FLU -> FRD: y and z flip (after scaling: -(-32768) does not fit an int16) */
        out[i] = ((i == 0u) ? v : -v) - bias[i];
    }
}
