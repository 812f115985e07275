/* units.h - constants shared by the flight modules (C99 has no M_PI). */
#ifndef UNITS_H
#define UNITS_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#define UNITS_PI 3.14159265358979f
#define UNITS_DEG2RAD (UNITS_PI / 180.0f)
#define UNITS_RAD2DEG (180.0f / UNITS_PI)
#define UNITS_G 9.80665f

/* IEEE-754 tests on the bits: on the AVR a float comparison is a library call of ~60 cycles,
 * these are a few instructions. */
static inline uint32_t units_bits(float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof(u));
    return u;
}

/* Neither infinite nor NaN. */
static inline bool units_finite(float v)
{
    return (units_bits(v) & 0x7F800000u) != 0x7F800000u;
}

/* |v| > lim for finite v and lim >= 0: non-negative floats order like their bit patterns. */
static inline bool units_abs_above(float v, float lim)
{
    return (units_bits(v) & 0x7FFFFFFFu) > units_bits(lim);
}

/* Angle into [-pi, pi]. (Internal header, not part of the SIL's cdef: inline is fine here.) */
static inline float units_wrap_pi(float a)
{
    if (!units_abs_above(a, UNITS_PI)) {
        return a; /* the usual case, decided without a float comparison (NaN goes on) */
    }
    while (a > UNITS_PI) {
        a -= 2.0f * UNITS_PI;
    }
    while (a < -UNITS_PI) {
        a += 2.0f * UNITS_PI;
    }
    return a;
}

/* sin and cos of one angle together. For |x| < 1 rad (every attitude a multirotor flies)
 * polynomials of degree 7 and 8, least-squares fitted for the smallest largest error on
 * [-1, 1], are as exact as float arithmetic allows (largest error 8.5e-8 and 7.9e-8, measured
 * in float32; the Taylor series to x^9 / x^10 gave 1.0e-7 / 8.6e-8 with two multiplications
 * and two additions more, ~500 AVR cycles), exact at 0; beyond, the library. The attitude
 * filter needs both of roll and of pitch every tick. */
static inline void units_sincos(float x, float *s, float *c)
{
    if (x > -1.0f && x < 1.0f) {
        float x2 = x * x;
        float ps = 0.00832979753613472f + x2 * -0.0001928378624143079f;
        ps = -0.16666598618030548f + x2 * ps;
        *s = x * (1.0f + x2 * ps);
        float pc = -0.0013883339706808329f + x2 * 2.4138244043570012e-05f;
        pc = 0.041666481643915176f + x2 * pc;
        pc = -0.4999999701976776f + x2 * pc;
        *c = 1.0f + x2 * pc;
    } else {
        *s = sinf(x);
        *c = cosf(x);
    }
}

#endif
