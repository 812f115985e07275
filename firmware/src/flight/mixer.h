/* mixer.h - throttle/roll/pitch/yaw commands -> four motor pulses (docs/conventions.md). */
#ifndef MIXER_H
#define MIXER_H

enum { MIX_MOTORS = 4 };
typedef enum { MIX_FRAME_X = 0, MIX_FRAME_PLUS = 1 } mix_frame_t;

/* Commands in microseconds of ESC pulse; out[] is not clamped. */
void mix_apply(mix_frame_t frame, float throttle, float roll, float pitch, float yaw,
               float out[MIX_MOTORS]);
/* Clamps to [lo, hi]. When a motor would exceed hi, all are shifted down first so the
 * attitude differential survives (throttle gives way before control does). */
void mix_limit(float out[MIX_MOTORS], float lo, float hi);

#endif
