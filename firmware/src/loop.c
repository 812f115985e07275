/* loop.c - the order every target runs the firmware in (loop.h); the one place that knows both
 * the flight core and the link, so neither includes the other's insides. */
#include "loop.h"

#include <stdbool.h>

#include "fc.h"
#include "loop_stage.h"
#include "telemetry/mav.h"
#include "telemetry/mav_setup.h"

volatile uint8_t fc_stage; /* loop_stage.h: for the simavr profiler */

/* The ground station's motor test and ESC calibration (telemetry/mav_setup.h). */
static const fc_setup_hooks_t loop_setup = {mav_setup_calibrating, mav_setup_motor_output};

void loop_init(uint32_t now_us)
{
    fc_setup_hooks(&loop_setup);
    fc_init(now_us);
    mav_init(); /* after the parameters: sysid and stream rates come from them */
}

void loop_tick(uint32_t now_us)
{
    bool slow = fc_tick_start(now_us);
    FC_STAGE(MAVLINK);
    /* A tick that carries slow work holds the periodic streams for one tick (mav.h). */
    mav_hold_streams(slow);
    mav_tick(now_us);
    fc_tick_core(now_us);
    FC_STAGE(MAVLINK);
    mav_idle(); /* last: signature hashing in what the tick leaves over */
    FC_STAGE(LOOP);
}
