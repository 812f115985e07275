/* mixer.h - throttle/roll/pitch/yaw commands -> four motor pulses (docs/conventions.md). */
#ifndef MIXER_H
#define MIXER_H

#include <stdint.h>

enum { MIX_MOTORS = 4 };
typedef enum { MIX_FRAME_X = 0, MIX_FRAME_PLUS = 1 } mix_frame_t;

/* Commands in microseconds of ESC pulse; out[] is not clamped. */
void mix_apply(mix_frame_t frame, float throttle, float roll, float pitch, float yaw,
               float out[MIX_MOTORS]);
/* Clamps to [lo, hi]. When a motor would exceed hi, all are shifted down first so the
 * attitude differential survives (throttle gives way before control does). */
void mix_limit(float out[MIX_MOTORS], float lo, float hi);

/* The same two steps in integers, pulses in 1/16 us (MIX_Q_ONE per us): the loop's path. On the
 * AVR a float addition or comparison costs ~100 cycles, an int32 one 4; 1/16 us is far below
 * the 1 us the ESC timer resolves (0.5 us) and the 1 us the pulses are rounded to. */
enum { MIX_Q_SHIFT = 4, MIX_Q_ONE = 1 << MIX_Q_SHIFT };
void mix_apply_q(mix_frame_t frame, int32_t throttle, int32_t roll, int32_t pitch, int32_t yaw,
                 int32_t out[MIX_MOTORS]);
void mix_limit_q(int32_t out[MIX_MOTORS], int32_t lo, int32_t hi);

#endif
