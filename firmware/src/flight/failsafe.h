/* failsafe.h - failsafe phases (Betaflight-style named stages) and the failsafe landing.
 *
 * IDLE: nothing wrong. GUARD (receiver lost): level, hold the throttle for FS_GUARD seconds; a
 * short dropout recovers here. LANDING: level, descend at FS_LAND_RATE around the learned hover
 * collective with a small vertical-speed controller, probing for the ground. TOUCHDOWN: the land
 * detector says the ground carries the vehicle: motors at idle for FS_IDLE_TIME (a fall during
 * it, a false touchdown, returns to LANDING). LANDED: motors off, disarmed; after a receiver
 * loss, arming stays refused until the signal has been back for a second.
 *
 * A critical battery starts at LANDING directly (the pilot keeps roll, pitch and yaw while the
 * receiver works). Once LANDING started the pilot does not get the throttle back: a flickering
 * link would otherwise toggle between descent and sticks.
 *
 * Ground probe. Without a barometer the vertical speed comes from the accelerometer alone, and
 * a vehicle sitting on the ground reads the same as one descending steadily (1 g, no rates):
 * after touchdown nothing the sensors see changes. What differs is the answer to less thrust:
 * in the air it accelerates downwards, on the ground it does not. So every FS_PROBE seconds the
 * landing steps the collective down past the descent floor until the accelerometer answers
 * (in the air within ~60 ms: the probe ends and the speed controller recovers the ~0.1 m/s it
 * cost); on the ground no answer comes, the collective stays below the floor and the land
 * detector confirms after LAND_TIME.
 */
#ifndef FAILSAFE_H
#define FAILSAFE_H

#include <stdbool.h>
#include <stdint.h>

typedef enum {
    FS_IDLE = 0,
    FS_GUARD = 1,
    FS_LANDING = 2,
    FS_TOUCHDOWN = 3,
    FS_LANDED = 4
} fs_phase_t;

typedef enum { FS_CAUSE_NONE = 0, FS_CAUSE_RX = 1, FS_CAUSE_BATTERY = 2 } fs_cause_t;

typedef struct {
    float guard_s;      /* FS_GUARD */
    float idle_s;       /* FS_IDLE_TIME: idle after touchdown, then off */
    float land_rate;    /* m/s, FS_LAND_RATE (positive: down) */
    float vz_p;         /* us per m/s, FS_VZ_P */
    float vz_i;         /* us per m/s per s, FS_VZ_I */
    float probe_every;  /* s between ground probes, FS_PROBE */
    float probe_depth;  /* us below the collective the probe goes (beyond the floor) */
    float sink_us;      /* us the landing collective is held below the speed loop's, FS_SINK */
    float probe_resp;   /* m/s^2 of downward acceleration that answers a probe (LAND_ACC) */
    float inv_tau;      /* 1/s, the speed estimate's leak (the plan leaks the same) */
    float thr_min, thr_max; /* us, bounds of the descent collective */
} fs_config_t;

typedef struct {
    bool signal_ok;     /* receiver sticks fresh (or offboard setpoints) */
    bool armed;
    bool bat_crit;      /* battery critical (filtered, debounced) */
    bool landed;        /* land detector */
    float acc_up;       /* m/s^2, filtered vertical acceleration */
} fs_input_t;

typedef struct {
    fs_phase_t phase;
    fs_cause_t cause;
    uint32_t phase_since_us;
    uint32_t signal_back_us;   /* when the signal returned (recovery hold) */
    bool signal_was_ok;
    uint16_t events;           /* times the failsafe engaged */
    /* landing controller */
    float throttle_us;         /* collective of LANDING/TOUCHDOWN */
    float plan_vz;             /* m/s up: the planned speed, ramping to -land_rate */
    float plan_est;            /* m/s: what the leaky estimate reads if the plan is flown */
    float probe_us;            /* present probe depth, 0: not probing */
    float probe_wait;          /* s to the next probe */
    float probe_err;           /* speed error held while probing */
    uint8_t probe_answers;     /* slow steps in a row the vehicle answered the probe */
    float ff_us_per_mps2;      /* collective per m/s^2 at hover (from the learned hover) */
    float vz_integ;            /* us, the speed loop's integrator */
    uint16_t probes;           /* probes answered in the air */
} fs_t;

void fs_init(fs_t *f);
/* False on the loop's usual case (idle; disarmed, or signal and battery fine): fs_update then
 * reads no configuration, and the core skips building it. */
bool fs_needs_config(const fs_t *f, const fs_input_t *in);
/* One loop step of the phases. Returns the phase after this step. */
fs_phase_t fs_update(fs_t *f, const fs_input_t *in, uint32_t now_us, const fs_config_t *cfg);
/* Slow step of the landing collective (LANDING; TOUCHDOWN idles): vz is the leaky vertical
 * speed estimate (m/s up), hover_us the learned hover collective, dt the slow period. */
void fs_landing_step(fs_t *f, float vz, float acc_up, float hover_us, const fs_config_t *cfg,
                     float dt);
/* Arming is refused while the failsafe is engaged or the signal came back less than 1 s ago. */
bool fs_blocks_arming(const fs_t *f, uint32_t now_us);
/* The failsafe owns the collective (LANDING, TOUCHDOWN). */
bool fs_owns_throttle(const fs_t *f);
const char *fs_phase_str(fs_phase_t p);

#endif
