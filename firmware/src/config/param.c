/* param.c - parameter table and validation (the EEPROM store is config/param_store.c). */
#include "config/param.h"

#include <math.h>
#include <string.h>

#include "hal/hal.h"
#include "hal/hal_rom.h"

typedef struct {
    char name[PARAM_NAME_LEN]; /* not NUL-terminated when exactly 16 characters */
    uint8_t type;
    float def, lo, hi;
    uint8_t rule;              /* PARAM_FL_*: what may change while armed */
    float flo, fhi;            /* in-flight bounds of a PARAM_FL_RANGE row */
} param_def_t;

/* The table lives in flash on the AVR: names alone would cost ~800 B of SRAM. */
static const param_def_t param_defs[PARAM_COUNT] HAL_ROM = {
#define PARAM_DEF_ENTRY(id, type, def, lo, hi, rule) {#id, type, def, lo, hi, rule},
    PARAM_LIST(PARAM_DEF_ENTRY)
#undef PARAM_DEF_ENTRY
};

float param_values[PARAM_COUNT];
static bool param_locked;
static uint16_t param_gen;

uint16_t param_generation(void)
{
    return param_gen;
}

void param_touch(void)
{
    param_gen++;
}

bool param_cache_stale(param_cache_t *c, bool hold)
{
    if (c->built && (c->gen == param_gen || hold)) {
        return false;
    }
    c->gen = param_gen;
    c->built = true;
    return true;
}

static void param_def(uint16_t id, param_def_t *out)
{
    hal_rom_read(out, &param_defs[id], sizeof(*out));
}

void param_init_defaults(void)
{
    for (uint16_t i = 0; i < PARAM_COUNT; i++) {
        param_values[i] = param_default(i);
    }
    param_gen++;
}

param_result_t param_check(uint16_t id, float value)
{
    if (id >= PARAM_COUNT) {
        return PARAM_ERR_UNKNOWN;
    }
    if (!isfinite(value)) {
        return PARAM_ERR_NOT_FINITE;
    }
    param_def_t d;
    param_def(id, &d);
    if (value < d.lo || value > d.hi) {
        return PARAM_ERR_RANGE;
    }
    if (d.type == PARAM_T_INT && value != floorf(value)) {
        return PARAM_ERR_NOT_INT;
    }
    if (param_locked && value != param_values[id]) {
        if (d.rule == PARAM_FL_GROUND) {
            return PARAM_ERR_ARMED;
        }
        if (d.rule == PARAM_FL_RANGE && (value < d.flo || value > d.fhi)) {
            return PARAM_ERR_FLIGHT_RANGE;
        }
    }
    return PARAM_OK;
}

param_result_t param_set(uint16_t id, float value)
{
    param_result_t r = param_check(id, value);
    if (r == PARAM_OK) {
        param_values[id] = value;
        param_gen++;
    }
    return r;
}

int16_t param_find(const char *name)
{
    for (uint16_t i = 0; i < PARAM_COUNT; i++) {
        char n[PARAM_NAME_LEN + 1];
        param_name(i, n);
        if (strncmp(n, name, PARAM_NAME_LEN) == 0) {
            return (int16_t)i;
        }
    }
    return -1;
}

void param_name(uint16_t id, char *out)
{
    memset(out, 0, PARAM_NAME_LEN + 1);
    if (id < PARAM_COUNT) {
        hal_rom_read(out, param_defs[id].name, PARAM_NAME_LEN);
    }
}

/* Copies the table entry of id; false for an unknown id (the accessors then answer 0). */
static bool param_def_of(uint16_t id, param_def_t *d)
{
    if (id >= PARAM_COUNT) {
        return false;
    }
    param_def(id, d);
    return true;
}

uint8_t param_type(uint16_t id)
{
    param_def_t d;
    return param_def_of(id, &d) ? d.type : (uint8_t)PARAM_T_FLOAT;
}

float param_default(uint16_t id)
{
    param_def_t d;
    return param_def_of(id, &d) ? d.def : 0.0f;
}

float param_min(uint16_t id)
{
    param_def_t d;
    return param_def_of(id, &d) ? d.lo : 0.0f;
}

float param_max(uint16_t id)
{
    param_def_t d;
    return param_def_of(id, &d) ? d.hi : 0.0f;
}

uint8_t param_flight_rule(uint16_t id)
{
    param_def_t d;
    return param_def_of(id, &d) ? d.rule : (uint8_t)PARAM_FL_GROUND;
}

float param_flight_min(uint16_t id)
{
    param_def_t d;
    return param_def_of(id, &d) ? d.flo : 0.0f;
}

float param_flight_max(uint16_t id)
{
    param_def_t d;
    return param_def_of(id, &d) ? d.fhi : 0.0f;
}

const char *param_result_str(param_result_t r)
{
    switch (r) {
    case PARAM_OK:
        return "ok";
    case PARAM_ERR_UNKNOWN:
        return "unknown parameter";
    case PARAM_ERR_NOT_FINITE:
        return "not a finite number";
    case PARAM_ERR_RANGE:
        return "out of range";
    case PARAM_ERR_NOT_INT:
        return "not an integer";
    case PARAM_ERR_ARMED:
        return "only while disarmed";
    case PARAM_ERR_TYPE:
        return "param_type does not match";
    case PARAM_ERR_FLIGHT_RANGE:
        return "outside the in-flight bounds";
    }
    return "?";
}

void param_set_armed_lock(bool locked)
{
    param_locked = locked;
}

/* CRC-16/CCITT-FALSE, bitwise: small code, and it runs only at load and save. */
uint16_t param_crc16(uint16_t crc, const uint8_t *data, uint16_t len)
{
    while (len--) {
        crc ^= (uint16_t)((uint16_t)*data++ << 8);
        for (uint8_t b = 0; b < 8; b++) {
            crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
        }
    }
    return crc;
}
