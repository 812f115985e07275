/* loop.h - the firmware's entry point, the same on every target: main_avr.c on the board, the
 * SIL and the fuzz harness on the host call these and nothing else of the loop. */
#ifndef LOOP_H
#define LOOP_H

#include <stdint.h>

/* Parameters, flight core, then the link (its sysid and stream rates come from the parameters). */
void loop_init(uint32_t now_us);
/* One 4 ms frame, in this order: tick timing and the IMU read started (fc_tick_start); the link
 * (mav_tick), over the bus transfer, telling the previous tick; the core (fc_tick_core: receiver,
 * estimate, arming, control, ESCs, status); the link's idle work (mav_idle) in what is left. */
void loop_tick(uint32_t now_us);

#endif
