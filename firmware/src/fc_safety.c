/* fc_safety.c - failsafes and guards of the flight core (see fc_safety.h, README "Failsafes"). */
/* AVR: without global CSE (measured: 20 B smaller, the hover unchanged). The Chaitin-Briggs
 * register allocator was ~30 B smaller here once; since the configurations are copied by
 * table the priority allocator is 8 B smaller. */
#if defined(__AVR__)
#pragma GCC optimize("no-gcse")
#endif
#include "fc_safety.h"

#include "fc_cache.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "flight/fxq.h"
#include "flight/units.h"
#include "hal/hal.h"
#include "hal/hal_rom.h"

static __attribute__((noinline)) float fcs_p(param_id_t id)
{
    return param_values[id];
}

/* The configurations are built on the stack of the step that uses them, from param_values
 * (held statically they cost ~100 B of SRAM); only what needs a division or a conversion is
 * kept, rebuilt on a parameter change. Each step builds its own in a function of its own: an
 * AVR frame beyond 64 bytes costs a longer access to every local in it. */

/* The configurations' fields that are a parameter's value as it is: (float index, parameter),
 * copied by one loop instead of a load and a store each. */
#define FCS_COPY(type, field, id) \
    {(uint8_t)(offsetof(type, field) / sizeof(float)), (uint8_t)(id)}
#define FCS_FS(field, id) FCS_COPY(fs_config_t, field, id)
static const uint8_t fcs_fs_copies[][2] HAL_ROM = {
    FCS_FS(guard_s, P_FS_GUARD),       FCS_FS(idle_s, P_FS_IDLE_TIME),
    FCS_FS(land_rate, P_FS_LAND_RATE), FCS_FS(vz_p, P_FS_VZ_P),
    FCS_FS(vz_i, P_FS_VZ_I),           FCS_FS(probe_every, P_FS_PROBE),
    FCS_FS(probe_resp, P_LAND_ACC),    FCS_FS(sink_us, P_FS_SINK),
    FCS_FS(thr_min, P_ESC_IDLE),       FCS_FS(thr_max, P_THR_MAX),
};
#undef FCS_FS
/* the land detector's and the crash check's (their angles scaled where they are built) */
static const uint8_t fcs_land_copies[][2] HAL_ROM = {
    FCS_COPY(land_config_t, acc_max, P_LAND_ACC),
    FCS_COPY(land_config_t, rate_max, P_LAND_RATE),
    FCS_COPY(land_config_t, time_s, P_LAND_TIME),
};
static const uint8_t fcs_crash_copies[][2] HAL_ROM = {
    FCS_COPY(crash_config_t, angle, P_CRASH_ANGLE),
    FCS_COPY(crash_config_t, time_s, P_CRASH_TIME),
    FCS_COPY(crash_config_t, inv_time_s, P_CRASH_INV_TIME),
};
static const uint8_t fcs_bat_copies[][2] HAL_ROM = {
    FCS_COPY(bat_config_t, scale, P_BAT_SCALE), FCS_COPY(bat_config_t, lpf_hz, P_BAT_LPF),
    FCS_COPY(bat_config_t, low_v, P_BAT_LOW),   FCS_COPY(bat_config_t, crit_v, P_BAT_CRIT),
    FCS_COPY(bat_config_t, hyst_v, P_BAT_HYST), FCS_COPY(bat_config_t, time_s, P_BAT_TIME),
};
#undef FCS_COPY
#define FCS_ROWS(t) (uint8_t)(sizeof(t) / sizeof((t)[0]))

static __attribute__((noinline)) void fcs_copy(void *cfg, const uint8_t (*t)[2], uint8_t n)
{
    for (uint8_t i = 0; i < n; i++) {
        memcpy((float *)cfg + hal_rom_byte(&t[i][0]), &param_values[hal_rom_byte(&t[i][1])],
               sizeof(float));
    }
}

/* The core's entries call these after their generation snapshot (fc_cache.h): the unchanged
 * case is a compare inline, no call. */
static struct {
    float inv_tau;      /* 1 / VZ_TAU */
    float inv_hover_tc; /* 1 / HOVER_TC, 0: learning off */
    uint32_t arm_hold_us;
    param_cache_t cache;
} fcs_d;

static void fcs_derive(void)
{
    if (!fc_param_stale(&fcs_d.cache, false)) {
        return;
    }
    fcs_d.inv_tau = 1.0f / fcs_p(P_VZ_TAU);
    fcs_d.inv_hover_tc = fc_param_on(P_HOVER_LEARN) ? 1.0f / fcs_p(P_HOVER_TC) : 0.0f;
    fcs_d.arm_hold_us = (uint32_t)(fcs_p(P_ARM_HOLD) * 1e6f);
}

static void fcs_fs_config(fs_config_t *fs)
{
    fcs_derive();
    fcs_copy(fs, fcs_fs_copies, FCS_ROWS(fcs_fs_copies));
    fs->probe_depth = fcs_p(P_LAND_FLOOR) + 15.0f; /* clearly past the floor on the ground */
    fs->inv_tau = fcs_d.inv_tau;
}

fs_phase_t fc_safety_fs_update(fs_t *fs, const fs_input_t *in, uint32_t now_us)
{
    fs_config_t c; /* built only when fs_update reads it (~800 cycles) */
    if (fs_needs_config(fs, in)) {
        fcs_fs_config(&c);
    }
    return fs_update(fs, in, now_us, &c);
}

uint32_t fc_safety_arm_hold_us(void)
{
    fcs_derive();
    return fcs_d.arm_hold_us;
}

void fc_safety_init(fc_t *f)
{
    vert_init(&f->vert, fcs_p(P_HOVER_THR));
    land_init(&f->land, true);
    crash_init(&f->crash);
    f->crash_kind = CRASH_NONE;
}

float fc_safety_floor_us(const fc_t *f)
{
    return f->vert.hover_us - fcs_p(P_LAND_FLOOR);
}

/* The largest body rate in rad/s, from the gyro's integers (the float of the largest |q| is
 * the largest float: the conversion is monotonic and symmetric). */
static float fcs_max_rate(const int32_t g[3])
{
    int32_t m = 0;
    for (uint8_t i = 0; i < 3; i++) {
        int32_t v = (g[i] < 0) ? -g[i] : g[i];
        m = (v > m) ? v : m;
    }
    return fxq_to_f(m, FXQ_RATE_Q);
}

/* Armed: the land detector, the hover learning and the crash check. */
static __attribute__((noinline)) void fcs_armed(fc_t *f, const vert_config_t *vc,
                                                bool in_failsafe, float dt)
{
    land_config_t lc;
    fcs_copy(&lc, fcs_land_copies, FCS_ROWS(fcs_land_copies));
    lc.rate_max *= UNITS_DEG2RAD;
    float collective = f->sp.throttle;
    land_update(&f->land, collective, fc_safety_floor_us(f), f->vert.acc_up_lpf,
                fcs_max_rate(f->gyro_q), &lc, dt);
    (void)vert_learn_hover(&f->vert, collective, f->att.cos_tilt,
                           !in_failsafe && !f->land.landed, vc, dt);
    crash_config_t cc;
    fcs_copy(&cc, fcs_crash_copies, FCS_ROWS(fcs_crash_copies));
    cc.angle *= UNITS_DEG2RAD;
    bool check = fc_param_on(P_CRASH_CHECK); /* CRASH_CHECK on */
    crash_kind_t k = crash_update(&f->crash, check && !f->land.landed, f->sp.roll - f->att.roll,
                                  f->sp.pitch - f->att.pitch, f->att.cos_tilt, &cc, dt);
    if (k != CRASH_NONE && f->crash_kind == CRASH_NONE) {
        f->crash_kind = k;
        fc_event_push(FC_EVT_CRASH, (uint8_t)k);
    }
}

static __attribute__((noinline)) void fcs_fs_landing(fc_t *f, float dt)
{
    if (f->fs.phase != FS_LANDING) {
        return; /* fs_landing_step does nothing then: no configuration to build */
    }
    fs_config_t c;
    fcs_fs_config(&c);
    fs_landing_step(&f->fs, f->vert.vz, f->vert.acc_up, f->vert.hover_us, &c, dt);
}

void fc_safety_step(fc_t *f, float dt)
{
    fcs_derive();
    vert_config_t vc = {fcs_d.inv_tau, fcs_d.inv_hover_tc, param_min(P_HOVER_THR),
                        param_max(P_HOVER_THR),
                        cosf(5.0f * UNITS_DEG2RAD)}; /* ArduPilot learns within 5 deg of level */
    bool armed = ARM_IS_ARMED(&f->arm);
    bool in_failsafe = f->fs.phase != FS_IDLE;
    /* The raw counts to body FRD m/s^2 as fc_read_imu does it: sensor FLU, +-8 g, trimmed;
     * the trims as vert_update subtracts them (m/s^2). */
    const float a = UNITS_G / 4096.0f;
    const float scale[3] = {a, -a, -a};
    const float acc_offset[3] = {fcs_p(P_ACC_TRIM_X) * UNITS_G, fcs_p(P_ACC_TRIM_Y) * UNITS_G,
                                 0.0f};
    vert_update(&f->vert, scale, acc_offset, f->att.roll, f->att.pitch, f->att.cos_tilt, !armed,
                armed && !in_failsafe && !f->land.landed, &vc, dt);
    if (!armed) {
        land_init(&f->land, true);
        crash_init(&f->crash);
        f->crash_kind = CRASH_NONE;
        return;
    }
    fcs_armed(f, &vc, in_failsafe, dt);
    fcs_fs_landing(f, dt);
}

/* The battery's integer configuration, built on the battery's own tick: the tick on which a
 * parameter changes rebuilds every other cache and is the busiest one already. */
static const bat_config_q_t *fcs_bat_config(void)
{
    static bat_config_q_t q;
    static param_cache_t cache;
    if (fc_param_stale(&cache, false)) {
        bat_config_t b;
        fcs_copy(&b, fcs_bat_copies, FCS_ROWS(fcs_bat_copies));
        bat_config_q(&q, &b);
    }
    return &q;
}

void fc_safety_battery(fc_t *f, float dt)
{
    bat_t *b = &f->bat;
    bool had_low = b->low, had_crit = b->crit, had_bad = b->implausible;
    /* The filter and the states take the period in integers: the loop's own count of it. */
    bat_update(b, hal_adc_battery(), ARM_IS_ARMED(&f->arm), fcs_bat_config(), f->bat_dt_us);
    if (b->low && !had_low) {
        fc_event_push(FC_EVT_LOW_BATTERY, 0);
    } else if (!b->low && had_low) {
        fc_event_push(FC_EVT_BATTERY_OK, 0);
    }
    if (b->crit && !had_crit) {
        fc_event_push(FC_EVT_BATTERY_CRIT, 0);
    }
    if (b->implausible && !had_bad) {
        fc_event_push(FC_EVT_BATTERY_BAD, 0);
    }
    float target = (units_bits(fcs_p(P_BAT_COMP)) >= 0x3F000000u) /* 0 or 1: >= 0.5 */
                       ? bat_comp_gain(b->volts, fcs_p(P_BAT_V_REF), fcs_p(P_BAT_COMP_MIN),
                                       fcs_p(P_BAT_COMP_MAX), fcs_p(P_BAT_COMP_TAPER))
                       : 1.0f;
    f->bat_gain = bat_gain_step(b, f->bat_gain, target, fcs_p(P_BAT_FADE), dt);
}
