/* sil_rc_fuzz.h - receiver pulses for the fuzz targets: a 50 Hz frame of PWM edges. */
#ifndef SIL_RC_FUZZ_H
#define SIL_RC_FUZZ_H

#include <stdint.h>

#include "hal/native/sim.h"

/* Queues the edges of one frame whose channels have these widths, if a frame starts in the
 * 4 ms tick before now_us (frames every 20 ms, channel i rising at i x 2.5 ms). */
static inline void fuzz_rc_widths(uint32_t now_us, const uint16_t w[5])
{
    uint32_t frame = now_us / 20000u * 20000u;
    if (now_us - frame >= 4000u) {
        return;
    }
    uint8_t levels = 0;
    for (uint8_t ch = 0; ch < 5; ch++) {
        uint32_t rise = frame + ch * 2500u;
        levels |= (uint8_t)(1u << ch);
        (void)fc_sim_rc_edge(levels, (uint16_t)(rise * 2u));
        levels &= (uint8_t)~(1u << ch);
        (void)fc_sim_rc_edge(levels, (uint16_t)((rise + w[ch]) * 2u));
    }
}

static inline void fuzz_rc_frame(uint32_t now_us)
{
    static const uint16_t centred[5] = {1500, 1500, 1000, 1500, 1500};
    fuzz_rc_widths(now_us, centred);
}

#endif
