/* fxq_trig.c - atan2 and square root in integers (flight/fxq_trig.h). */
/* AVR: the Chaitin-Briggs register allocator gives this file smaller code (measured: 22 B, no
 * cycles lost in the hover). */
#if defined(__AVR__)
#pragma GCC optimize("ira-algorithm=CB")
#endif
#include "flight/fxq_trig.h"

#include "flight/fxq.h"

#define FXQ_PI_Q26 ((int32_t)210828714)   /* pi * 2^26 */
#define FXQ_PI_2_Q26 ((int32_t)105414357) /* pi/2 * 2^26 */

/* n / d in Q15 for 0 <= n <= d < 2^16, d > 0, rounded: a 16-step restoring division (avr-gcc's
 * 32-bit division runs 32 steps). */
static __attribute__((noinline)) int32_t fxq_ratio_q15(uint16_t n, uint16_t d)
{
    uint32_t r = n;
    uint16_t q = 0;
    for (uint8_t i = 0; i < 16; i++) { /* 15 bits and one for rounding */
        r <<= 1;
        q = (uint16_t)(q << 1);
        if (r >= d) {
            r -= d;
            q |= 1u;
        }
    }
    return (int32_t)((q + 1u) >> 1);
}

/* atan(t) for t in [0, 1] (Q15) in rad Q26: t P(t^2), P of degree 4, least-squares fitted for
 * the smallest largest error (2.7e-5 rad), evaluated in Q30. */
static int32_t fxq_atan_unit(int32_t t15)
{
    int16_t t = (int16_t)((t15 > 32767) ? 32767 : t15);
    int16_t t2 = fxq_q15_of_q30_out((int32_t)t * t);
    int32_t p = 23350267;               /*  0.021746631 * 2^30 */
    p = -93364116 + fxq_mul16(p, t2) * 2; /* -0.086952109 */
    p = 194692705 + fxq_mul16(p, t2) * 2; /*  0.181321711 */
    p = -354950155 + fxq_mul16(p, t2) * 2; /* -0.330573092 */
    p = 1073615160 + fxq_mul16(p, t2) * 2; /*  0.999882035 */
    int32_t a30 = (t15 > 32767) ? p : fxq_mul16(p, t) * 2; /* t = 1: P(1) itself */
    return (a30 + 8) >> 4;
}

int32_t fxq_atan2(int32_t y, int32_t x)
{
    uint32_t ux = (uint32_t)((x < 0) ? -x : x), uy = (uint32_t)((y < 0) ? -y : y);
    while ((ux | uy) > 0xFFFFu) {
        ux >>= 1;
        uy >>= 1;
    }
    uint16_t ax = (uint16_t)ux, ay = (uint16_t)uy;
    if (ax == 0u && ay == 0u) {
        return 0;
    }
    uint8_t steep = ay > ax; /* beyond 45 deg: pi/2 - atan(x / y) */
    int32_t a = fxq_atan_unit(steep ? fxq_ratio_q15(ax, ay) : fxq_ratio_q15(ay, ax));
    if (steep) {
        a = FXQ_PI_2_Q26 - a;
    }
    if (x < 0) {
        a = FXQ_PI_Q26 - a;
    }
    return (y < 0) ? -a : a;
}

uint16_t fxq_isqrt(uint32_t n)
{
    uint32_t root = 0, bit = 1ul << 30;
    while (bit > n) {
        bit >>= 2;
    }
    while (bit != 0u) {
        if (n >= root + bit) {
            n -= root + bit;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    /* n is now n0 - root^2: round up when n0 > root^2 + root (the midpoint) */
    return (uint16_t)((n > root && root < 0xFFFFu) ? root + 1u : root);
}
