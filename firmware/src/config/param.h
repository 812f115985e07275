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
    PARAM_ERR_FLIGHT_RANGE = 6,/* armed: outside the row's in-flight bounds */
    PARAM_ERR_TYPE = 7       /* the set named another type than the parameter has */
} param_result_t;

typedef enum {
    PARAM_LOAD_OK = 0,         /* every row came from EEPROM */
    PARAM_LOAD_BAD_MAGIC = 1,  /* blank: no copy was ever written */
    PARAM_LOAD_BAD_LAYOUT = 2, /* only an image of the old, index-based layout (version 1) */
    PARAM_LOAD_BAD_CRC = 3,    /* copies exist but none is intact */
    PARAM_LOAD_BAD_VALUE = 4,  /* unused since the keyed store: bad values default one by one */
    PARAM_LOAD_PARTIAL = 5     /* loaded; param_load_defaulted() rows are at their default */
} param_load_t;

typedef enum {
    PARAM_SAVE_OK = 0,
    PARAM_SAVE_UNCHANGED = 1, /* the newest copy already holds exactly this: nothing written */
    PARAM_SAVE_TOO_SOON = 2,  /* within PARAM_SAVE_MIN_GAP_US of the last write: refused */
    PARAM_SAVE_FULL = 3,      /* more rows than a copy holds */
    PARAM_SAVE_VERIFY_FAILED = 4 /* written, but the copy read back does not hold the values */
} param_save_t;

enum { PARAM_STORE_VERSION = 2, PARAM_STORE_MAGIC = 0x5350 /* "PS" */, PARAM_V1_MAGIC = 0x4D46 };
#define PARAM_SAVE_MIN_GAP_US 2000000u /* EEPROM endurance: one write per 2 s at most */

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
/* Moves the generation after values changed in place (a load). */
void param_touch(void);
/* The one way to cache what is derived from parameters (gains, limits, maps): true when the
 * values must be (re)built -- on the first call and when a parameter changed since the last
 * build -- and then counts them built. hold keeps a built cache though a parameter changed (an
 * armed tick that must not pay for a rebuild of ground-only parameters); a first build is never
 * held. A zeroed param_cache_t is an unbuilt one. */
typedef struct {
    uint16_t gen;
    bool built;
} param_cache_t;
bool param_cache_stale(param_cache_t *c, bool hold);

/* While locked (armed), PARAM_GROUND rows refuse changes and PARAM_FLIGHT_IN rows refuse values
 * outside their in-flight bounds. */
void param_set_armed_lock(bool locked);
/* The row's rule (PARAM_FL_*) and in-flight bounds (meaningful for PARAM_FL_RANGE). */
uint8_t param_flight_rule(uint16_t id);
float param_flight_min(uint16_t id);
float param_flight_max(uint16_t id);

/* EEPROM store (config/param_store.c): two copies, each a list of (hash of name and type,
 * value) records; see param_store.c. Load takes every row whose name and type the newest intact
 * copy holds with a valid value and defaults the rest; with no intact copy nothing changes. */
/* Boot: forgets the last save time (the rate limit counts within one run). */
void param_store_init(void);
param_load_t param_load(void);
uint8_t param_load_defaulted(void);
param_save_t param_save(uint32_t now_us);
/* param_save, then the newest intact copy read back record by record against the values in
 * force (what a load would give): PARAM_SAVE_VERIFY_FAILED when it does not hold them. The
 * values themselves never change here. */
param_save_t param_save_verified(uint32_t now_us);
/* Record key of a row: FNV-1a (32 bit) of the 16-byte name and the type. */
uint32_t param_key(uint16_t id);
uint16_t param_image_size(void);

uint16_t param_crc16(uint16_t crc, const uint8_t *data, uint16_t len);

#endif
