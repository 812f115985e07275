/* fxq_check.c - the AVR's hand-written fixed-point routines (flight/fxq.c) against the C forms
 * they replace, on the AVR itself (tests/test_avr_fxq.py runs this image in the HIL harness and
 * reads fxq_check_result). The C forms are the ones the native build uses. */
#include <avr/interrupt.h>
#include <avr/sleep.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#include "flight/fxq.h"

/* the harness looks the flight core up by this name when it starts; this image has none */
volatile uint8_t fc;

struct {
    uint32_t done;      /* 0x600D when finished */
    uint32_t pairs;     /* operand pairs checked */
    uint32_t bad_mul;   /* fxq_mul16 differing from the C form */
    uint32_t bad_mul_r; /* fxq_mul16_r */
    uint32_t bad_to_f;  /* fxq_to_f differing from ldexpf((float)v, -q) in its bits */
    int32_t first_a;    /* the first differing pair, if any */
    int16_t first_b;
} volatile fxq_check_result;

static int32_t ref_mul16(int32_t a, int16_t b)
{
    fxq_split_t x;
    x.w = a;
    return (int32_t)x.h.hi * b + (((int32_t)x.h.lo * (int32_t)b) >> 16);
}

static int32_t ref_mul16_r(int32_t a, int16_t b)
{
    fxq_split_t x;
    x.w = a;
    return (int32_t)x.h.hi * b + ((((int32_t)x.h.lo * (int32_t)b) + 0x8000L) >> 16);
}

static uint32_t bits(float f)
{
    union {
        float f;
        uint32_t u;
    } x = {f};
    return x.u;
}

/* noinline: the routines are called as the loop calls them, through their inline asm */
__attribute__((noinline)) static int32_t asm_mul16(int32_t a, int16_t b)
{
    return fxq_mul16(a, b);
}

__attribute__((noinline)) static int32_t asm_mul16_r(int32_t a, int16_t b)
{
    return fxq_mul16_r(a, b);
}

static uint32_t s_rng = 12345u;

static uint32_t rnd(void)
{
    s_rng ^= s_rng << 13;
    s_rng ^= s_rng >> 17;
    s_rng ^= s_rng << 5;
    return s_rng;
}

static void check(int32_t a, int16_t b)
{
    fxq_check_result.pairs++;
    bool bad = false;
    if (asm_mul16(a, b) != ref_mul16(a, b)) {
        fxq_check_result.bad_mul++;
        bad = true;
    }
    if (asm_mul16_r(a, b) != ref_mul16_r(a, b)) {
        fxq_check_result.bad_mul_r++;
        bad = true;
    }
    if (bad && fxq_check_result.bad_mul + fxq_check_result.bad_mul_r == 1u) {
        fxq_check_result.first_a = a;
        fxq_check_result.first_b = b;
    }
    /* the loop's formats: q 0..30 */
    uint8_t q = (uint8_t)(rnd() % 31u);
    if (bits(fxq_to_f_k(a, (uint16_t)(q << 7))) != bits(ldexpf((float)a, -(int)q))) {
        fxq_check_result.bad_to_f++;
    }
}

int main(void)
{
    static const int32_t ea[] = {0, 1, -1, 2, 32767, -32768, 65535, 65536, -65536, 0x7fffffff,
                                 (int32_t)0x80000000, 0x12345678, -0x12345678, 0x0000ffff,
                                 (int32_t)0xffff0000, 0x00008000, -0x00008000};
    static const int16_t eb[] = {0, 1, -1, 2, 32767, -32768, 0x1234, -0x1234, 0x00ff, -0x0100,
                                 0x4000};
    for (uint8_t i = 0; i < sizeof ea / sizeof ea[0]; i++) {
        for (uint8_t j = 0; j < sizeof eb / sizeof eb[0]; j++) {
            check(ea[i], eb[j]);
        }
    }
    for (uint16_t k = 0; k < 6000u; k++) {
        int32_t a = (int32_t)rnd();
        int16_t b = (int16_t)rnd();
        if (k & 1u) {
            a >>= (rnd() & 31u); /* small values too: the loop's signals */
        }
        check(a, b);
    }
    fxq_check_result.done = 0x600Du;
    cli();
    for (;;) {
        sleep_cpu();
    }
}
