/* units.h - constants shared by the flight modules (C99 has no M_PI). */
#ifndef UNITS_H
#define UNITS_H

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

#endif
