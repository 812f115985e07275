/* fxq.c - the out-of-line parts of flight/fxq.h and flight/units.h: the parameter-time
 * conversions (they run once per parameter change, and a copy in every module would cost
 * flash), and the helpers several modules' slow steps share (angle wraps, the rounded high
 * product, the Q15 conversion, the float clamp): one copy each instead of one per caller. */
#include "flight/fxq.h"

#include "flight/units.h"

float units_wrap_pi(float a)
{
    while (a > UNITS_PI) {
        a -= 2.0f * UNITS_PI;
    }
    while (a < -UNITS_PI) {
        a += 2.0f * UNITS_PI;
    }
    return a;
}

/* AVR: the Chaitin-Briggs allocator makes this product 70 B shorter (measured) */
#if defined(__AVR__)
__attribute__((optimize("ira-algorithm=CB")))
#endif
int32_t fxq_mulhi_r_out(int32_t a, int32_t b)
{
    return fxq_mulhi_r(a, b);
}

#define FXQ_PI_Q26 ((int32_t)210828714) /* pi * 2^26 */

int32_t fxq_wrap_pi_q(int32_t v)
{
    if (v > FXQ_PI_Q26) {
        v -= 2 * FXQ_PI_Q26;
    } else if (v < -FXQ_PI_Q26) {
        v += 2 * FXQ_PI_Q26;
    }
    return v;
}

float units_clampf(float v, float lo, float hi)
{
    return (v < lo) ? lo : ((v > hi) ? hi : v);
}

int16_t fxq_q15_of_q30_out(int32_t v)
{
    return fxq_q15_of_q30(v);
}

int32_t fxq_from_f_r(float v, int q)
{
    float s = ldexpf(v, q);
    if (!(s < 2147483520.0f)) { /* also NaN */
        return (s > 0.0f) ? INT32_MAX : 0;
    }
    if (s < -2147483520.0f) {
        return -INT32_MAX;
    }
    /* s + 0.5 away from zero: the half with s's sign bit (s - 0.5 is s + -0.5) */
    uint32_t h = units_bits(0.5f) | (units_bits(s) & 0x80000000u);
    float half;
    memcpy(&half, &h, sizeof(half));
    return (int32_t)(s + half);
}

#if !defined(__AVR__) /* the AVR's is below, in assembly */
float fxq_to_f_k(int32_t v, uint16_t q_hi)
{
    union {
        float f;
        uint16_t h[2]; /* little-endian on both targets: h[1] holds sign and exponent */
    } x = {(float)v};
    if (v != 0) {
        x.h[1] = (uint16_t)(x.h[1] - q_hi);
    }
    return x.f;
}
#endif

int16_t fxq_coef(float v, int q)
{
    int32_t c = fxq_from_f_r(v, q);
    return (int16_t)((c > 32767) ? 32767 : ((c < -32767) ? -32767 : c));
}

#if defined(__AVR__)
/* fxq_mul16 and fxq_mul16_r on the AVR (flight/fxq.h calls them from inline asm, so the
 * compiler knows the exact registers they touch): a in r25:r22, b in r21:r20, the result in
 * r25:r22; r0, r18, r19, r26, r27, r30, r31 are clobbered, r1 is zero again on return. The
 * unsigned 32 x 16 product's bytes 1..5 from eight MULs, then the two's-complement
 * corrections (b < 0: minus a * 2^16; a < 0: minus b * 2^32); bytes 2..5 are the result. In C
 * the same product was two libgcc calls with their operand moves and a sign-extended shift,
 * ~100 cycles; this is ~50 with the call. */
#define FXQ_MUL16_BODY(round)                                                                  \
    "clr r18\n\t"                                                                              \
    "mul r24, r20\n\t" /* A2 B0 at byte 2 */                                                   \
    "movw r26, r0\n\t"                                                                         \
    "mul r25, r21\n\t" /* A3 B1 at byte 4 */                                                   \
    "movw r30, r0\n\t"                                                                         \
    "mul r22, r20\n\t" /* A0 B0: only its high byte (byte 1) reaches the result */             \
    "mov r19, r1\n\t" round                                                                    \
    "mul r22, r21\n\t" /* A0 B1 at byte 1 */                                                   \
    "add r19, r0\n\tadc r26, r1\n\tadc r27, r18\n\tadc r30, r18\n\tadc r31, r18\n\t"           \
    "mul r23, r20\n\t" /* A1 B0 at byte 1 */                                                   \
    "add r19, r0\n\tadc r26, r1\n\tadc r27, r18\n\tadc r30, r18\n\tadc r31, r18\n\t"           \
    "mul r23, r21\n\t" /* A1 B1 at byte 2 */                                                   \
    "add r26, r0\n\tadc r27, r1\n\tadc r30, r18\n\tadc r31, r18\n\t"                           \
    "mul r24, r21\n\t" /* A2 B1 at byte 3 */                                                   \
    "add r27, r0\n\tadc r30, r1\n\tadc r31, r18\n\t"                                           \
    "mul r25, r20\n\t" /* A3 B0 at byte 3 */                                                   \
    "add r27, r0\n\tadc r30, r1\n\tadc r31, r18\n\t"                                           \
    "sbrs r21, 7\n\trjmp 1f\n\t"                                                               \
    "sub r26, r22\n\tsbc r27, r23\n\tsbc r30, r24\n\tsbc r31, r25\n"                           \
    "1:\tsbrs r25, 7\n\trjmp 2f\n\t"                                                           \
    "sub r30, r20\n\tsbc r31, r21\n"                                                           \
    "2:\tmovw r22, r26\n\tmovw r24, r30\n\t"                                                   \
    "clr r1\n\tret\n"

__asm__(".section .text.fxq_mul16_avr,\"ax\",@progbits\n"
        ".global fxq_mul16_avr\n"
        "fxq_mul16_avr:\n\t" FXQ_MUL16_BODY("")
        ".section .text.fxq_mul16r_avr,\"ax\",@progbits\n"
        ".global fxq_mul16r_avr\n"
        "fxq_mul16r_avr:\n\t" FXQ_MUL16_BODY(
            "ldi r18, 0x80\n\tadd r19, r18\n\tclr r18\n\tadc r26, r18\n\tadc r27, r18\n\t"
            "adc r30, r18\n\tadc r31, r18\n\t") /* + 2^15: rounded */
        /* fxq_to_f_k: v in r25:r22, q << 7 in r21:r20. In C it saved eighteen registers
         * around the conversion (-mcall-prologues); here only q is kept, on the stack. */
        ".section .text.fxq_to_f_k,\"ax\",@progbits\n"
        ".global fxq_to_f_k\n"
        "fxq_to_f_k:\n\t"
        "mov r0, r22\n\tor r0, r23\n\tor r0, r24\n\tor r0, r25\n\t"
        "breq 1f\n\t" /* 0 converts to +0.0: the same bits */
        "push r20\n\tpush r21\n\t"
        "call __floatsisf\n\t"
        "pop r21\n\tpop r20\n\t"
        "sub r24, r20\n\tsbc r25, r21\n"
        "1:\tret\n"
        ".text\n");
#endif
