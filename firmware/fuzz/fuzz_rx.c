/* fuzz_rx.c - the receiver edge decoder on arbitrary edge streams.
 *
 * Input: records of (levels, stamp lo, stamp hi, time step) bytes. Invariant: every width the
 * decoder keeps is inside [RC_MIN_US, RC_MAX_US] (or 0 before the first).
 */
#include "fuzz_common.h"

#include "rx/rx.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    rc_t rc;
    rc_init(&rc);
    uint32_t now = 0;
    for (size_t i = 0; i + 4 <= size; i += 4) {
        uint16_t stamp = (uint16_t)(data[i + 1] | (data[i + 2] << 8));
        now += (uint32_t)data[i + 3] * 16u;
        rc_feed(&rc, data[i], stamp, now);
        for (uint8_t ch = 0; ch < RC_CHANNELS; ch++) {
            FUZZ_CHECK(rc.width_us[ch] == 0u ||
                       (rc.width_us[ch] >= RC_MIN_US && rc.width_us[ch] <= RC_MAX_US));
        }
        (void)rc_sticks_fresh(&rc, now, 100000u);
    }
    return 0;
}
