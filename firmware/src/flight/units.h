/* units.h - constants shared by the flight modules (C99 has no M_PI). */
#ifndef UNITS_H
#define UNITS_H

#include <math.h>

#define UNITS_PI 3.14159265358979f
#define UNITS_DEG2RAD (UNITS_PI / 180.0f)
#define UNITS_RAD2DEG (180.0f / UNITS_PI)
#define UNITS_G 9.80665f

/* Angle into [-pi, pi]. (Internal header, not part of the SIL's cdef: inline is fine here.) */
static inline float units_wrap_pi(float a)
{
    while (a > UNITS_PI) {
        a -= 2.0f * UNITS_PI;
    }
    while (a < -UNITS_PI) {
        a += 2.0f * UNITS_PI;
    }
    return a;
}

/* sin and cos of one angle together. For |x| < 1 rad (every attitude a multirotor flies) a
 * Taylor polynomial to x^9 / x^10 is exact to float precision (error < 3e-8) and costs about a
 * third of two avr-libc calls, which reduce the range and evaluate a longer series each;
 * beyond, the library. The attitude filter needs both of roll and of pitch every tick. */
static inline void units_sincos(float x, float *s, float *c)
{
    if (x > -1.0f && x < 1.0f) {
        float x2 = x * x;
        float ps = -1.0f / 5040.0f + x2 * (1.0f / 362880.0f);
        ps = 1.0f / 120.0f + x2 * ps;
        ps = -1.0f / 6.0f + x2 * ps;
        *s = x * (1.0f + x2 * ps);
        float pc = 1.0f / 40320.0f - x2 * (1.0f / 3628800.0f);
        pc = -1.0f / 720.0f + x2 * pc;
        pc = 1.0f / 24.0f + x2 * pc;
        pc = -0.5f + x2 * pc;
        *c = 1.0f + x2 * pc;
    } else {
        *s = sinf(x);
        *c = cosf(x);
    }
}

#endif
