/* mav_linkq.h - receive link quality for SYS_STATUS drop_rate_comm.
 *
 * Loss is measured from sequence gaps per sender (up to MAV_LINKQ_SENDERS, the ground station and
 * a companion or two), over a sliding window of MAV_LINKQ_BUCKETS buckets, so one burst of garbage
 * ages out instead of staying in a lifetime ratio. Frames of messages outside the dialect still
 * carry their sender's sequence number: they advance the sequence and count as received (never
 * as lost). Frames that fail their CRC count as errors.
 */
#ifndef MAV_LINKQ_H
#define MAV_LINKQ_H

#include <stdbool.h>
#include <stdint.h>

enum {
    MAV_LINKQ_SENDERS = 4,
    MAV_LINKQ_BUCKETS = 5
};
#define MAV_LINKQ_BUCKET_US 1000000u /* 5 buckets: a 5 s window */

void mav_linkq_init(void);
/* A frame whose header is trustworthy (CRC good, or a message this firmware has no CRC for). */
void mav_linkq_frame(uint8_t sysid, uint8_t compid, uint8_t seq, uint32_t now_us);
/* A frame that failed its CRC (or framing). */
void mav_linkq_error(uint32_t now_us);
/* Lost and damaged frames per 10,000 over the window (SYS_STATUS drop_rate_comm); *lost gets
 * the lost frames in the window (both from one pass over it). */
uint16_t mav_linkq_drop_permyriad(uint32_t now_us, uint16_t *lost);

#endif
