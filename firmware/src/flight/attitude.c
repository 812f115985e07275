/* attitude.c - complementary filter (thesis ch. 4) done on the full Euler kinematics.
 *
 * Gyro rates are integrated through the ZYX Euler-rate relation, which carries the yaw coupling
 * the thesis's sketch approximates with sin(yaw rate * dt) terms. The accelerometer pulls roll
 * and pitch towards its gravity direction with time constant tau, but only while the measured
 * specific force is close to 1 g, and only while the vehicle is nearly level: a multirotor holding
 * a tilt accelerates sideways, and its accelerometer then reads the thrust axis ("level") instead
 * of gravity, which would drag the estimate back towards zero during every manoeuvre.
 *
 * The propagation runs every tick, in fixed point (flight/fxq.h): in float it was ~35 soft-float
 * operations and a division (~6,000 AVR cycles). Angles are rad Q26 (1.5e-8 rad), sin and cos
 * Q15 from polynomials evaluated in Q30, 1/cos(pitch) by a Newton step from the last tick's.
 * Beyond 1 rad of roll or pitch (no hover flies there) the float form below takes over. The
 * accelerometer correction (50 Hz) is integer too: the 1 g window on the squared norm, atan2 and
 * the square root of flight/fxq_trig.c (in float: two atan2f, two sqrtf and three divisions,
 * ~10,000 cycles on its tick).
 */
/* AVR: the Chaitin-Briggs register allocator gives this file smaller code (measured: 62 B, no
 * cycles lost in the hover). */
/* and without global CSE (measured: 70 B smaller, the hover unchanged) */
#if defined(__AVR__)
#pragma GCC optimize("ira-algorithm=CB")
#pragma GCC optimize("no-gcse")
#endif
#include "flight/attitude.h"

#include <math.h>
#include <string.h>

#include "flight/fxq.h"
#include "flight/fxq_trig.h"
#include "flight/units.h"

#define ATT_ONE_RAD_Q ((int32_t)1 << ATT_ANG_Q)
#define ATT_SMALL_Q ((int32_t)13421773)   /* 0.2 rad * 2^26 */

static float att_f(int32_t q)
{
    return fxq_to_f(q, ATT_ANG_Q);
}

void att_init(att_t *a)
{
    memset(a, 0, sizeof(*a)); /* zero angles, sines and counts (0.0f is all zero bits) */
    a->cr_q = a->cp_q = 32767;
    att_float_trig(a);
}

void att_set_yaw(att_t *a, float yaw)
{
    yaw = units_wrap_pi(yaw);
    a->yaw_q = fxq_from_f(yaw, ATT_ANG_Q);
    a->yaw = yaw;
}

void att_set(att_t *a, float roll, float pitch, float yaw)
{
    roll = units_wrap_pi(roll);
    a->roll_q = fxq_from_f(roll, ATT_ANG_Q);
    a->pitch_q = fxq_from_f(pitch, ATT_ANG_Q);
    a->roll = roll;
    a->pitch = pitch;
    att_set_yaw(a, yaw);
}

void att_float_trig(att_t *a)
{
    a->cos_tilt = fxq_to_f((int32_t)a->cr_q * a->cp_q, 2 * ATT_TRIG_Q);
}

void att_reset_from_accel(att_t *a, const float acc[3])
{
    att_set(a, atan2f(-acc[1], -acc[2]), atan2f(acc[0], sqrtf(acc[1] * acc[1] + acc[2] * acc[2])),
            0.0f);
}


/* The same inline, without the saturation, for |q30| < 32767.5 * 2^15 (four of the sin/cos
 * conversions below 1 rad, a function call each otherwise). */
static inline __attribute__((always_inline)) int16_t att_q15_in(int32_t q30)
{
    fxq_split_t x;
    x.w = (q30 + 16384) * 2;
    return x.h.hi;
}

/* sin, cos and 1 - cos of |x| < 1 rad (Q26) in Q15: polynomials of degree 7 and 6 in x^2, least-squares
 * fitted for the smallest largest error on [-1, 1] (3.5e-8 and 4.9e-7, below Q15's 1.5e-5),
 * evaluated in Q30 with int16 factors of x^2. */
static void att_sincos_q(int32_t x_q26, int16_t *s, int16_t *c, int16_t *vc)
{
    int32_t x30 = x_q26 * 16;
    int16_t x15 = fxq_q15_of_q30_out(x30); /* saturates within 2e-5 of 1 rad */
    int16_t x2 = att_q15_in((int32_t)x15 * x15);         /* x15^2 < 32767.5 * 2^15 */
    int32_t t, v;
    if ((uint32_t)(x_q26 + ATT_SMALL_Q) < 2u * ATT_SMALL_Q) {
        /* |x| < 0.2 rad, where a hover spends its time: x - x^3/6 (the x^5 term is < 2.7e-6,
         * a tenth of Q15's unit) and x^2/2 - x^4/24 (x^6/720 < 9e-8), four products instead of
         * seven */
        t = fxq_mul16(-178956971, x2) * 2;             /* -1/6 * 2^30, times x^2 */
        v = -fxq_mul16(-536870912 + fxq_mul16(44739243, x2) * 2, x2) * 2; /* -1/2, 1/24 */
    } else {
        int32_t ps = -207335;                          /* -1.9309612e-4 * 2^30 */
        ps = 8944416 + fxq_mul16(ps, x2) * 2;          /* 8.3301370e-3 */
        ps = -178956353 + fxq_mul16(ps, x2) * 2;       /* -0.16666609 */
        t = fxq_mul16(ps, x2) * 2;                     /* x^2 (a1 + a2 x^2 + a3 x^4) */
        int32_t pc = -1443700;                         /* -1.3445503e-3 */
        pc = 44713539 + fxq_mul16(pc, x2) * 2;         /* 4.1642728e-2 */
        pc = -536867002 + fxq_mul16(pc, x2) * 2;       /* -0.49999636 */
        v = -fxq_mul16(pc, x2) * 2; /* 1 - cos: exact 0 at 0, where cos is 1 (32767) */
    }
    *s = att_q15_in(x30 + fxq_mul16(t, x15) * 2);       /* |sin| < 0.85 */
    /* cos rounds to 1 (saturated: 32767) while 1 - cos is at most half a unit */
    *c = (v <= 16384) ? 32767 : att_q15_in(((int32_t)1 << 30) - v);
    *vc = att_q15_in(v);                                 /* 1 - cos < 0.46 */
}

/* 1/cp in Q14 for cp >= 0.5 (Q15): one Newton step y(2 - cp y) from the last tick's value (the
 * pitch moves little in 4 ms: the error squares to below the format's), a division when there
 * is none or it is off by more than 1 %. */
static int16_t att_inv_cp(int16_t cp, int16_t y)
{
    if (y > 0) {
        int32_t e = ((int32_t)1 << 29) - (int32_t)cp * y; /* (1 - cp y) Q29 */
        if (e < (1L << 22) && e > -(1L << 22)) {
            return (int16_t)(y + ((fxq_mul16(e, y) + (1L << 12)) >> 13)); /* Q29 * Q14 / 2^16 */
        }
    }
    return (int16_t)(((int32_t)1 << 29) / cp);
}

/* |v| <= 1 in Q15 (out of line: four calls in the float form) */
static __attribute__((noinline)) int16_t att_q15_f(float v)
{
    return fxq_q15_of_q30_out(fxq_from_f(v, 30));
}

/* The float form, for attitudes beyond the polynomials' range (|roll| or |pitch| >= 1 rad).
 * The rates are taken times dt first and qr dt / cos(pitch) once for the roll and the yaw:
 * six products and a division instead of ten and a division (float rounding apart, the same
 * terms: tests/test_fw_attitude.py holds them to 1e-5 of their size). */
static void att_propagate_float(att_t *a, const int32_t gyro_q[3], float dt)
{
    float g[3];
    for (int i = 0; i < 3; i++) {
        g[i] = fxq_to_f(gyro_q[i], ATT_RATE_Q) * dt; /* rad per step */
    }
    /* the library's sin and cos: this runs beyond 1 rad only, where no hover flies */
    float sr = sinf(a->roll), cr = cosf(a->roll), sp = sinf(a->pitch), cp = cosf(a->pitch);
    if (!units_abs_above(cp, 1e-3f)) {
        /* at +-90 deg pitch the Euler rates are singular: |cp| at least 1e-3, its sign kept
         * (on the bits: |cp| = 1e-3 is set to itself; cp is finite, as the angles are) */
        cp = copysignf(1e-3f, cp);
    }
    float qr_cp = (g[1] * sr + g[2] * cr) / cp;
    att_set(a, a->roll + (g[0] + qr_cp * sp), a->pitch + (g[1] * cr - g[2] * sr),
            a->yaw + qr_cp);
    a->sr_q = att_q15_f(sr);
    a->cr_q = att_q15_f(cr);
    a->sp_q = att_q15_f(sp);
    a->cp_q = att_q15_f(cp);
    a->inv_cp_q = 0;
}

/* dt in us -> the factor that turns a Q20 rate into a Q26 angle step through fxq_mul16:
 * dt * 2^22 up to 7.8 ms (shift 0), else dt * 2^18 (the step times 16). Cached: the loop's dt
 * is nearly always the 4 ms frame. */
static int16_t att_dt_factor(uint32_t dt_us, uint8_t *times16)
{
    static uint32_t us_done;
    static int16_t k;
    static uint8_t big;
    if (dt_us != us_done) {
        us_done = dt_us;
        big = dt_us > 7800u;
        uint32_t d = (dt_us > 100000u) ? 100000u : dt_us;
        k = big ? (int16_t)((d * 17180u + 32768u) >> 16)    /* 2^18 / 1e6 = 0.262144 */
                : (int16_t)((d * 274878u + 32768u) >> 16);  /* 2^22 / 1e6 = 4.194304 */
    }
    *times16 = big;
    return k;
}

void att_propagate(att_t *a, const int32_t gyro[3], uint32_t dt_us)
{
    if (dt_us == 0u) {
        return;
    }
    if (a->roll_q >= ATT_ONE_RAD_Q || a->roll_q <= -ATT_ONE_RAD_Q ||
        a->pitch_q >= ATT_ONE_RAD_Q || a->pitch_q <= -ATT_ONE_RAD_Q) {
        att_propagate_float(a, gyro, (float)dt_us * 1e-6f);
        return;
    }
    int16_t sr, cr, vcr, sp, cp, vcp;
    att_sincos_q(a->roll_q, &sr, &cr, &vcr);
    att_sincos_q(a->pitch_q, &sp, &cp, &vcp);
    int16_t inv_cp = att_inv_cp(cp, a->inv_cp_q); /* |pitch| < 1 rad: cp > 0.54 */
    /* rates Q20 times Q15 / 2^16 = Q19, times Q14 / 2^16 = Q18; w cos as w - w (1 - cos), so
     * that level flight multiplies by exactly 1 */
    int32_t q = gyro[1], r = gyro[2];
    int32_t qr = fxq_mul16_r(q, sr) * 2 + r - fxq_mul16_r(r, vcr) * 2;
    int32_t roll_dot = gyro[0] + fxq_mul16_r(fxq_mul16_r(qr, sp) * 2, inv_cp) * 4;
    int32_t pitch_dot = q - fxq_mul16_r(q, vcr) * 2 - fxq_mul16_r(r, sr) * 2;
    int32_t yaw_dot = fxq_mul16_r(qr, inv_cp) * 4;
    uint8_t times16;
    int16_t k = att_dt_factor(dt_us, &times16);
    int32_t dr = fxq_mul16_r(roll_dot, k), dp = fxq_mul16_r(pitch_dot, k),
            dy = fxq_mul16_r(yaw_dot, k);
    if (times16) {
        dr *= 16;
        dp *= 16;
        dy *= 16;
    }
    a->roll_q = fxq_wrap_pi_q(a->roll_q + dr);
    a->pitch_q += dp;
    a->yaw_q = fxq_wrap_pi_q(a->yaw_q + dy);
    a->sr_q = sr;
    a->cr_q = cr;
    a->sp_q = sp;
    a->cp_q = cp;
    a->inv_cp_q = inv_cp;
    a->roll = att_f(a->roll_q);
    a->pitch = att_f(a->pitch_q);
    a->yaw = att_f(a->yaw_q);
}

/* The correction's constants from its float configuration, rebuilt when it changes (one
 * comparison of the whole configuration: the window, gate and time constant are set
 * together): the 1 g window as squared norms in Q24 (g^2 = 2^24 in Q12), the tilt gate in
 * Q30, k = dt/(tau + dt) in Q30 (also when dt changes). */
typedef struct {
    att_config_t cfg; /* the configuration these were built from */
    uint32_t dt_us;   /* the dt of k (0: none, as att_correct never passes 0) */
    uint32_t lo2, hi2;
    int32_t cos_min, k;
} att_corr_k_t;

static const att_corr_k_t *att_corr_k(const att_config_t *cfg, uint32_t dt_us)
{
    static att_corr_k_t c;
    static bool done;
    if (!done || memcmp(&c.cfg, cfg, sizeof(c.cfg)) != 0) {
        done = true;
        c.cfg = *cfg;
        c.dt_us = 0u;
        float lo = 1.0f - cfg->acc_window, hi = 1.0f + cfg->acc_window;
        c.lo2 = (lo > 0.0f) ? (uint32_t)fxq_from_f_r(lo * lo, 24) : 0u;
        c.hi2 = (hi < 2.8f) ? (uint32_t)fxq_from_f_r(hi * hi, 24) : 0xFFFFFFFFu;
        c.cos_min = fxq_from_f_r(cfg->cos_tilt_max, 2 * ATT_TRIG_Q);
    }
    if (dt_us != c.dt_us) {
        c.dt_us = dt_us;
        float dt = (float)dt_us * 1e-6f;
        c.k = fxq_from_f_r(dt / (cfg->tau + dt), 30);
    }
    return &c;
}

/* (v / 2^s)^2 of v / 2^s as an int16, saturated (beyond the range the window rejects
 * anyway) */
static __attribute__((noinline)) uint32_t att_sq16(int32_t v26, uint8_t s)
{
    int32_t v = v26 >> s;
    int16_t c = (int16_t)((v > 32767) ? 32767 : ((v < -32767) ? -32767 : v));
    return (uint32_t)((int32_t)c * c);
}

void att_correct(att_t *a, const int32_t acc[3], uint32_t dt_us, const att_config_t *cfg)
{
    a->acc_used = false;
    if (dt_us == 0u) {
        return;
    }
    const att_corr_k_t *k = att_corr_k(cfg, dt_us);
    /* Q12 squared: < 3 * 2^30 */
    uint32_t n2 = att_sq16(acc[0], 14) + att_sq16(acc[1], 14) + att_sq16(acc[2], 14);
    int32_t cos_tilt = (int32_t)a->cr_q * a->cp_q;
    if (n2 < k->lo2 || n2 > k->hi2 || cos_tilt < k->cos_min) {
        a->acc_rejected++;
        return;
    }
    /* roll from y and z, pitch from x and the yz norm (accepted: every axis below 2 g) */
    int32_t roll_acc = fxq_atan2(-acc[1], -acc[2]);
    uint32_t h = fxq_isqrt(att_sq16(acc[1], 12) + att_sq16(acc[2], 12)); /* Q14 */
    int32_t pitch_acc = fxq_atan2(acc[0] >> 12, (int32_t)h);
    /* Q26 * Q30 / 2^32 = Q24 */
    a->roll_q = fxq_wrap_pi_q(a->roll_q +
                              fxq_mulhi_r_out(fxq_wrap_pi_q(roll_acc - a->roll_q), k->k) * 4);
    a->pitch_q += fxq_mulhi_r_out(pitch_acc - a->pitch_q, k->k) * 4;
    a->roll = att_f(a->roll_q);
    a->pitch = att_f(a->pitch_q);
    a->acc_used = true;
}

void att_update(att_t *a, const int32_t gyro[3], const int32_t acc[3], uint32_t dt_us,
                const att_config_t *cfg)
{
    if (dt_us == 0u) {
        return;
    }
    att_propagate(a, gyro, dt_us);
    att_correct(a, acc, dt_us, cfg);
}
