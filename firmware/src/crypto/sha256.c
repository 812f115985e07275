/* sha256.c - SHA-256 (FIPS 180-4) with a resumable compression function.
 *
 * C for both builds, but for the rounds, which the AVR runs in assembly (sha256_avr.S; the C
 * form below is the native build's and the reference a test compares with). The round constants live in flash on the AVR (256 B of SRAM saved);
 * the schedule is the 16-word rolling form, so one block needs 64 B of schedule, not 256.
 * Rotations are built from byte rotates and one-bit rotates, the two the AVR does cheaply (it
 * has no barrel shifter).
 */
#include "crypto/sha256.h"

#include <stddef.h>
#include <string.h>

#include "hal/hal_rom.h"

/* The AVR's assembly rounds (crypto/sha256_avr.S) read the round constants by name and
 * sha256_block_t at fixed offsets. */
#ifdef __AVR__
typedef char sha256_avr_layout_check[(offsetof(sha256_block_t, v) == 32 &&
                                      offsetof(sha256_block_t, w) == 64 &&
                                      offsetof(sha256_block_t, round) == 128)
                                         ? 1
                                         : -1];
extern const uint32_t sha256_k[SHA256_ROUNDS] HAL_ROM;
const uint32_t sha256_k[SHA256_ROUNDS] HAL_ROM = {
#else
static const uint32_t sha256_k[SHA256_ROUNDS] HAL_ROM = {
#endif
    0x428a2f98u, 0x71374491u, 0xb5c0fbcfu, 0xe9b5dba5u, 0x3956c25bu, 0x59f111f1u, 0x923f82a4u,
    0xab1c5ed5u, 0xd807aa98u, 0x12835b01u, 0x243185beu, 0x550c7dc3u, 0x72be5d74u, 0x80deb1feu,
    0x9bdc06a7u, 0xc19bf174u, 0xe49b69c1u, 0xefbe4786u, 0x0fc19dc6u, 0x240ca1ccu, 0x2de92c6fu,
    0x4a7484aau, 0x5cb0a9dcu, 0x76f988dau, 0x983e5152u, 0xa831c66du, 0xb00327c8u, 0xbf597fc7u,
    0xc6e00bf3u, 0xd5a79147u, 0x06ca6351u, 0x14292967u, 0x27b70a85u, 0x2e1b2138u, 0x4d2c6dfcu,
    0x53380d13u, 0x650a7354u, 0x766a0abbu, 0x81c2c92eu, 0x92722c85u, 0xa2bfe8a1u, 0xa81a664bu,
    0xc24b8b70u, 0xc76c51a3u, 0xd192e819u, 0xd6990624u, 0xf40e3585u, 0x106aa070u, 0x19a4c116u,
    0x1e376c08u, 0x2748774cu, 0x34b0bcb5u, 0x391c0cb3u, 0x4ed8aa4au, 0x5b9cca4fu, 0x682e6ff3u,
    0x748f82eeu, 0x78a5636fu, 0x84c87814u, 0x8cc70208u, 0x90befffau, 0xa4506cebu, 0xbef9a3f7u,
    0xc67178f2u,
};

static const uint32_t sha256_iv[8] HAL_ROM = {
    0x6a09e667u, 0xbb67ae85u, 0x3c6ef372u, 0xa54ff53au,
    0x510e527fu, 0x9b05688cu, 0x1f83d9abu, 0x5be0cd19u,
};

/* Rotates the AVR does well: by whole bytes (register moves) and by one bit (a shift chain
 * and a carry). avr-gcc recognises both patterns; a rotate by 2..7 bits written as two shifts
 * becomes two shift loops (up to 29 iterations), ~10x slower. */
static inline uint32_t sha256_ror8(uint32_t x)
{
    return (x >> 8) | (x << 24);
}

static inline uint32_t sha256_ror16(uint32_t x)
{
    return (x >> 16) | (x << 16);
}

static inline uint32_t sha256_rol8(uint32_t x)
{
    return (x << 8) | (x >> 24);
}

static inline uint32_t sha256_ror1(uint32_t x)
{
    return (x >> 1) | (x << 31);
}

static inline uint32_t sha256_rol1(uint32_t x)
{
    return (x << 1) | (x >> 31);
}

static inline uint32_t sha256_big0(uint32_t x) /* ror 2 ^ ror 13 ^ ror 22 */
{
    uint32_t r2 = sha256_ror1(sha256_ror1(x));
    uint32_t r13 = sha256_rol1(sha256_rol1(sha256_rol1(sha256_ror16(x)))); /* ror 16, rol 3 */
    uint32_t r22 = sha256_rol1(sha256_rol1(sha256_rol8(x)));                /* ror 24, rol 2 */
    return r2 ^ r13 ^ r22;
}

static inline uint32_t sha256_big1(uint32_t x) /* ror 6 ^ ror 11 ^ ror 25 */
{
    uint32_t r8 = sha256_ror8(x);
    uint32_t r6 = sha256_rol1(sha256_rol1(r8));                /* ror 8, rol 2 */
    uint32_t r11 = sha256_ror1(sha256_ror1(sha256_ror1(r8)));  /* ror 8, ror 3 */
    uint32_t r25 = sha256_ror1(sha256_rol8(x));                /* ror 24, ror 1 */
    return r6 ^ r11 ^ r25;
}

static inline uint32_t sha256_small0(uint32_t x) /* ror 7 ^ ror 18 ^ shr 3 */
{
    uint32_t r7 = sha256_rol1(sha256_ror8(x));
    uint32_t r18 = sha256_ror1(sha256_ror1(sha256_ror16(x)));
    return r7 ^ r18 ^ (((x >> 1) >> 1) >> 1);
}

static inline uint32_t sha256_small1(uint32_t x) /* ror 17 ^ ror 19 ^ shr 10 */
{
    uint32_t r17 = sha256_ror1(sha256_ror16(x));
    uint32_t r19 = sha256_ror1(sha256_ror1(r17));
    return r17 ^ r19 ^ (((x >> 8) >> 1) >> 1);
}

/* On a little-endian target (the AVR and the host) byte i of a big-endian stream of words is
 * byte i ^ 3 of the words in memory: byte loops instead of 32-bit shifts by a variable count. */
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define SHA256_LE 1
#else
#define SHA256_LE 0
static uint32_t sha256_be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
}
#endif

void sha256_reset(sha256_block_t *b)
{
    hal_rom_read(b->h, sha256_iv, sizeof(b->h));
    b->round = SHA256_ROUNDS;
}

void sha256_block_begin(sha256_block_t *b, const uint8_t block[SHA256_BLOCK_LEN])
{
#if SHA256_LE
    uint8_t *w = (uint8_t *)b->w;
    for (uint8_t i = 0; i < SHA256_BLOCK_LEN; i++) {
        w[i ^ 3u] = block[i];
    }
#else
    for (uint8_t i = 0; i < 16; i++) {
        b->w[i] = sha256_be32(&block[4u * i]);
    }
#endif
    memcpy(b->v, b->h, sizeof(b->v));
    b->round = 0;
}

/* The reference form, and the native build's; the AVR runs the same rounds in assembly
 * (crypto/sha256_avr.S: less than half the flash of this compiled form, and faster). */
#ifndef __AVR__
bool sha256_block_rounds(sha256_block_t *b, uint8_t n)
{
    uint32_t *v = b->v;
    uint32_t *w = b->w;
    while (n-- > 0u && b->round < SHA256_ROUNDS) {
        uint8_t t = b->round;
        uint8_t j = t & 15u;
        if (t >= 16u) {
            w[j] += sha256_small1(w[(j + 14u) & 15u]) + w[(j + 9u) & 15u] +
                    sha256_small0(w[(j + 1u) & 15u]);
        }
        uint32_t k = hal_rom_u32(&sha256_k[t]);
        uint32_t e = v[4];
        uint32_t t1 = v[7] + sha256_big1(e) + ((e & v[5]) ^ (~e & v[6])) + k + w[j];
        uint32_t a = v[0];
        uint32_t t2 = sha256_big0(a) + ((a & v[1]) ^ (a & v[2]) ^ (v[1] & v[2]));
        v[7] = v[6];
        v[6] = v[5];
        v[5] = e;
        v[4] = v[3] + t1;
        v[3] = v[2];
        v[2] = v[1];
        v[1] = a;
        v[0] = t1 + t2;
        b->round = (uint8_t)(t + 1u);
    }
    if (b->round < SHA256_ROUNDS) {
        return false;
    }
    if (b->round == SHA256_ROUNDS) {
        for (uint8_t i = 0; i < 8; i++) {
            b->h[i] += v[i];
        }
        b->round = SHA256_ROUNDS + 1u; /* folded: a second call must not add again */
    }
    return true;
}
#endif

void sha256_digest(const sha256_block_t *b, uint8_t *out, uint8_t n)
{
#if SHA256_LE
    const uint8_t *h = (const uint8_t *)b->h;
    for (uint8_t i = 0; i < n && i < SHA256_DIGEST_LEN; i++) {
        out[i] = h[i ^ 3u];
    }
#else
    for (uint8_t i = 0; i < n && i < SHA256_DIGEST_LEN; i++) {
        out[i] = (uint8_t)(b->h[i >> 2] >> (24u - 8u * (i & 3u)));
    }
#endif
}

static void sha256_compress(sha256_block_t *b, const uint8_t *block)
{
    sha256_block_begin(b, block);
    (void)sha256_block_rounds(b, SHA256_ROUNDS);
}

void sha256_init(sha256_t *s)
{
    sha256_reset(&s->b);
    s->fill = 0;
    s->bytes = 0;
}

void sha256_update(sha256_t *s, const uint8_t *data, uint16_t len)
{
    s->bytes += len;
    while (len > 0u) {
        uint8_t take = (uint8_t)(SHA256_BLOCK_LEN - s->fill);
        if (take > len) {
            take = (uint8_t)len;
        }
        memcpy(&s->buf[s->fill], data, take);
        s->fill = (uint8_t)(s->fill + take);
        data += take;
        len = (uint16_t)(len - take);
        if (s->fill == SHA256_BLOCK_LEN) {
            sha256_compress(&s->b, s->buf);
            s->fill = 0;
        }
    }
}

uint8_t sha256_pad(uint8_t *buf, uint8_t len_in_block, uint32_t total_len)
{
    uint8_t blocks = (len_in_block + 9u > SHA256_BLOCK_LEN) ? 2u : 1u;
    uint8_t end = (uint8_t)(blocks * SHA256_BLOCK_LEN);
    buf[len_in_block] = 0x80u;
    memset(&buf[len_in_block + 1u], 0, (size_t)(end - len_in_block - 1u));
    uint32_t bits_hi = total_len >> 29;
    uint32_t bits_lo = total_len << 3;
    for (uint8_t i = 0; i < 4; i++) {
        buf[end - 8u + i] = (uint8_t)(bits_hi >> (24u - 8u * i));
        buf[end - 4u + i] = (uint8_t)(bits_lo >> (24u - 8u * i));
    }
    return blocks;
}

void sha256_final(sha256_t *s, uint8_t out[SHA256_DIGEST_LEN])
{
    uint8_t tail[2u * SHA256_BLOCK_LEN];
    memcpy(tail, s->buf, s->fill);
    uint8_t blocks = sha256_pad(tail, s->fill, s->bytes);
    for (uint8_t i = 0; i < blocks; i++) {
        sha256_compress(&s->b, &tail[SHA256_BLOCK_LEN * i]);
    }
    sha256_digest(&s->b, out, SHA256_DIGEST_LEN);
}
