/* mixer.c - motor mixing for X and '+' quadrotors; signs in docs/conventions.md. */
#include "flight/mixer.h"

/* Rows: M1..M4; columns: roll, pitch, yaw factors. */
static const float mix_x[MIX_MOTORS][3] = {
    {-1.0f, +1.0f, +1.0f}, /* M1 front right, CCW */
    {-1.0f, -1.0f, -1.0f}, /* M2 rear right,  CW  */
    {+1.0f, -1.0f, +1.0f}, /* M3 rear left,   CCW */
    {+1.0f, +1.0f, -1.0f}, /* M4 front left,  CW  */
};
static const float mix_plus[MIX_MOTORS][3] = {
    {0.0f, +1.0f, -1.0f},  /* M1 front, CW  */
    {-1.0f, 0.0f, +1.0f},  /* M2 right, CCW */
    {0.0f, -1.0f, -1.0f},  /* M3 rear,  CW  */
    {+1.0f, 0.0f, +1.0f},  /* M4 left,  CCW */
};

void mix_apply(mix_frame_t frame, float throttle, float roll, float pitch, float yaw,
               float out[MIX_MOTORS])
{
    const float(*m)[3] = (frame == MIX_FRAME_PLUS) ? mix_plus : mix_x;
    for (int i = 0; i < MIX_MOTORS; i++) {
        out[i] = throttle + m[i][0] * roll + m[i][1] * pitch + m[i][2] * yaw;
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
