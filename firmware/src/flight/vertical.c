/* vertical.c - vertical acceleration, leaky vertical speed, hover-throttle learning. */
/* AVR: without TER (temporary expression replacement) this file is smaller (measured: 22 B;
 * the hover unchanged). */
#if defined(__AVR__)
#pragma GCC optimize("no-tree-ter")
#endif
#include "flight/vertical.h"

#include <string.h>

#include <math.h>

#include "flight/units.h"
#include "hal/hal_rom.h"

#define VERT_ACC_LPF_K 0.33f     /* acc_up_lpf: ~40 ms at 50 Hz (dt / (tau + dt)) */
#define VERT_BIAS_REST_TAU 1.0f  /* s: at rest the bias settles in seconds */
#define VERT_BIAS_FLIGHT_TAU 30.0f /* s: in flight only the long-run mean is zero */
#define VERT_LEARN_VZ 0.6f       /* m/s: ArduPilot learns hover below 60 cm/s climb */
#define VERT_LEARN_ACC 0.5f      /* m/s^2: and unaccelerated */

/* 1/n for the few sample counts a slow period holds: no division in the loop (in program
 * memory: 36 B of SRAM otherwise). */
static const float vert_inv_n[9] HAL_ROM = {0.0f, 1.0f, 0.5f, 1.0f / 3.0f, 0.25f, 0.2f,
                                    1.0f / 6.0f, 1.0f / 7.0f, 0.125f};

void vert_init(vert_t *v, float hover_seed_us)
{
    memset(v, 0, sizeof(*v)); /* no samples, zero estimates (0.0f is all zero bits) */
    v->hover_us = hover_seed_us;
}

void vert_accumulate(vert_t *v, const int16_t raw[3])
{
    if (v->n >= 8u) {
        return; /* a stalled slow step: the mean of the first eight is as good */
    }
    v->raw_sum[0] += raw[0];
    v->raw_sum[1] += raw[1];
    v->raw_sum[2] += raw[2];
    v->n++;
}

void vert_update(vert_t *v, const float scale[3], const float offset[3], float roll,
                 float pitch, float cos_tilt, bool at_rest, bool bias_learn,
                 const vert_config_t *cfg, float dt)
{
    if (v->n == 0u || !(dt > 0.0f)) {
        return;
    }
    float k;
    hal_rom_read(&k, &vert_inv_n[v->n], sizeof(k));
    /* Body down axis in body coordinates is (-sin p, sin r cos p, cos r cos p). The horizontal
     * body components of the specific force are small (drag, gusts), so sin p ~ p and
     * sin r cos p ~ r cost nothing measurable; cos_tilt comes from the attitude filter. The
     * specific force's mean along it, summed in the order -p f_x + r f_y + cos_tilt f_z. */
    const float down[3] = {-pitch, roll, cos_tilt};
    float f_down = 0.0f;
    for (int i = 0; i < 3; i++) {
        f_down += ((float)v->raw_sum[i] * k * scale[i] - offset[i]) * down[i];
        v->raw_sum[i] = 0;
    }
    v->n = 0;
    /* Specific force = a - g: along the down axis it reads -g at rest; up is minus down. */
    float raw = -f_down - UNITS_G;
    if (!isfinite(raw)) {
        return;
    }
    if (at_rest) {
        v->bias += (raw - v->bias) * (dt * (1.0f / VERT_BIAS_REST_TAU));
        v->vz = 0.0f;
    } else if (bias_learn) {
        v->bias += (raw - v->bias) * (dt * (1.0f / VERT_BIAS_FLIGHT_TAU));
    }
    v->acc_up = raw - v->bias;
    v->acc_up_lpf += (v->acc_up - v->acc_up_lpf) * VERT_ACC_LPF_K;
    if (!at_rest) {
        v->vz += (v->acc_up - v->vz * cfg->inv_tau) * dt;
    }
}

bool vert_learn_hover(vert_t *v, float collective_us, float cos_tilt, bool learn,
                      const vert_config_t *cfg, float dt)
{
    /* |vz| and |acc_up_lpf| on the bits: vert_update keeps both finite; so are the time
     * constant's inverse (> 0) and cos_tilt < cos_level, which is positive (cos 5 deg), and
     * cos_tilt (att_t's) never NaN or -0 */
    if (!learn || !units_pos(cfg->inv_hover_tc) ||
        (int32_t)units_bits(cos_tilt) < (int32_t)units_bits(cfg->cos_level) ||
        units_abs_above(v->vz, VERT_LEARN_VZ) || units_abs_above(v->acc_up_lpf, VERT_LEARN_ACC)) {
        return false;
    }
    float h = v->hover_us + (collective_us - v->hover_us) * (dt * cfg->inv_hover_tc);
    v->hover_us = units_clampf(h, cfg->hover_min_us, cfg->hover_max_us);
    return true;
}
