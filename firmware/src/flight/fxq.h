/* fxq.h - fixed-point arithmetic for the flight loop (internal header: inline code, not part of
 * the SIL's cdef).
 *
 * On the AVR a float multiplication costs ~150 cycles and a float addition or comparison ~100;
 * a 16 x 16 -> 32 bit multiplication is one ~25-cycle libgcc call, an int32 addition four
 * instructions. A 32 x 32 -> 64 bit product through libgcc (__mulsidi3 and a 64-bit shift) costs
 * more than the float one, so the high word of a product is built here from four 16-bit
 * products, and every shift is by 16 or 32 bits (register moves on the AVR; other constant shifts
 * are loops there).
 *
 * Formats used by the loop (value = integer / 2^Q):
 *   rates  rad/s  Q20  (FXQ_RATE_Q)  +-2048 rad/s
 *   angles rad    Q26  (FXQ_ANG_Q)   +-32 rad
 *   trig   1      Q30  (FXQ_TRIG_Q)
 *   pulses us     Q8 in the PIDs, Q4 (MIX_Q_SHIFT) in the mixer
 */
#ifndef FXQ_H
#define FXQ_H

#include <math.h>
#include <stdint.h>

enum { FXQ_RATE_Q = 20, FXQ_ANG_Q = 26, FXQ_TRIG_Q = 30 };

/* The halves of an int32 (both targets are little-endian). Taken through a union so that
 * avr-gcc sees 16-bit operands and calls its widening 16 x 16 multiplications; shifts and casts
 * of the int32 let it fold them back into 32 x 32 ones (__mulsi3). */
typedef union {
    int32_t w;
    struct {
        uint16_t lo;
        int16_t hi;
    } h;
} fxq_split_t;

/* (a * b + bias) / 2^32, floored: the high word from four 16-bit products. */
static inline int32_t fxq_mulhi_b(int32_t a, int32_t b, uint32_t bias)
{
    fxq_split_t x, y;
    x.w = a;
    y.w = b;
    int32_t hh = (int32_t)x.h.hi * y.h.hi;
    int32_t hl = (int32_t)x.h.hi * (int32_t)y.h.lo; /* signed x unsigned */
    int32_t lh = (int32_t)x.h.lo * (int32_t)y.h.hi;
    uint32_t ll = (uint32_t)x.h.lo * y.h.lo;
    /* a*b = hh 2^32 + (hl + lh) 2^16 + ll; the middle terms split into their high and low
     * halves so no sum overflows 32 bits */
    uint32_t low = (uint32_t)(uint16_t)hl + (uint16_t)lh + (ll >> 16) + bias;
    return hh + (hl >> 16) + (lh >> 16) + (int32_t)(low >> 16);
}

/* floor(a * b / 2^32), exact. */
static inline int32_t fxq_mulhi(int32_t a, int32_t b)
{
    return fxq_mulhi_b(a, b, 0u);
}

/* a * b / 2^32 rounded to nearest (ties up). */
static inline int32_t fxq_mulhi_r(int32_t a, int32_t b)
{
    return fxq_mulhi_b(a, b, 0x8000u);
}

/* fxq_mulhi_r out of line, and an angle in rad Q26 (FXQ_ANG_Q) brought back into [-pi, pi]
 * from within one turn of it: one copy for the estimators' slow steps (flight/fxq.c). */
int32_t fxq_mulhi_r_out(int32_t a, int32_t b);
int32_t fxq_wrap_pi_q(int32_t v);

static inline int32_t fxq_clamp(int32_t v, int32_t lim)
{
    return (v > lim) ? lim : ((v < -lim) ? -lim : v);
}

/* Float -> Q for values known finite and in range (ldexpf moves the exponent only; truncation
 * towards zero errs by less than one unit of the format). */
static inline int32_t fxq_from_f(float v, int q)
{
    /* v * 2^q by the exponent bits (what ldexpf does, without its call and special cases):
     * exact for a normal v whose result is in range; a zero or denormal v becomes a value
     * below 1 that truncates to 0, as it should. */
    union {
        float f;
        uint32_t u;
    } x = {v};
    x.u += (uint32_t)q << 23;
    return (int32_t)x.f;
}

/* The same, rounded to nearest and saturated: for coefficients built once per parameter
 * change (flight/fxq.c: one copy of its float work). */
int32_t fxq_from_f_r(float v, int q);

/* v / 2^q for 0 <= q <= 30 (the loop's formats): the conversion, then the exponent lowered in
 * its bits (flight/fxq.c; |v| >= 1 keeps the result normal: exact, as ldexpf would be, and
 * without its call and special cases). q arrives as q << 7, the exponent's place in the high
 * half of the float's bits, so that the shift is the compiler's, not the AVR's. */
float fxq_to_f_k(int32_t v, uint16_t q_hi);

static inline float fxq_to_f(int32_t v, int q)
{
    return fxq_to_f_k(v, (uint16_t)(q << 7));
}

/* floor(a * b / 2^16), exact: two 16 x 16 bit products (~60 AVR cycles inline; the four of
 * fxq_mulhi cost as much as a float multiplication). The loop's coefficients are int16 for this:
 * a parameter then has 15 bits of resolution in its format, far finer than it is set. On the
 * AVR a hand-written routine (flight/fxq.c) computes the same product: called from inline asm
 * with its registers named, it costs the caller no saved registers and ~half the cycles. */
#if defined(__AVR__)
#define FXQ_MUL16_AVR(name, a, b)                                                              \
    do {                                                                                       \
        register int32_t fxq_r_ __asm__("r22") = (a);                                          \
        register int16_t fxq_k_ __asm__("r20") = (b);                                          \
        __asm__("call " name                                                                   \
                : "+r"(fxq_r_)                                                                 \
                : "r"(fxq_k_)                                                                  \
                : "r0", "r18", "r19", "r26", "r27", "r30", "r31");                             \
        return fxq_r_;                                                                         \
    } while (0)

static inline __attribute__((always_inline)) int32_t fxq_mul16(int32_t a, int16_t b)
{
    FXQ_MUL16_AVR("fxq_mul16_avr", a, b);
}

/* a * b / 2^16 rounded to nearest: for sums of several products, whose floors would add up
 * to a bias. */
static inline __attribute__((always_inline)) int32_t fxq_mul16_r(int32_t a, int16_t b)
{
    FXQ_MUL16_AVR("fxq_mul16r_avr", a, b);
}
#else
static inline __attribute__((always_inline)) int32_t fxq_mul16(int32_t a, int16_t b)
{
    fxq_split_t x;
    x.w = a;
    int32_t hi = (int32_t)x.h.hi * b;
    int32_t lo = (int32_t)x.h.lo * (int32_t)b; /* unsigned x signed */
    return hi + (lo >> 16);
}

/* a * b / 2^16 rounded to nearest: for sums of several products, whose floors would add up
 * to a bias. */
static inline __attribute__((always_inline)) int32_t fxq_mul16_r(int32_t a, int16_t b)
{
    fxq_split_t x;
    x.w = a;
    int32_t hi = (int32_t)x.h.hi * b;
    int32_t lo = (int32_t)x.h.lo * (int32_t)b;
    return hi + ((lo + 0x8000L) >> 16);
}
#endif

/* v / 2^15 rounded, as an int16 saturated at +-32767: the high word of 2 (v + 2^14), since a
 * constant shift by 15 is a 15-step loop on the AVR. */
static inline int16_t fxq_q15_of_q30(int32_t v)
{
    if (v >= 1073725440L) { /* (32767.5) * 2^15 */
        return 32767;
    }
    if (v <= -1073725440L) {
        return -32767;
    }
    fxq_split_t x;
    x.w = (v + 16384) * 2;
    return x.h.hi;
}

/* The same out of line (flight/fxq.c): one copy for the estimators' slow steps. */
int16_t fxq_q15_of_q30_out(int32_t v);

/* A coefficient in Q format q as an int16, rounded, saturated at +-32767 (flight/fxq.c). */
int16_t fxq_coef(float v, int q);

#endif
