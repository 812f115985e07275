/* mcu_section.c - tags the ELF for simavr (.mmcu section, not part of the flashed image: the
 * HEX is made from .text and .data only). Built only where simavr's header is installed; the
 * build puts its directory on the include path (-idirafter, so no other host header leaks in). */
#if defined(__has_include)
#if __has_include(<avr_mcu_section.h>)
#include <avr_mcu_section.h>

AVR_MCU(F_CPU, "atmega2560");
/* VCC, AVCC, AREF in millivolts: the ADC model divides by these. */
AVR_MCU_VOLTAGES(5000, 5000, 5000);
#define HAL_AVR_MCU_TAGGED 1
#endif
#endif

#ifndef HAL_AVR_MCU_TAGGED
/* ISO C forbids an empty translation unit. */
typedef int hal_avr_mcu_section_unused;
#endif
