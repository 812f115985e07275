/* eeprom_map.h - who owns which bytes of the 4 KB EEPROM. */
#ifndef EEPROM_MAP_H
#define EEPROM_MAP_H

enum {
    /* Parameter store: two copies, written alternately (config/param_store.c). */
    EEMAP_PARAM_A = 0,
    EEMAP_PARAM_B = 1024,
    EEMAP_PARAM_COPY_LEN = 1024,
    /* MAVLink signing (telemetry/mav_auth.c): timestamp slots used in turn (wear), then the key. */
    EEMAP_SIGN_TS = 3968,
    EEMAP_SIGN_TS_SLOTS = 8,
    EEMAP_SIGN_TS_LEN = 8,
    EEMAP_SIGN_KEY = 4032,
    EEMAP_SIGN_KEY_LEN = 36
};

#endif
