/* param.c - parameter table and validation (the EEPROM store is config/param_store.c). */
/* AVR: config/ is built with AVR_SIZE_FLAGS (avr.mk); for this file the priority allocator is
 * smaller than their Chaitin-Briggs one (measured: 18 B). */
#if defined(__AVR__)
#pragma GCC optimize("ira-algorithm=priority")
#endif
#include "config/param.h"

#include <math.h>
#include <string.h>

#include "hal/hal.h"
#include "hal/hal_rom.h"

#include <stddef.h>

/* The table lives in flash on the AVR (names alone would cost ~1 KB of SRAM), packed: names
 * back to back with their offsets, one byte for type and rule, in-flight bounds only for the
 * PARAM_FLIGHT_IN rows, and every default and bound as a 16-bit decimal code (below). Unpacked
 * (16-byte names, five floats a row) it took 4.0 KB; with floats, 2.9 KB. */

/* A decimal code: m * 8 + e for the value m / 10^e (m in -4096..4095, e in 0..4). The compiler
 * picks the smallest e whose decoding gives back exactly the float the table's literal spells:
 * m / 10^e rounds the same real number the literal does (one correctly rounded division of two
 * exact floats), so no value moves by a bit. A literal with no such code stops the build
 * (param_code_check). Decoding costs an integer-to-float conversion, and a division for a
 * fraction; it runs only on sets, loads and defaults, never in the loop. */
#define PARAM_P10(e) \
    ((e) == 0 ? 1.0f : (e) == 1 ? 10.0f : (e) == 2 ? 100.0f : (e) == 3 ? 1000.0f : 10000.0f)
#define PARAM_RND(x) ((int32_t)((x) < 0.0f ? (x) - 0.5f : (x) + 0.5f))
#define PARAM_FITS(x, e) \
    (PARAM_RND((x) * PARAM_P10(e)) >= -4096 && PARAM_RND((x) * PARAM_P10(e)) <= 4095 && \
     (float)PARAM_RND((x) * PARAM_P10(e)) / PARAM_P10(e) == (x))
#define PARAM_EXP(x) \
    (PARAM_FITS(x, 0) ? 0 : PARAM_FITS(x, 1) ? 1 : PARAM_FITS(x, 2) ? 2 : PARAM_FITS(x, 3) ? 3 \
     : PARAM_FITS(x, 4) ? 4 : 7)
#define PARAM_CODE(x) ((uint16_t)(PARAM_RND((x) * PARAM_P10(PARAM_EXP(x))) * 8 + PARAM_EXP(x)))

typedef struct {
    uint8_t kind; /* type | rule << 2 */
    uint16_t def, lo, hi; /* decimal codes */
} param_def_t;

/* The row's last column arrives expanded (param.h): rule, in-flight low, in-flight high. */
#define PARAM_KIND_OF(type, rule, flo, fhi) (uint8_t)((type) | ((rule) << 2))
#if defined(__AVR__)
/* AVR: a row keeps its kind and three indexes into one list of the table's distinct literals
 * (firmware/tools/param_names.py, from this same PARAM_LIST; 70 for 318 values), each coded
 * here as the rows were: 4 bytes a row and 2 a literal instead of 7 a row.
 * tests/test_avr_image.py compares every default and bound the image decodes with the native
 * build's. */
#include "param_names_packed.h"
typedef struct {
    uint8_t kind, def, lo, hi; /* indexes into param_lits */
} param_row_t;
#define PARAM_LIT_CODE(x) PARAM_CODE(x),
static const uint16_t param_lits[PARAM_LIT_COUNT] HAL_ROM = {PARAM_LITS(PARAM_LIT_CODE)};
#undef PARAM_LIT_CODE
#define PARAM_ROW_ENTRY(id, type, def, lo, hi, rule) {PARAM_KIND_OF(type, rule), PARAM_LIT_IDX_##id},
static const param_row_t param_rows[PARAM_COUNT] HAL_ROM = {PARAM_LIST(PARAM_ROW_ENTRY)};
#undef PARAM_ROW_ENTRY
#else
#define PARAM_DEF_ENTRY(id, type, def, lo, hi, rule) \
    {PARAM_KIND_OF(type, rule), PARAM_CODE(def), PARAM_CODE(lo), PARAM_CODE(hi)},
static const param_def_t param_defs[PARAM_COUNT] HAL_ROM = {PARAM_LIST(PARAM_DEF_ENTRY)};
#undef PARAM_DEF_ENTRY
#endif

/* Every literal has a code: exponent 7 (none found) anywhere divides by zero in this constant
 * initializer, which stops the build (the float comparisons rule out a negative array size). */
#define PARAM_RULE_OK(rule, flo, fhi) (PARAM_EXP(flo) != 7 && PARAM_EXP(fhi) != 7)
#define PARAM_CODE_OK(id, type, def, lo, hi, rule) \
    && PARAM_EXP(def) != 7 && PARAM_EXP(lo) != 7 && PARAM_EXP(hi) != 7 && PARAM_RULE_OK(rule)
static const uint8_t param_code_check __attribute__((unused)) =
    1 / (int)(1 PARAM_LIST(PARAM_CODE_OK));
#undef PARAM_CODE_OK

static float param_decode(uint16_t code)
{
    static const float p10[4] HAL_ROM = {10.0f, 100.0f, 1000.0f, 10000.0f};
    uint8_t e = (uint8_t)(code & 7u);
    float v = (float)(int16_t)(((int16_t)code - (int16_t)e) / 8);
    if (e != 0u) {
        float d;
        hal_rom_read(&d, &p10[e - 1u], sizeof(d));
        v /= d;
    }
    return v;
}

#if defined(__AVR__)
/* AVR: the names front-coded, 6 bits a character (1.2 KB as text, 0.56 KB so), packed by the
 * build (firmware/tools/param_names.py, from this same PARAM_LIST): the low 4 bits of a name's
 * bytes say how many leading characters it shares with the row before it, then character j of
 * the rest is bits 4 + 6j.. of the bytes, coded c - 47 ('0'..'_'), and a 0 code or the end of
 * the bytes ends it. The header's name lengths are checked against the table's own names (a
 * stale or foreign header does not build); tests/test_avr_mavlink.py compares every name the
 * image sends with the native build's. Each name's end is kept as its low byte: the names are
 * walked from the first (a name is shorter than 256 bytes, so a smaller low byte is a carry). */
#include "param_names_packed.h"
static const uint8_t param_names[] HAL_ROM = PARAM_PACKED_NAMES;
static const uint8_t param_name_at[PARAM_COUNT + 1] HAL_ROM = PARAM_PACKED_AT; /* low bytes */
#define PARAM_PACKED_OK(id, type, def, lo, hi, rule) &&PARAM_PACKED_LEN_##id == sizeof(#id) - 1u
typedef char param_packed_check[(PARAM_PACKED_COUNT == PARAM_COUNT PARAM_LIST(PARAM_PACKED_OK))
                                    ? 1 : -1];
#undef PARAM_PACKED_OK

/* One past the last byte of row id's name, which starts at at. */
static uint16_t param_name_end(uint16_t at, uint16_t id)
{
    uint8_t lo = hal_rom_byte(&param_name_at[id + 1u]);
    uint16_t end = (uint16_t)((at & 0xff00u) | lo);
    return (lo < (uint8_t)at) ? (uint16_t)(end + 256u) : end;
}

/* The first byte of row id's name, which ends at end. */
static uint16_t param_name_start(uint16_t end, uint16_t id)
{
    uint8_t lo = hal_rom_byte(&param_name_at[id]);
    uint16_t at = (uint16_t)((end & 0xff00u) | lo);
    return (lo > (uint8_t)end) ? (uint16_t)(at - 256u) : at;
}

/* The leading characters the name at at shares with the row before it. */
static uint8_t param_name_shared(uint16_t at)
{
    return (uint8_t)(hal_rom_byte(&param_names[at]) & 15u);
}

/* Character j after the shared ones of the name in [at, end), '\0' past its end. */
static char param_name_char(uint16_t at, uint16_t end, uint8_t j)
{
    uint8_t bit = (uint8_t)(4u + j * 6u); /* j < 16, a name <= 13 bytes: all in a byte */
    if ((uint8_t)(bit + 6u) > (uint8_t)((uint8_t)(end - at) * 8u)) {
        return '\0';
    }
    const uint8_t *p = &param_names[at + (bit >> 3)];
    uint16_t w = hal_rom_byte(p);
    if ((bit & 7u) > 2u) {
        w |= (uint16_t)((uint16_t)hal_rom_byte(p + 1) << 8);
    }
    uint8_t c = (uint8_t)((uint8_t)(w >> (bit & 7u)) & 63u);
    return (c != 0u) ? (char)(c + 47u) : '\0';
}
#else
/* Every name with exactly its own length: the member offsets are the names' addresses. */
typedef struct {
#define PARAM_NAME_MEMBER(id, type, def, lo, hi, rule) char n_##id[sizeof(#id)];
    PARAM_LIST(PARAM_NAME_MEMBER)
#undef PARAM_NAME_MEMBER
} param_names_t;
typedef char param_name_len_check[sizeof(param_names_t) < 65535u ? 1 : -1];

static const param_names_t param_names = {
#define PARAM_NAME_INIT(id, type, def, lo, hi, rule) #id,
    PARAM_LIST(PARAM_NAME_INIT)
#undef PARAM_NAME_INIT
};
static const uint16_t param_name_at[PARAM_COUNT + 1] = {
#define PARAM_NAME_OFS(id, type, def, lo, hi, rule) (uint16_t)offsetof(param_names_t, n_##id),
    PARAM_LIST(PARAM_NAME_OFS)
#undef PARAM_NAME_OFS
    (uint16_t)sizeof(param_names_t)};

static uint16_t param_name_end(uint16_t at, uint16_t id)
{
    (void)at;
    return param_name_at[id + 1u];
}

static uint16_t param_name_start(uint16_t end, uint16_t id)
{
    (void)end;
    return param_name_at[id];
}

/* (whole names: nothing shared) */
static uint8_t param_name_shared(uint16_t at)
{
    (void)at;
    return 0u;
}

static char param_name_char(uint16_t at, uint16_t end, uint8_t j)
{
    return (at + j < end) ? ((const char *)&param_names)[at + j] : '\0';
}
#endif

/* In-flight bounds of the PARAM_FL_RANGE rows, in table order (the other rows add nothing). */
typedef struct {
    uint16_t lo, hi; /* decimal codes */
} param_bounds_t;
typedef struct {
    float lo, hi;
} param_range_t;
#define PARAM_BOUNDS_OF(rule, flo, fhi) PARAM_BOUNDS_##rule(flo, fhi)
#define PARAM_BOUNDS_PARAM_FL_RANGE(flo, fhi) {PARAM_CODE(flo), PARAM_CODE(fhi)},
#define PARAM_BOUNDS_PARAM_FL_ANY(flo, fhi)
#define PARAM_BOUNDS_PARAM_FL_GROUND(flo, fhi)
#define PARAM_BOUNDS_ENTRY(id, type, def, lo, hi, rule) PARAM_BOUNDS_OF(rule)
static const param_bounds_t param_bounds[] HAL_ROM = {PARAM_LIST(PARAM_BOUNDS_ENTRY){0u, 0u}};
#undef PARAM_BOUNDS_ENTRY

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

/* Out of line: inlined into its callers it cost 152 B. */
static __attribute__((noinline)) void param_def(uint16_t id, param_def_t *out)
{
#if defined(__AVR__)
    const uint8_t *row = &param_rows[id].kind;
    out->kind = hal_rom_byte(row);
    uint16_t *code = &out->def;
    for (uint8_t k = 0; k < 3u; k++) {
        /* def, lo, hi: the indexes after the kind; each code little-endian */
        const uint8_t *c = (const uint8_t *)&param_lits[hal_rom_byte(row + 1 + k)];
        code[k] = (uint16_t)(hal_rom_byte(c) | (uint16_t)hal_rom_byte(c + 1) << 8);
    }
#else
    hal_rom_read(out, &param_defs[id], sizeof(*out));
#endif
}

/* Row id's kind byte alone (id < PARAM_COUNT). */
static uint8_t param_kind_at(uint16_t id)
{
#if defined(__AVR__)
    return hal_rom_byte(&param_rows[id].kind);
#else
    return param_defs[id].kind;
#endif
}

static uint8_t param_rule_of(const param_def_t *d)
{
    return (uint8_t)(d->kind >> 2);
}

/* The in-flight bounds of a PARAM_FL_RANGE row: its place among those rows. */
static param_range_t param_bounds_of(uint16_t id)
{
    uint8_t k = 0;
    for (uint16_t i = 0; i < id; i++) {
        k = (uint8_t)(k + ((param_kind_at(i) >> 2) == PARAM_FL_RANGE));
    }
    param_bounds_t b;
    hal_rom_read(&b, &param_bounds[k], sizeof(b));
    param_range_t r = {param_decode(b.lo), param_decode(b.hi)};
    return r;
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
    if (value < param_decode(d.lo) || value > param_decode(d.hi)) {
        return PARAM_ERR_RANGE;
    }
    /* In range, an int parameter's value is within +-2^24 (tests/test_fw_params.py checks the
     * table's bounds), where the round trip through int32_t is exact for whole numbers: no
     * floorf in the image. */
    if ((d.kind & 3u) == PARAM_T_INT && value != (float)(int32_t)value) {
        return PARAM_ERR_NOT_INT;
    }
    if (param_locked && value != param_values[id]) {
        uint8_t rule = param_rule_of(&d);
        if (rule == PARAM_FL_GROUND) {
            return PARAM_ERR_ARMED;
        }
        if (rule == PARAM_FL_RANGE) {
            param_range_t b = param_bounds_of(id);
            if (value < b.lo || value > b.hi) {
                return PARAM_ERR_FLIGHT_RANGE;
            }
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

/* Compares in flash, stopping at the first character that differs (most names differ in the
 * first one or two): a lookup by name costs little more than one pass over the table. m counts
 * the leading characters the row before shares with name: a row that shares more with that row
 * differs from name where it did, and is passed over unread. */
int16_t param_find(const char *name)
{
    uint16_t at = 0;
    uint8_t m = 0;
    for (uint16_t i = 0; i < PARAM_COUNT; i++) {
        uint16_t end = param_name_end(at, i);
        uint8_t k = param_name_shared(at);
        if (k <= m) { /* the first k characters are name's: compare the rest */
            m = k;
            for (uint8_t j = 0;; j++) {
                char c = param_name_char(at, end, j);
                if (c != name[m]) {
                    break;
                }
                if (c == '\0' || ++m == PARAM_NAME_LEN) {
                    return (int16_t)i; /* both end here, or both are 16 characters long */
                }
            }
        }
        at = end;
    }
    return -1;
}

/* The row's own characters, then, walking back, those of the rows its prefix comes from (each
 * character is read once). */
void param_name(uint16_t id, char *out)
{
    memset(out, 0, PARAM_NAME_LEN + 1);
    if (id >= PARAM_COUNT) {
        return;
    }
    uint16_t at = 0;
    for (uint16_t i = 0; i < id; i++) {
        at = param_name_end(at, i);
    }
    uint16_t end = param_name_end(at, id);
    uint8_t need = PARAM_NAME_LEN; /* out[0, need) not known yet: row r holds them too */
    for (uint16_t r = id;; r--) {
        uint8_t k = param_name_shared(at);
        for (uint8_t p = k; p < need; p++) {
            char c = param_name_char(at, end, (uint8_t)(p - k));
            if (c == '\0') {
                break; /* the name's end (the first row only: the others are long enough) */
            }
            out[p] = c;
        }
        need = (k < need) ? k : need;
        if (need == 0u || r == 0u) {
            break;
        }
        end = at;
        at = param_name_start(end, (uint16_t)(r - 1u));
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

/* The row's kind byte; an unknown id answers a float ground-only row. */
static __attribute__((noinline)) uint8_t param_kind(uint16_t id)
{
    return (id < PARAM_COUNT) ? param_kind_at(id)
                              : PARAM_KIND_OF(PARAM_T_FLOAT, PARAM_FL_GROUND, 0, 0);
}

uint8_t param_type(uint16_t id)
{
    return (uint8_t)(param_kind(id) & 3u);
}

/* param_def_t: def, lo, hi in a row */
#define PARAM_DEF_AT(f, n) (offsetof(param_def_t, f) == offsetof(param_def_t, def) + (n) * 2u)
typedef char param_def_row_check[(PARAM_DEF_AT(lo, 1) && PARAM_DEF_AT(hi, 2))
                                     ? 1
                                     : -1];
#undef PARAM_DEF_AT

/* The row's default (f 0), minimum (1) or maximum (2): one decoder behind the three accessors. */
static __attribute__((noinline)) float param_field(uint16_t id, uint8_t f)
{
    param_def_t d;
    return param_def_of(id, &d) ? param_decode((&d.def)[f]) : 0.0f;
}

float param_default(uint16_t id)
{
    return param_field(id, 0);
}

float param_min(uint16_t id)
{
    return param_field(id, 1);
}

float param_max(uint16_t id)
{
    return param_field(id, 2);
}

uint8_t param_flight_rule(uint16_t id)
{
    return (uint8_t)(param_kind(id) >> 2);
}

/* The in-flight bound (hi: the maximum) of a PARAM_FL_RANGE row, 0 for the others. */
static __attribute__((noinline)) float param_flight_bound(uint16_t id, bool hi)
{
    if (param_flight_rule(id) != PARAM_FL_RANGE) {
        return 0.0f;
    }
    param_range_t r = param_bounds_of(id);
    return hi ? r.hi : r.lo;
}

float param_flight_min(uint16_t id)
{
    return param_flight_bound(id, false);
}

float param_flight_max(uint16_t id)
{
    return param_flight_bound(id, true);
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
