/* failsafe.c - failsafe phases and the failsafe landing controller. */
/* AVR: the Chaitin-Briggs register allocator gives this file smaller code (measured: 22 B, no
 * cycles lost in the hover). */
#if defined(__AVR__)
#pragma GCC optimize("ira-algorithm=CB")
#endif
#include "flight/failsafe.h"

#include <math.h>
#include <string.h>

#include "flight/units.h"

#define FS_RECOVERY_US 1000000u /* signal must be back this long before arming again */
#define FS_PLAN_ACC 0.5f        /* m/s^2: the planned speed changes this fast */
#define FS_FALL_ACC 2.0f        /* x probe_resp: falling at idle = not on the ground */
#define FS_INTEG_MAX 60.0f      /* us: the speed integrator's reach around the learned hover */

static void fs_enter(fs_t *f, fs_phase_t p, uint32_t now_us)
{
    f->phase = p;
    f->phase_since_us = now_us;
}

void fs_init(fs_t *f)
{
    memset(f, 0, sizeof(*f)); /* FS_IDLE, no cause, zero timers and plan (0.0f: zero bits) */
    f->throttle_us = 1000.0f;
}

/* The landing starts from what the vehicle does now: the plan begins at the estimated speed. */
static void fs_start_landing(fs_t *f, uint32_t now_us, const fs_config_t *cfg)
{
    fs_enter(f, FS_LANDING, now_us);
    f->plan_vz = f->plan_est = 0.0f; /* set from the estimate at the first landing step */
    f->probe_us = 0.0f;
    f->probe_wait = cfg->probe_every;
    f->ff_us_per_mps2 = -1.0f; /* marks "first step" */
}

bool fs_needs_config(const fs_t *f, const fs_input_t *in)
{
    return !(f->phase == FS_IDLE && (!in->armed || (in->signal_ok && !in->bat_crit)));
}

fs_phase_t fs_update(fs_t *f, const fs_input_t *in, uint32_t now_us, const fs_config_t *cfg)
{
    bool signal_ok = in->signal_ok;
    if (signal_ok && !f->signal_was_ok) {
        f->signal_back_us = now_us;
    }
    f->signal_was_ok = signal_ok;
    if (!fs_needs_config(f, in)) {
        return FS_IDLE; /* the loop's usual case, without the float work below */
    }
    float in_phase_s = (float)(uint32_t)(now_us - f->phase_since_us) * 1e-6f;

    /* disarmed while guarding, landing or idling after touchdown: landed */
    if (!in->armed && f->phase != FS_IDLE && f->phase != FS_LANDED) {
        fs_enter(f, FS_LANDED, now_us);
    } else {
        switch (f->phase) {
        case FS_IDLE:
            if (!in->armed) {
                break;
            }
            if (in->bat_crit) {
                f->events++;
                f->cause = FS_CAUSE_BATTERY;
                fs_start_landing(f, now_us, cfg);
            } else if (!signal_ok) {
                f->events++;
                f->cause = FS_CAUSE_RX;
                fs_enter(f, FS_GUARD, now_us);
            }
            break;
        case FS_GUARD:
            if (in->bat_crit) {
                f->cause = FS_CAUSE_BATTERY;
                fs_start_landing(f, now_us, cfg);
            } else if (signal_ok) {
                f->cause = FS_CAUSE_NONE;
                fs_enter(f, FS_IDLE, now_us); /* short dropout: the pilot has it again */
            } else if (in->landed) {
                fs_enter(f, FS_TOUCHDOWN, now_us); /* already on the ground: nothing to land */
            } else if (in_phase_s >= cfg->guard_s) {
                fs_start_landing(f, now_us, cfg);
            }
            break;
        case FS_LANDING:
            if (in->landed) {
                fs_enter(f, FS_TOUCHDOWN, now_us);
            }
            break;
        case FS_TOUCHDOWN:
            if (in_phase_s >= cfg->idle_s) {
                fs_enter(f, FS_LANDED, now_us);
            } else if (in->acc_up < -FS_FALL_ACC * cfg->probe_resp) {
                /* Falling at idle: that was no touchdown. Land again from here. */
                fs_start_landing(f, now_us, cfg);
            }
            break;
        case FS_LANDED:
            if (!in->armed && (f->cause != FS_CAUSE_RX ||
                               (signal_ok && (uint32_t)(now_us - f->signal_back_us) >=
                                                 FS_RECOVERY_US))) {
                f->cause = FS_CAUSE_NONE;
                fs_enter(f, FS_IDLE, now_us);
            }
            break;
        }
    }
    if (f->phase == FS_TOUCHDOWN || f->phase == FS_LANDED) {
        f->throttle_us = 1000.0f; /* the core clamps this to idle while armed */
    }
    return f->phase;
}

void fs_landing_step(fs_t *f, float vz, float acc_up, float hover_us, const fs_config_t *cfg,
                     float dt)
{
    if (f->phase != FS_LANDING || !(dt > 0.0f)) {
        return;
    }
    if (f->ff_us_per_mps2 < 0.0f) {
        /* Thrust goes with (pulse - 1000 us)^2, so near hover 1 m/s^2 takes
         * (hover - 1000) / (2 g) us: a feed-forward for the planned speed changes. */
        f->ff_us_per_mps2 = (hover_us - 1000.0f) * (0.5f / UNITS_G);
        f->plan_vz = f->plan_est = vz;
        f->vz_integ = 0.0f;
    }
    /* Plan: ramp to the descent rate. plan_est is the plan seen through the estimator's leak,
     * so their difference is the speed error without the leak's bias towards zero. */
    float target = -cfg->land_rate;
    float step = FS_PLAN_ACC * dt;
    float d = target - f->plan_vz;
    float plan_acc = 0.0f;
    if (fabsf(d) > step) {
        /* +-FS_PLAN_ACC * dt is +-step exactly (the same product, an exact negation); d is
         * neither 0 nor NaN here, so its sign bit is d > 0 */
        plan_acc = copysignf(FS_PLAN_ACC, d);
        f->plan_vz += plan_acc * dt;
    } else {
        f->plan_vz = target; /* the last fraction of a step: no feed-forward needed */
    }
    f->plan_est += (plan_acc - f->plan_est * cfg->inv_tau) * dt;
    float err = vz - f->plan_est; /* > 0: climbing faster (sinking slower) than planned */

    /* Ground probe: the collective steps down past the descent floor until the vehicle
     * answers with a downward acceleration. The speed loop holds its correction meanwhile, so
     * in the air the full step shows at once; afterwards it recovers what the probe cost. */
    if (units_pos(f->probe_us)) {
        err = f->probe_err;
        /* The answer must last: a vehicle floating a millimetre above the ground answers once
         * (it sits down), one in the air keeps answering while the collective stays low. */
        f->probe_answers = (acc_up < -cfg->probe_resp) ? (uint8_t)(f->probe_answers + 1u) : 0u;
        if (f->probe_answers >= 2u) {
            f->probe_us = 0.0f; /* airborne */
            f->probe_wait = cfg->probe_every;
            f->probes++;
        }
    } else {
        f->probe_wait -= dt;
        if (!units_pos(f->probe_wait)) {
            f->probe_us = cfg->probe_depth;
            f->probe_err = err;
            f->probe_answers = 0;
        }
    }
    /* sink_us below the loop's collective: in the air the loop takes it up (a few cm/s), on
     * the ground, where the speed estimate no longer means anything (the sensor never saw the
     * impact that stopped the vehicle), it keeps the vehicle sitting instead of hovering on
     * the ground, so the next probe finds it. */
    /* The integrator takes up what the learned hover and the drag leave: without it the
     * proportional term would hold a steady speed error, which the leak turns into a slow
     * drift of the real speed. */
    f->vz_integ = units_clampf(f->vz_integ - cfg->vz_i * err * dt, -FS_INTEG_MAX, FS_INTEG_MAX);
    float thr = hover_us + plan_acc * f->ff_us_per_mps2 - cfg->vz_p * err + f->vz_integ -
                f->probe_us - cfg->sink_us;
    f->throttle_us = units_clampf(thr, cfg->thr_min, cfg->thr_max);
}

bool fs_blocks_arming(const fs_t *f, uint32_t now_us)
{
    (void)now_us;
    return f->phase != FS_IDLE;
}

bool fs_owns_throttle(const fs_t *f)
{
    return f->phase == FS_LANDING || f->phase == FS_TOUCHDOWN;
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
    case FS_TOUCHDOWN:
        return "touchdown";
    case FS_LANDED:
        return "landed";
    }
    return "?";
}
