/* mav_text.h - STATUSTEXT composition: texts in flash, numbers without printf (telemetry). */
#ifndef MAV_TEXT_H
#define MAV_TEXT_H

#include <stdint.h>

#include "fc.h"

enum { MAV_TEXT_LEN = 50 };

typedef struct {
    char s[MAV_TEXT_LEN];
    uint8_t n;
} mav_text_t;

/* MAVLink's MAV_SEVERITY values (mav.c checks they match the generated enum). */
enum {
    MAV_TEXT_SEV_EMERGENCY = 0,
    MAV_TEXT_SEV_ALERT = 1,
    MAV_TEXT_SEV_CRITICAL = 2,
    MAV_TEXT_SEV_ERROR = 3,
    MAV_TEXT_SEV_WARNING = 4,
    MAV_TEXT_SEV_NOTICE = 5,
    MAV_TEXT_SEV_INFO = 6,
    MAV_TEXT_SEV_DEBUG = 7
};

typedef enum {
    MAV_NOTE_TEXT = 0,          /* arg: a mav_text_id_t */
    MAV_NOTE_PARAM_REFUSED = 1, /* id, code: param_result_t, value */
    MAV_NOTE_PARAM_UNKNOWN = 2, /* the name in mav.unknown_name */
    MAV_NOTE_PARAM_INDEX = 3,   /* value: the index asked for */
    MAV_NOTE_OFFBOARD = 4,      /* code: offb_result_t */
    MAV_NOTE_LOAD_FAILED = 5,   /* code: param_load_t */
    MAV_NOTE_SAVED = 6,         /* value: parameter count */
    MAV_NOTE_AUTH = 7,          /* id: refused sender's sysid, value: MAV_GCS_SYSID */
    MAV_NOTE_SIGN_REFUSED = 8,  /* code: mav_auth_verdict_t, value: message id, id: more refused */
    MAV_NOTE_MORE_REFUSED = 9,  /* value: refusals whose own text found no room */
    MAV_NOTE_SIGNING = 10       /* code: mav_sign_note_t */
} mav_note_kind_t;

typedef enum {
    MAV_SIGN_SET = 0,
    MAV_SIGN_CLEARED = 1,
    MAV_SIGN_CLEARED_STICKS = 2,
    MAV_SIGN_ARMED = 3
} mav_sign_note_t;

typedef enum {
    MAV_T_CAL_ARMED = 0,
    MAV_T_GYRO_REFUSED,
    MAV_T_LEVEL_REFUSED,
    MAV_T_STORAGE_ARMED,
    MAV_T_SAVE_FAILED,
    MAV_T_LOADED,
    MAV_T_RESET,
    MAV_T_MODE_REFUSED,
    MAV_T_MODE_OFFB,
    MAV_T_MODE_STAB,
    MAV_T_SAVE_SOON,
    MAV_T_SAVE_SAME,
    MAV_T_MODE_OWNED,
    MAV_T_MODE_NOT_GCS,
    MAV_T_MODE_FAILSAFE
} mav_text_id_t;

typedef struct {
    uint8_t kind, code, id;
    float value;
} mav_note_t;

/* A text as a recipe in flash: the prefix, then words[arg - first] (the last word for a code out
 * of range), then the value as a number, then the suffix; each part may be absent (NULL / 0). */
enum { MAV_TEXT_VAL_NONE = 0, MAV_TEXT_VAL_FLOAT = 1, MAV_TEXT_VAL_UINT = 2 };
typedef struct {
    const char *prefix;
    const char *const *words;
    uint8_t n_words, first;
    const char *suffix;
    uint8_t value : 4; /* MAV_TEXT_VAL_*; with the severity one byte a recipe */
    uint8_t sev : 4;
} mav_text_def_t;
/* Appends the text of a recipe (def in flash); returns its severity. */
uint8_t mav_text_compose(const mav_text_def_t *def, uint8_t arg, float value, mav_text_t *t);
/* Entry i of a flash table of n flash texts (the last one for anything out of range). */
const char *mav_text_pick(const char *const *table, uint8_t n, int16_t i);

/* A flight-core event as text; returns the severity. */
uint8_t mav_event_text(const fc_event_t *e, mav_text_t *t);
/* A telemetry note (refusals, storage results); unknown_name is the parameter name a request
 * asked for when the note is MAV_NOTE_PARAM_UNKNOWN (peer bytes: only printable ASCII is quoted,
 * anything else becomes '?'). Returns the severity. */
uint8_t mav_note_text(const mav_note_t *n, const char *unknown_name, mav_text_t *t);

/* Building blocks for texts composed elsewhere (telemetry/mav_setup.c): a flash string, a
 * number as mav_note_text prints them. */
void mav_text_add_rom(mav_text_t *t, const char *rom);
/* Words the setup texts share with the arming refusals (flash strings). */
extern const char mav_text_gyro_calibrating[];
extern const char mav_text_throttle_not_low[];
void mav_text_add_float(mav_text_t *t, float v);

#endif
