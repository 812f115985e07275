/* failsafe.h - receiver-loss failsafe with named phases (Betaflight-style stages).
 *
 * IDLE: signal fine. GUARD: signal lost, level and hold throttle for FS_GUARD seconds (a short
 * dropout recovers here). LANDING: level and descend at FS_LAND_THR for FS_LAND_TIME. LANDED:
 * motors off, disarm; arming stays refused until the signal has been back for a second.
 */
#ifndef FAILSAFE_H
#define FAILSAFE_H

#include <stdbool.h>
#include <stdint.h>

typedef enum { FS_IDLE = 0, FS_GUARD = 1, FS_LANDING = 2, FS_LANDED = 3 } fs_phase_t;

typedef struct {
    fs_phase_t phase;
    uint32_t phase_since_us;
    uint32_t signal_back_us;   /* when the signal returned (recovery hold) */
    bool signal_was_ok;
    uint16_t events;           /* times the failsafe engaged */
} fs_t;

void fs_init(fs_t *f);
/* signal_ok: sticks fresh. armed: vehicle armed. Returns the phase after this step. */
fs_phase_t fs_update(fs_t *f, bool signal_ok, bool armed, uint32_t now_us, float guard_s,
                     float land_s);
/* Arming is refused while the failsafe is engaged or the signal came back less than 1 s ago. */
bool fs_blocks_arming(const fs_t *f, uint32_t now_us);
const char *fs_phase_str(fs_phase_t p);

#endif
