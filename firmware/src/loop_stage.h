/* loop_stage.h - which part of the 4 ms loop is running: one byte that the simavr harness's
 * profiler reads after every instruction to split the busy cycles by stage (interrupts are
 * told apart by vector, not by this byte). A mark is one 2-cycle store; the loop sets a dozen.
 * The stage a mark opens lasts until the next mark: new work gets its own stage (add it at
 * the end of the list) or belongs to the one it runs in. */
#ifndef LOOP_STAGE_H
#define LOOP_STAGE_H

#include <stdint.h>

/* X(name, label); IDLE must stay 0: the harness ends a tick at the first sleep in IDLE. */
#define FC_STAGE_LIST(X)                                                                       \
    X(IDLE, "tick wait")                                                                       \
    X(LOOP, "loop")                                                                            \
    X(SENSOR, "sensor read")                                                                   \
    X(MAVLINK, "mavlink")                                                                      \
    X(RECEIVER, "receiver")                                                                    \
    X(BATTERY, "battery")                                                                      \
    X(ESTIMATE, "estimate")                                                                    \
    X(CONTROL, "control")                                                                      \
    X(MIXER, "mixer")                                                                          \
    X(ESC, "esc")                                                                              \
    X(SLOW, "slow work")                                                                       \
    X(STATUS, "status")

#define FC_STAGE_ENUM(name, label) FC_STAGE_##name,
typedef enum { FC_STAGE_LIST(FC_STAGE_ENUM) FC_STAGE_COUNT } fc_stage_t;
#undef FC_STAGE_ENUM

extern volatile uint8_t fc_stage;
#define FC_STAGE(s) (fc_stage = (uint8_t)(FC_STAGE_##s))

#endif
