/* units.h - constants shared by the flight modules (C99 has no M_PI). */
#ifndef UNITS_H
#define UNITS_H

#define UNITS_PI 3.14159265358979f
#define UNITS_DEG2RAD (UNITS_PI / 180.0f)
#define UNITS_RAD2DEG (180.0f / UNITS_PI)
#define UNITS_G 9.80665f

#endif
