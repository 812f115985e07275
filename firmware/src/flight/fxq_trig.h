/* fxq_trig.h - atan2 and square root in integers, for the slow estimator steps (accelerometer
 * correction): avr-libc's atan2f is ~2,500 AVR cycles and sqrtf ~1,500, these ~500 and ~300. */
#ifndef FXQ_TRIG_H
#define FXQ_TRIG_H

#include <stdint.h>

/* atan2(y, x) in rad Q26 for |x|, |y| < 2^30 (any common scale: both are shifted down to 16
 * bits); largest error 4e-5 rad (polynomial 2.7e-5, the Q15 ratio); atan2(0, 0) = 0. */
int32_t fxq_atan2(int32_t y, int32_t x);
/* sqrt(n) rounded to nearest. */
uint16_t fxq_isqrt(uint32_t n);

#endif
