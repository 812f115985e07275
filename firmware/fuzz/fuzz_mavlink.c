/* fuzz_mavlink.c - the MAVLink byte stream into the firmware: parser, gate and every handler.
 *
 * Input: byte 0 chooses the set-up (bit 0: a signing key is set, fuzz_key; bit 1: the receiver
 * holds the sticks centred with low throttle, so arming by command can succeed); the rest is what
 * the ground station sends, fed at the line rate (46 bytes per 4 ms tick), then 12 more ticks
 * so verification (two ticks a frame natively) and replies finish. Invariants: ESC 1000 us while disarmed (every tick), every
 * parameter in range, and with a key set no parameter changes at all unless a signed frame was
 * verified.
 */
#include "fuzz_common.h"

#include "sil_rc_fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > 4096) {
        return 0;
    }
    uint8_t mode = data[0];
    data++;
    size--;
    fuzz_boot(0);
    if (mode & 1u) {
        (void)mav_auth_setup(fuzz_key, 1000u);
    }
    float before[PARAM_COUNT];
    memcpy(before, param_values, sizeof(before));
    size_t off = 0;
    uint16_t ticks = 0;
    while ((off < size || ticks < 12u) && ticks < 400u) {
        if (mode & 2u) {
            fuzz_rc_frame(fuzz_now); /* sticks centred, throttle low */
        }
        size_t n = size - off < 46u ? size - off : 46u;
        if (n > 0) {
            fc_sim_uart_rx_push(data + off, (uint16_t)n);
            off += n;
        } else {
            ticks++;
        }
        fuzz_tick();
    }
    fuzz_check_params();
    if ((mode & 1u) && mav_auth_stats()->verified == 0u && mav_auth_key_set()) {
        FUZZ_CHECK(memcmp(before, param_values, sizeof(before)) == 0);
        FUZZ_CHECK(!fuzz_is_armed());
    }
    return 0;
}
