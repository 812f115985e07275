/* param_store.c - parameters in EEPROM that survive a firmware update and a torn write.
 *
 * Two copies (config/eeprom_map.h), each:
 *   header  magic u16 "PS", version u8 (2), count u8, seq u16 (newer wins), reserved u16
 *   records count x (key u32 = FNV-1a of name[16] and type, value f32), in table order
 *   crc16   CRC-16/CCITT of header and records
 * A firmware with added, removed or reordered rows finds each row by its key, so every value
 * whose name and type still exist (and that is still in range) survives; the rest default. A
 * save goes to the older copy: its magic is cleared first and rewritten last, so a save cut
 * short leaves that copy invalid and the other one intact. Identical saves write nothing;
 * writes closer than PARAM_SAVE_MIN_GAP_US are refused (EEPROM endurance: 100,000 cycles).
 */
/* AVR: config/ is built with AVR_SIZE_FLAGS (avr.mk); this file is smaller with global CSE and
 * the loop-invariant motion back on (measured: 6 B). */
#if defined(__AVR__)
#pragma GCC optimize("gcse")
#pragma GCC optimize("move-loop-invariants")
#endif
#include <string.h>

#include "config/eeprom_map.h"
#include "config/param.h"
#include "hal/hal.h"

typedef struct {
    uint16_t magic;
    uint8_t version;
    uint8_t count;
    uint16_t seq;
    uint16_t reserved;
} param_store_header_t;

enum {
    PARAM_STORE_HDR = sizeof(param_store_header_t),
    PARAM_STORE_REC = 8,
    PARAM_STORE_MAX = (EEMAP_PARAM_COPY_LEN - PARAM_STORE_HDR - 2) / PARAM_STORE_REC
};

static uint8_t param_store_defaulted;
static bool param_store_saved_once;
static uint32_t param_store_last_us;

static uint16_t param_store_base(uint8_t copy)
{
    return copy ? EEMAP_PARAM_B : EEMAP_PARAM_A;
}

void param_store_init(void)
{
    param_store_saved_once = false;
    param_store_defaulted = 0;
}

uint32_t param_key(uint16_t id)
{
    char name[PARAM_NAME_LEN + 1];
    param_name(id, name);
    uint32_t h = 2166136261u;
    for (uint8_t i = 0; i < PARAM_NAME_LEN; i++) {
        h = (h ^ (uint8_t)name[i]) * 16777619u;
    }
    return (h ^ param_type(id)) * 16777619u;
}

uint16_t param_image_size(void)
{
    return (uint16_t)(PARAM_STORE_HDR + PARAM_COUNT * PARAM_STORE_REC + 2u);
}

/* An intact copy's header, or false. The CRC pass reads the whole copy once. */
static bool param_store_valid(uint8_t copy, param_store_header_t *h)
{
    uint16_t base = param_store_base(copy);
    hal_eeprom_read(base, (uint8_t *)h, sizeof(*h));
    if (h->magic != PARAM_STORE_MAGIC || h->version != PARAM_STORE_VERSION ||
        h->count > PARAM_STORE_MAX) {
        return false;
    }
    uint16_t crc = param_crc16(0xFFFFu, (const uint8_t *)h, sizeof(*h));
    uint16_t len = (uint16_t)(h->count * PARAM_STORE_REC);
    for (uint16_t off = 0; off < len; off = (uint16_t)(off + PARAM_STORE_REC)) {
        uint8_t rec[PARAM_STORE_REC];
        hal_eeprom_read((uint16_t)(base + PARAM_STORE_HDR + off), rec, sizeof(rec));
        crc = param_crc16(crc, rec, sizeof(rec));
    }
    uint16_t stored;
    hal_eeprom_read((uint16_t)(base + PARAM_STORE_HDR + len), (uint8_t *)&stored, 2);
    return stored == crc;
}

/* The newest intact copy (0/1), or -1. */
static int8_t param_store_newest(param_store_header_t *out)
{
    param_store_header_t a, b;
    bool va = param_store_valid(0, &a);
    bool vb = param_store_valid(1, &b);
    if (va && (!vb || (int16_t)(a.seq - b.seq) > 0)) {
        *out = a;
        return 0;
    }
    if (vb) {
        *out = b;
        return 1;
    }
    return -1;
}

static bool param_store_record(uint16_t base, uint8_t i, uint32_t *key, float *value)
{
    uint8_t rec[PARAM_STORE_REC];
    hal_eeprom_read((uint16_t)(base + PARAM_STORE_HDR + i * PARAM_STORE_REC), rec, sizeof(rec));
    memcpy(key, rec, 4);
    memcpy(value, &rec[4], 4);
    return true;
}

/* The stored value of the row with this key (tried at the row's own index first: with an
 * unchanged table that is where it is). */
static bool param_store_find(uint16_t base, uint8_t count, uint16_t id, uint32_t key, float *out)
{
    uint32_t k;
    float v;
    if (id < count && param_store_record(base, (uint8_t)id, &k, &v) && k == key) {
        *out = v;
        return true;
    }
    for (uint8_t i = 0; i < count; i++) {
        if (param_store_record(base, i, &k, &v) && k == key) {
            *out = v;
            return true;
        }
    }
    return false;
}

param_load_t param_load(void)
{
    param_store_header_t h;
    int8_t copy = param_store_newest(&h);
    if (copy < 0) {
        param_store_header_t any;
        uint16_t v1;
        hal_eeprom_read(0, (uint8_t *)&v1, sizeof(v1));
        hal_eeprom_read(EEMAP_PARAM_A, (uint8_t *)&any, sizeof(any));
        bool a_magic = any.magic == PARAM_STORE_MAGIC;
        hal_eeprom_read(EEMAP_PARAM_B, (uint8_t *)&any, sizeof(any));
        if (a_magic || any.magic == PARAM_STORE_MAGIC) {
            return PARAM_LOAD_BAD_CRC;
        }
        return (v1 == PARAM_V1_MAGIC) ? PARAM_LOAD_BAD_LAYOUT : PARAM_LOAD_BAD_MAGIC;
    }
    uint16_t base = param_store_base((uint8_t)copy);
    uint8_t defaulted = 0;
    for (uint16_t id = 0; id < PARAM_COUNT; id++) {
        float v;
        param_result_t r = PARAM_ERR_UNKNOWN;
        if (param_store_find(base, h.count, id, param_key(id), &v)) {
            r = param_check(id, v);
        }
        if (r == PARAM_OK || r == PARAM_ERR_ARMED || r == PARAM_ERR_FLIGHT_RANGE) {
            param_values[id] = v;
        } else {
            param_values[id] = param_default(id);
            defaulted++;
        }
    }
    param_store_defaulted = defaulted;
    param_touch();
    return defaulted ? PARAM_LOAD_PARTIAL : PARAM_LOAD_OK;
}

uint8_t param_load_defaulted(void)
{
    return param_store_defaulted;
}

/* Record i of the current table. */
static void param_store_encode(uint16_t id, uint8_t rec[PARAM_STORE_REC])
{
    uint32_t key = param_key(id);
    memcpy(rec, &key, 4);
    memcpy(&rec[4], &param_values[id], 4);
}

/* True when the copy (intact, header h) holds the current table record for record. */
static bool param_store_holds(int8_t copy, const param_store_header_t *h)
{
    if (copy < 0 || h->count != PARAM_COUNT) {
        return false;
    }
    uint16_t base = param_store_base((uint8_t)copy);
    for (uint16_t id = 0; id < PARAM_COUNT; id++) {
        uint8_t want[PARAM_STORE_REC], have[PARAM_STORE_REC];
        param_store_encode(id, want);
        hal_eeprom_read((uint16_t)(base + PARAM_STORE_HDR + id * PARAM_STORE_REC), have,
                        sizeof(have));
        if (memcmp(want, have, sizeof(want)) != 0) {
            return false;
        }
    }
    return true;
}

param_save_t param_save_verified(uint32_t now_us)
{
    param_save_t s = param_save(now_us);
    if (s != PARAM_SAVE_OK && s != PARAM_SAVE_UNCHANGED) {
        return s;
    }
    param_store_header_t h;
    int8_t newest = param_store_newest(&h);
    return param_store_holds(newest, &h) ? s : PARAM_SAVE_VERIFY_FAILED;
}

param_save_t param_save(uint32_t now_us)
{
    if ((int)PARAM_COUNT > (int)PARAM_STORE_MAX) {
        return PARAM_SAVE_FULL;
    }
    param_store_header_t cur;
    int8_t newest = param_store_newest(&cur);
    if (param_store_holds(newest, &cur)) {
        return PARAM_SAVE_UNCHANGED;
    }
    if (param_store_saved_once && (uint32_t)(now_us - param_store_last_us) < PARAM_SAVE_MIN_GAP_US) {
        return PARAM_SAVE_TOO_SOON;
    }
    param_store_saved_once = true;
    param_store_last_us = now_us;

    uint8_t target = (newest == 0) ? 1u : 0u; /* the older (or invalid) copy */
    uint16_t base = param_store_base(target);
    param_store_header_t h = {PARAM_STORE_MAGIC, PARAM_STORE_VERSION, (uint8_t)PARAM_COUNT,
                              (uint16_t)((newest >= 0) ? cur.seq + 1u : 1u), 0};
    const uint16_t blank = 0xFFFFu;
    hal_eeprom_write(base, (const uint8_t *)&blank, 2); /* invalid until the very end */
    uint16_t crc = param_crc16(0xFFFFu, (const uint8_t *)&h, sizeof(h));
    hal_eeprom_write((uint16_t)(base + 2u), (const uint8_t *)&h + 2u, sizeof(h) - 2u);
    for (uint16_t id = 0; id < PARAM_COUNT; id++) {
        uint8_t rec[PARAM_STORE_REC];
        param_store_encode(id, rec);
        hal_eeprom_write((uint16_t)(base + PARAM_STORE_HDR + id * PARAM_STORE_REC), rec,
                         sizeof(rec));
        crc = param_crc16(crc, rec, sizeof(rec));
    }
    hal_eeprom_write((uint16_t)(base + PARAM_STORE_HDR + PARAM_COUNT * PARAM_STORE_REC),
                     (const uint8_t *)&crc, 2);
    hal_eeprom_write(base, (const uint8_t *)&h.magic, 2);
    return PARAM_SAVE_OK;
}
