/* mixer.c - motor mixing for X and '+' quadrotors; signs in docs/conventions.md. */
#include "flight/mixer.h"

/* Written out rather than as a factor table: on the AVR each float multiplication by +-1 costs
 * ~150 cycles, twelve of them every tick. Signs per docs/conventions.md. */
void mix_apply(mix_frame_t frame, float throttle, float roll, float pitch, float yaw,
               float out[MIX_MOTORS])
{
    if (frame == MIX_FRAME_PLUS) {
        out[0] = throttle + pitch - yaw; /* M1 front, CW  */
        out[1] = throttle - roll + yaw;  /* M2 right, CCW */
        out[2] = throttle - pitch - yaw; /* M3 rear,  CW  */
        out[3] = throttle + roll + yaw;  /* M4 left,  CCW */
    } else {
        out[0] = throttle - roll + pitch + yaw; /* M1 front right, CCW */
        out[1] = throttle - roll - pitch - yaw; /* M2 rear right,  CW  */
        out[2] = throttle + roll - pitch + yaw; /* M3 rear left,   CCW */
        out[3] = throttle + roll + pitch - yaw; /* M4 front left,  CW  */
    }
}

void mix_limit(float out[MIX_MOTORS], float lo, float hi)
{
    float top = out[0];
    for (int i = 1; i < MIX_MOTORS; i++) {
        if (out[i] > top) {
            top = out[i];
        }
    }
    if (top > hi) {
        float shift = top - hi;
        for (int i = 0; i < MIX_MOTORS; i++) {
            out[i] -= shift;
        }
    }
    for (int i = 0; i < MIX_MOTORS; i++) {
        if (out[i] > hi) {
            out[i] = hi;
        } else if (out[i] < lo) {
            out[i] = lo;
        }
    }
}

void mix_apply_q(mix_frame_t frame, int32_t throttle, int32_t roll, int32_t pitch, int32_t yaw,
                 int32_t out[MIX_MOTORS])
{
    if (frame == MIX_FRAME_PLUS) {
        out[0] = throttle + pitch - yaw;
        out[1] = throttle - roll + yaw;
        out[2] = throttle - pitch - yaw;
        out[3] = throttle + roll + yaw;
    } else {
        out[0] = throttle - roll + pitch + yaw;
        out[1] = throttle - roll - pitch - yaw;
        out[2] = throttle + roll - pitch + yaw;
        out[3] = throttle + roll + pitch - yaw;
    }
}

void mix_limit_q(int32_t out[MIX_MOTORS], int32_t lo, int32_t hi)
{
    int32_t top = out[0];
    for (int i = 1; i < MIX_MOTORS; i++) {
        if (out[i] > top) {
            top = out[i];
        }
    }
    int32_t shift = (top > hi) ? top - hi : 0;
    for (int i = 0; i < MIX_MOTORS; i++) {
        int32_t v = out[i] - shift;
        out[i] = (v > hi) ? hi : ((v < lo) ? lo : v);
    }
}
