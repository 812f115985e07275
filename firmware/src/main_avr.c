/* main_avr.c - board entry: one loop_tick() per 4 ms frame of the ESC timer. */
#include <stdint.h>

#include "fc.h"
#include "hal/hal.h"
#include "loop.h"
#include "loop_stage.h"

int main(void)
{
    hal_init();
    loop_init(hal_micros());
    for (;;) {
        FC_STAGE(IDLE); /* the harness ends a tick at the first sleep in this stage */
        uint8_t frames = hal_tick_wait();
        FC_STAGE(LOOP);
        uint16_t t0 = hal_timer_now();
        loop_tick(hal_micros());
        /* Timer5 runs during ISRs, so interrupt time inside the tick is included. */
        fc_loop_record((uint16_t)(hal_timer_now() - t0), frames);
        hal_watchdog_kick();
    }
}
