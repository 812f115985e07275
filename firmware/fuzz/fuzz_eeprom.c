/* fuzz_eeprom.c - the boot-time loaders (parameter store, signing key and timestamps) on
 * arbitrary EEPROM images.
 *
 * Input: bytes written over an erased EEPROM; a short input is spread over both parameter copies
 * and the signing area. Invariants: after boot every parameter is in range; a save followed by a
 * load reproduces every value; a second boot on the saved image loads it whole.
 */
#include "fuzz_common.h"

#include "config/eeprom_map.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > HAL_EEPROM_SIZE) {
        return 0;
    }
    fc_sim_reset();
    fc_sim_eeprom_erase();
    uint8_t *ee = fc_sim_eeprom();
    if (size <= 1024u) {
        /* small inputs: the same bytes at the start of both copies and of the signing area */
        memcpy(ee + EEMAP_PARAM_A, data, size);
        memcpy(ee + EEMAP_PARAM_B, data, size);
        size_t n = size < (size_t)(HAL_EEPROM_SIZE - EEMAP_SIGN_TS) ? size
                                                                 : (size_t)(HAL_EEPROM_SIZE - EEMAP_SIGN_TS);
        memcpy(ee + EEMAP_SIGN_TS, data, n);
    } else {
        memcpy(ee, data, size);
    }
    fuzz_boot(1);
    fuzz_check_params();
    float snap[PARAM_COUNT];
    memcpy(snap, param_values, sizeof(snap));
    param_save_t s = param_save(0);
    FUZZ_CHECK(s == PARAM_SAVE_OK || s == PARAM_SAVE_UNCHANGED);
    param_load_t r = param_load();
    FUZZ_CHECK(r == PARAM_LOAD_OK);
    FUZZ_CHECK(memcmp(snap, param_values, sizeof(snap)) == 0);
    for (int i = 0; i < 4; i++) {
        fuzz_tick();
    }
    fuzz_boot(1);
    FUZZ_CHECK(fc_state()->param_load == PARAM_LOAD_OK);
    FUZZ_CHECK(memcmp(snap, param_values, sizeof(snap)) == 0);
    return 0;
}
