/* hal_rom.h - constant tables in program memory.
 *
 * On the AVR, flash and SRAM are separate address spaces: a const table costs SRAM unless it is
 * placed in PROGMEM and read with the pgm_* functions. On the host the same code reads plain
 * memory. This is the only target switch flight code sees, and it lives in hal/.
 */
#ifndef HAL_ROM_H
#define HAL_ROM_H

#include <stdint.h>
#include <string.h>

#ifdef __AVR__
#include <avr/pgmspace.h>
#define HAL_ROM PROGMEM
#define hal_rom_read(dst, src, n) memcpy_P((dst), (src), (n))
#define hal_rom_byte(p) pgm_read_byte(p)
#define hal_rom_u32(p) pgm_read_dword(p)
#else
#define HAL_ROM
#define hal_rom_read(dst, src, n) memcpy((dst), (src), (n))
#define hal_rom_byte(p) (*(const uint8_t *)(p))
#define hal_rom_u32(p) (*(const uint32_t *)(p))
#endif

#endif
