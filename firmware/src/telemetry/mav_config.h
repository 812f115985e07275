/* mav_config.h - the MAVLink build configuration, shared by every file that sees mavlink_types.h.
 *
 * mavlink_message_t's size depends on MAVLINK_MAX_PAYLOAD_LEN, so mav.c and mav_auth.c must
 * agree on it: both include this header before any generated one.
 */
#ifndef MAV_CONFIG_H
#define MAV_CONFIG_H

#define MAVLINK_HELPER static inline
#define MAVLINK_COMM_NUM_BUFFERS 1
/* Largest payload accepted: SETUP_SIGNING 42, SET_ATTITUDE_TARGET 39, RC_CHANNELS_OVERRIDE 38,
 * COMMAND_INT 35. 46 makes the payload area exactly six 64-bit words. Longer frames are counted
 * and skipped. */
#define MAVLINK_MAX_PAYLOAD_LEN 46
#define MAVLINK_EXTERNAL_RX_STATUS
#define MAVLINK_EXTERNAL_RX_BUFFER
#define MAVLINK_GET_MSG_ENTRY
/* Signatures are checked by telemetry/mav_auth.c, spread over loop ticks (the generated check
 * would hash a whole frame inside the parser, ~2 AVR ticks of CPU at once). */
#define MAVLINK_NO_SIGN_PACKET
#define MAVLINK_NO_SIGNATURE_CHECK
#define MAVLINK_USE_CONVENIENCE_FUNCTIONS

/* The frame CRC (CRC-16/MCRF4XX, X.25): on the AVR avr-libc's _crc_ccitt_update is the same
 * function in hand-written assembly; every byte sent and received goes through it. */
#ifdef __AVR__
#include <util/crc16.h>
#define HAVE_CRC_ACCUMULATE
static inline void crc_accumulate(uint8_t data, uint16_t *crcAccum)
{
    *crcAccum = _crc_ccitt_update(*crcAccum, data);
}
#endif

#include "mavlink_types.h"

#endif
