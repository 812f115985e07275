/* param.h - parameters: validated values, names for the ground station, EEPROM image. */
#ifndef PARAM_H
#define PARAM_H

#include <stdbool.h>
#include <stdint.h>

#include "config/param_list.h"

enum { PARAM_T_FLOAT = 0, PARAM_T_INT = 1 };
/* What a row allows while armed (param_list.h's last column expands to rule, lo, hi). */
enum { PARAM_FL_ANY = 0, PARAM_FL_GROUND = 1, PARAM_FL_RANGE = 2 };
#define PARAM_FLIGHT PARAM_FL_ANY, 0.0f, 0.0f
#define PARAM_GROUND PARAM_FL_GROUND, 0.0f, 0.0f
#define PARAM_FLIGHT_IN(lo, hi) PARAM_FL_RANGE, lo, hi
enum { PARAM_NAME_LEN = 16 };

typedef enum {
#define PARAM_ENUM_ENTRY(id, type, def, lo, hi, rule) P_##id,
    PARAM_LIST(PARAM_ENUM_ENTRY)
#undef PARAM_ENUM_ENTRY
    PARAM_COUNT
} param_id_t;

typedef enum {
    PARAM_OK = 0,
    PARAM_ERR_UNKNOWN = 1,   /* no such index or name */
    PARAM_ERR_NOT_FINITE = 2,/* NaN or infinity */
    PARAM_ERR_RANGE = 3,     /* outside [min, max] */
    PARAM_ERR_NOT_INT = 4,   /* integer parameter given a fraction */
    PARAM_ERR_ARMED = 5,     /* ground-only row while armed */
    PARAM_ERR_FLIGHT_RANGE = 6 /* armed: outside the row's in-flight bounds */
} param_result_t;

typedef enum {
    PARAM_LOAD_OK = 0,
    PARAM_LOAD_BAD_MAGIC = 1,
    PARAM_LOAD_BAD_LAYOUT = 2, /* version or table hash differs: written by other firmware */
    PARAM_LOAD_BAD_CRC = 3,
    PARAM_LOAD_BAD_VALUE = 4   /* a stored value fails validation */
} param_load_t;

enum { PARAM_EEPROM_ADDR = 0, PARAM_LAYOUT_VERSION = 1, PARAM_MAGIC = 0x4D46 /* "MF" */ };

/* Current values, indexed by param_id_t. Read directly in the loop; written only by param_set. */
extern float param_values[PARAM_COUNT];

void param_init_defaults(void);
param_result_t param_set(uint16_t id, float value);
/* Checks a value without storing it. */
param_result_t param_check(uint16_t id, float value);
/* Index of a name (up to 16 chars, NUL-terminated or exactly 16), or -1. */
int16_t param_find(const char *name);
/* Copies the name into out (16 chars, NUL-padded, plus a terminating NUL). */
void param_name(uint16_t id, char *out);
uint8_t param_type(uint16_t id);
float param_default(uint16_t id);
float param_min(uint16_t id);
float param_max(uint16_t id);
const char *param_result_str(param_result_t r);

/* Counts every change of any value (set, defaults, load): users cache what they derive from
 * parameters and recompute when it moves. */
uint16_t param_generation(void);

/* While locked (armed), PARAM_GROUND rows refuse changes and PARAM_FLIGHT_IN rows refuse values
 * outside their in-flight bounds. */
void param_set_armed_lock(bool locked);
/* The row's rule (PARAM_FL_*) and in-flight bounds (meaningful for PARAM_FL_RANGE). */
uint8_t param_flight_rule(uint16_t id);
float param_flight_min(uint16_t id);
float param_flight_max(uint16_t id);

/* EEPROM image: magic, layout version, count, table hash, values, CRC16. */
param_load_t param_load(void);
void param_save(void);
uint16_t param_image_size(void);

uint16_t param_crc16(uint16_t crc, const uint8_t *data, uint16_t len);

#endif
