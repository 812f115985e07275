/* events.c - the core's event queue for the ground station (STATUSTEXT, drained by telemetry):
 * a fixed ring in fc_t, pushed from the loop and from commands, never blocking. */
#include <stdbool.h>
#include <stdint.h>

#include "fc.h"

extern fc_t fc;

void fc_event_push(uint8_t code, uint8_t arg)
{
    if (fc.ev_count >= FC_EVENT_QUEUE) {
        fc.ev_dropped++;
        return;
    }
    uint8_t slot = (uint8_t)((fc.ev_head + fc.ev_count) % FC_EVENT_QUEUE);
    fc.events[slot].code = code;
    fc.events[slot].arg = arg;
    fc.ev_count++;
}

bool fc_event_pop(fc_event_t *out)
{
    if (fc.ev_count == 0) {
        return false;
    }
    *out = fc.events[fc.ev_head];
    fc.ev_head = (uint8_t)((fc.ev_head + 1) % FC_EVENT_QUEUE);
    fc.ev_count--;
    return true;
}
