/* sha256_avr.S - sha256_block_rounds for the AVR (the C form in sha256.c is the reference and
 * the native build's; tests/test_avr_sha256.py checks this one against hashlib in simavr).
 *
 * Same contract as the C form: runs up to n more of the 64 rounds on b->v / b->w and folds the
 * block into b->h once all are done; after every round b->v holds what the C form's does. The
 * 32-bit temporaries stay in registers and one looped round serves all 64: less than half the
 * flash of the compiled C. Rotations are byte renamings (the macros take the bytes of a value in
 * any order) plus one-bit shift chains; the working variables move on to their next slots as
 * Ch and Maj read them. avr-gcc's convention: b in r24:r25, n in r22, the result in r24; the
 * call-saved registers go through libgcc's -mcall-prologues sequences. The offsets of
 * sha256_block_t (h 0, v 32, w 64, round 128) are checked in sha256.c.
 */

#define A0 r2
#define A1 r3
#define A2 r4
#define A3 r5
#define P0 r6
#define P1 r7
#define P2 r8
#define P3 r9
#define Q0 r10
#define Q1 r11
#define Q2 r12
#define Q3 r13
#define S0 r18
#define S1 r19
#define S2 r20
#define S3 r21
#define R0 r22
#define R1 r23
#define R2 r24
#define R3 r25
#define NLEFT r16
#define T r17
#define CNT r26

#define OFF_V 32
#define OFF_W 64
#define OFF_ROUND 128

/* x rotl 1, bytes b0 (least significant) .. b3 */
.macro ROL1 b0, b1, b2, b3
    lsl \b0
    rol \b1
    rol \b2
    rol \b3
    adc \b0, r1
.endm

/* x rotr 1 */
.macro ROR1 b0, b1, b2, b3
    bst \b0, 0
    lsr \b3
    ror \b2
    ror \b1
    ror \b0
    bld \b3, 7
.endm

/* x >> 1 */
.macro SHR1 b0, b1, b2, b3
    lsr \b3
    ror \b2
    ror \b1
    ror \b0
.endm

/* the same one-bit step k times, as a loop (flash over cycles) */
.macro REP k, op, b0, b1, b2, b3
    ldi CNT, \k
1:
    \op \b0, \b1, \b2, \b3
    dec CNT
    brne 1b
.endm

/* Byte i of Ch(e, f, g) = g ^ (e & (f ^ g)) added (op: add for byte 0, adc after) into acc; e's
 * byte is in q. The bytes of f and g move on to g and h, e's to f, as they are read. */
.macro CH_BYTE i, q, op, acc
    ldd r0, Y+OFF_V+20+\i
    ldd r14, Y+OFF_V+24+\i
    std Y+OFF_V+28+\i, r14
    std Y+OFF_V+24+\i, r0
    std Y+OFF_V+20+\i, \q
    eor r0, r14
    and r0, \q
    eor r0, r14
    \op \acc, r0
.endm

/* Byte i of Maj(a, b, c) = (a & (b | c)) | (b & c) added into acc as CH_BYTE does; a's byte is
 * in q, and a, b, c move on to b, c, d. */
.macro MAJ_BYTE i, q, op, acc
    ldd r0, Y+OFF_V+4+\i
    ldd r14, Y+OFF_V+8+\i
    std Y+OFF_V+12+\i, r14
    std Y+OFF_V+8+\i, r0
    std Y+OFF_V+4+\i, \q
    mov r15, r0
    or r15, r14
    and r15, \q
    and r0, r14
    or r0, r15
    \op \acc, r0
.endm

    .section .text.sha256_block_rounds, "ax", @progbits

    .global sha256_block_rounds
    .type sha256_block_rounds, @function
sha256_block_rounds:
    /* r2..r17, r28, r29 saved by libgcc's shared sequence (-mcall-prologues' own), no frame */
    ldi r26, 0
    ldi r27, 0
    ldi r30, lo8(gs(.Lbody))
    ldi r31, hi8(gs(.Lbody))
    jmp __prologue_saves__
.Lbody:
    movw r28, r24
    mov NLEFT, r22
    movw r30, r28
    subi r30, lo8(-OFF_ROUND)
    sbci r31, hi8(-OFF_ROUND)
    ld T, Z

.Lloop:
    cpi T, 64
    brsh .Lrounds_done
    subi NLEFT, 1
    brcc .Lround
.Lrounds_done:
    rjmp .Lend
.Lround:

    /* A := w[j], computed in place from round 16 on:
     * w[j] += s1(w[j+14]) + w[j+9] + s0(w[j+1]) */
    cpi T, 16
    brsh .Lschedule
    ldi r26, 0
    rcall sha256_avr_ld_w
    movw A0, R0
    movw A2, R2
    rjmp .Lhave_w
.Lschedule:
    ldi r26, 9
    rcall sha256_avr_ld_w
    movw A0, R0
    movw A2, R2
    /* s1(x) = ror17 ^ ror19 ^ shr10; R seen as ror16(x) is (R2, R3, R0, R1) */
    ldi r26, 14
    rcall sha256_avr_ld_w
    movw S0, R0
    movw S2, R2
    ROR1 R2, R3, R0, R1
    movw P0, R0
    movw P2, R2
    REP 2, ROR1, R2, R3, R0, R1
    eor P0, R0
    eor P1, R1
    eor P2, R2
    eor P3, R3
    /* x >> 8 is (S1, S2, S3, 0); two more bits */
    lsr S3
    ror S2
    ror S1
    lsr S3
    ror S2
    ror S1
    eor P2, S1
    eor P3, S2
    eor P0, S3
    add A0, P2
    adc A1, P3
    adc A2, P0
    adc A3, P1
    /* s0(x) = ror7 ^ ror18 ^ shr3 */
    ldi r26, 1
    rcall sha256_avr_ld_w
    movw S0, R0
    movw S2, R2
    movw Q0, R0
    movw Q2, R2
    ROL1 R1, R2, R3, R0
    REP 2, ROR1, S2, S3, S0, S1
    REP 3, SHR1, Q0, Q1, Q2, Q3
    eor Q0, R1
    eor Q0, S2
    eor Q1, R2
    eor Q1, S3
    eor Q2, R3
    eor Q2, S0
    eor Q3, R0
    eor Q3, S1
    add A0, Q0
    adc A1, Q1
    adc A2, Q2
    adc A3, Q3
    ldi r26, 0
    rcall sha256_avr_ld_w
    add A0, R0
    adc A1, R1
    adc A2, R2
    adc A3, R3
    st -X, A3
    st -X, A2
    st -X, A1
    st -X, A0
.Lhave_w:

    /* A := t1 = h + S1(e) + Ch(e, f, g) + k[t] + w[j] */
    ldi r30, lo8(sha256_k)
    ldi r31, hi8(sha256_k)
    mov r0, T
    lsl r0
    lsl r0
    add r30, r0
    adc r31, r1
    lpm r0, Z+
    add A0, r0
    lpm r0, Z+
    adc A1, r0
    lpm r0, Z+
    adc A2, r0
    lpm r0, Z+
    adc A3, r0
    ldd r0, Y+OFF_V+28
    add A0, r0
    ldd r0, Y+OFF_V+29
    adc A1, r0
    ldd r0, Y+OFF_V+30
    adc A2, r0
    ldd r0, Y+OFF_V+31
    adc A3, r0
    /* S1(e) = ror6 ^ ror11 ^ ror25; seen as ror8(e), R and S are (x1, x2, x3, x0) */
    ldd R0, Y+OFF_V+16
    ldd R1, Y+OFF_V+17
    ldd R2, Y+OFF_V+18
    ldd R3, Y+OFF_V+19
    movw Q0, R0
    movw Q2, R2
    movw S0, R0
    movw S2, R2
    REP 2, ROL1, R1, R2, R3, R0
    REP 3, ROR1, S1, S2, S3, S0
    eor R0, S0
    eor R1, S1
    eor R2, S2
    eor R3, S3
    /* ror25: ror24(e) is (e3, e0, e1, e2), one bit more */
    movw S0, Q0
    movw S2, Q2
    ROR1 S3, S0, S1, S2
    eor R1, S3
    eor R2, S0
    eor R3, S1
    eor R0, S2
    add A0, R1
    adc A1, R2
    adc A2, R3
    adc A3, R0
    /* Ch(e, f, g) = g ^ (e & (f ^ g)), byte by byte, moving e, f, g on to f, g, h as it reads
     * them (h was added above); ldd/std/eor/and leave the carry alone */
    CH_BYTE 0, Q0, add, A0
    CH_BYTE 1, Q1, adc, A1
    CH_BYTE 2, Q2, adc, A2
    CH_BYTE 3, Q3, adc, A3

    /* e := d + t1 (e is in f already) */
    ldd r0, Y+OFF_V+12
    add r0, A0
    std Y+OFF_V+16, r0
    ldd r0, Y+OFF_V+13
    adc r0, A1
    std Y+OFF_V+17, r0
    ldd r0, Y+OFF_V+14
    adc r0, A2
    std Y+OFF_V+18, r0
    ldd r0, Y+OFF_V+15
    adc r0, A3
    std Y+OFF_V+19, r0

    /* R := t2 = S0(a) + Maj(a, b, c); S0(a) = ror2 ^ ror13 ^ ror22 */
    ldd R0, Y+OFF_V+0
    ldd R1, Y+OFF_V+1
    ldd R2, Y+OFF_V+2
    ldd R3, Y+OFF_V+3
    movw Q0, R0
    movw Q2, R2
    movw S0, R0
    movw S2, R2
    REP 2, ROR1, R0, R1, R2, R3
    /* ror13 = ror16, rol3: ror16(a) is (S2, S3, S0, S1) */
    REP 3, ROL1, S2, S3, S0, S1
    eor R0, S2
    eor R1, S3
    eor R2, S0
    eor R3, S1
    /* ror22 = ror24, rol2: ror24(a) is (S3, S0, S1, S2) */
    movw S0, Q0
    movw S2, Q2
    REP 2, ROL1, S3, S0, S1, S2
    eor R0, S3
    eor R1, S0
    eor R2, S1
    eor R3, S2
    /* Maj(a, b, c) = (a & (b | c)) | (b & c), byte by byte, moving a, b, c on to b, c, d as it
     * reads them (d is in e already); ldd/std/or/and leave the carry alone */
    MAJ_BYTE 0, Q0, add, R0
    MAJ_BYTE 1, Q1, adc, R1
    MAJ_BYTE 2, Q2, adc, R2
    MAJ_BYTE 3, Q3, adc, R3

    /* a := t1 + t2 */
    add A0, R0
    adc A1, R1
    adc A2, R2
    adc A3, R3
    std Y+OFF_V+0, A0
    std Y+OFF_V+1, A1
    std Y+OFF_V+2, A2
    std Y+OFF_V+3, A3
    inc T
    rjmp .Lloop

.Lend:
    ldi r24, 0
    cpi T, 64
    brlo .Lstore
    ldi r24, 1
    brne .Lstore
    /* all 64 rounds done: h[i] += v[i], once (round 65: folded) */
    movw r30, r28
    ldi r27, 8
2:
    ldi CNT, 4
    clc
1:
    ld r0, Z
    ldd r18, Z+OFF_V
    adc r0, r18
    st Z+, r0
    dec CNT
    brne 1b
    dec r27
    brne 2b
    inc T
.Lstore:
    movw r30, r28
    subi r30, lo8(-OFF_ROUND)
    sbci r31, hi8(-OFF_ROUND)
    st Z, T
    /* the restore finds the saved registers above Y = SP */
    in r28, 0x3d
    in r29, 0x3e
    ldi r30, 18
    jmp __epilogue_restores__

/* R := w[(t + r26) & 15]; X := the address after it. */
sha256_avr_ld_w:
    add r26, T
    andi r26, 15
    lsl r26
    lsl r26
    subi r26, -OFF_W
    add r26, r28
    mov r27, r29
    adc r27, r1
    ld R0, X+
    ld R1, X+
    ld R2, X+
    ld R3, X+
    ret
    .size sha256_block_rounds, . - sha256_block_rounds
