/* sha256.h - SHA-256 (FIPS 180-4), small, with a compression that can be spread over ticks.
 *
 * MAVLink 2 signing needs two compression blocks per frame. On the ATmega2560 one block costs
 * more than the loop can spare in a tick, so the block is a resumable object: begin it, then run
 * a few rounds per tick until it reports done. sha256_init/update/final are the ordinary
 * whole-message interface on top (used by the tests and for short host-side work).
 */
#ifndef SHA256_H
#define SHA256_H

#include <stdbool.h>
#include <stdint.h>

enum { SHA256_BLOCK_LEN = 64, SHA256_DIGEST_LEN = 32, SHA256_ROUNDS = 64 };

typedef struct {
    uint32_t h[8];  /* chaining value */
    uint32_t v[8];  /* working variables a..h of the block in progress */
    uint32_t w[16]; /* message schedule, computed in place as the rounds go */
    uint8_t round;  /* rounds of the current block already done (64: none in progress) */
} sha256_block_t;

typedef struct {
    sha256_block_t b;
    uint8_t buf[SHA256_BLOCK_LEN];
    uint8_t fill;
    uint32_t bytes; /* message length so far (messages here are far below 4 GB) */
} sha256_t;

/* Chaining value := the SHA-256 initial hash value; no block in progress. */
void sha256_reset(sha256_block_t *b);
/* Starts compressing one 64-byte block into b->h. */
void sha256_block_begin(sha256_block_t *b, const uint8_t block[SHA256_BLOCK_LEN]);
/* Runs up to n more rounds of the block in progress; true once it is folded into b->h. */
bool sha256_block_rounds(sha256_block_t *b, uint8_t n);
/* Big-endian digest bytes from the chaining value (the first n of 32). */
void sha256_digest(const sha256_block_t *b, uint8_t *out, uint8_t n);

void sha256_init(sha256_t *s);
void sha256_update(sha256_t *s, const uint8_t *data, uint16_t len);
void sha256_final(sha256_t *s, uint8_t out[SHA256_DIGEST_LEN]);

/* Appends the FIPS padding of a message of total_len bytes, whose last len_in_block bytes are at
 * the start of buf (buf holds 128 bytes); returns the number of blocks (1 or 2) to compress. */
uint8_t sha256_pad(uint8_t *buf, uint8_t len_in_block, uint32_t total_len);

#endif
