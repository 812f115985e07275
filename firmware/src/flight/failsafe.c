/* failsafe.c - receiver-loss failsafe phases. */
#include "flight/failsafe.h"

#define FS_RECOVERY_US 1000000u /* signal must be back this long before arming again */

static void fs_enter(fs_t *f, fs_phase_t p, uint32_t now_us)
{
    f->phase = p;
    f->phase_since_us = now_us;
}

void fs_init(fs_t *f)
{
    f->phase = FS_IDLE;
    f->phase_since_us = 0;
    f->signal_back_us = 0;
    f->signal_was_ok = false;
    f->events = 0;
}

fs_phase_t fs_update(fs_t *f, bool signal_ok, bool armed, uint32_t now_us, float guard_s,
                     float land_s)
{
    if (signal_ok && !f->signal_was_ok) {
        f->signal_back_us = now_us;
    }
    f->signal_was_ok = signal_ok;
    float in_phase_s = (float)(uint32_t)(now_us - f->phase_since_us) * 1e-6f;

    switch (f->phase) {
    case FS_IDLE:
        if (!signal_ok && armed) {
            f->events++;
            fs_enter(f, FS_GUARD, now_us);
        }
        break;
    case FS_GUARD:
        if (signal_ok) {
            fs_enter(f, FS_IDLE, now_us); /* short dropout: the pilot has it again */
        } else if (!armed) {
            fs_enter(f, FS_LANDED, now_us);
        } else if (in_phase_s >= guard_s) {
            fs_enter(f, FS_LANDING, now_us);
        }
        break;
    case FS_LANDING:
        /* Once landing started the pilot does not get control back mid-descent: a flickering
         * link would otherwise toggle between descent and sticks. */
        if (!armed || in_phase_s >= land_s) {
            fs_enter(f, FS_LANDED, now_us);
        }
        break;
    case FS_LANDED:
        if (signal_ok && !armed &&
            (uint32_t)(now_us - f->signal_back_us) >= FS_RECOVERY_US) {
            fs_enter(f, FS_IDLE, now_us);
        }
        break;
    }
    return f->phase;
}

bool fs_blocks_arming(const fs_t *f, uint32_t now_us)
{
    (void)now_us;
    return f->phase != FS_IDLE;
}

const char *fs_phase_str(fs_phase_t p)
{
    switch (p) {
    case FS_IDLE:
        return "idle";
    case FS_GUARD:
        return "guard";
    case FS_LANDING:
        return "landing";
    case FS_LANDED:
        return "landed";
    }
    return "?";
}
