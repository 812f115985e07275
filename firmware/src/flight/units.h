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

/* v > 0 for v not NaN (the configuration's and the failsafe's timers): the bits as a signed
 * integer order like the float, -0 included. */
static inline bool units_pos(float v)
{
    return (int32_t)units_bits(v) > 0;
}

/* |v| > lim for finite v and lim >= 0: non-negative floats order like their bit patterns. */
static inline bool units_abs_above(float v, float lim)
{
    return (units_bits(v) & 0x7FFFFFFFu) > units_bits(lim);
}

/* v limited to [lo, hi] (lo when v < lo, else hi when v > hi; NaN passes), out of line
 * (flight/fxq.c): one copy for the float clamps of the slow flight code. */
float units_clampf(float v, float lo, float hi);

/* Angle into [-pi, pi] (flight/fxq.c; out of line: its callers are parameter-time or
 * command-time code, where the call costs nothing that matters and a copy costs flash). */
float units_wrap_pi(float a);

#endif
