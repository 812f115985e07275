/* megafc_hil.c - runs the real megafc AVR image in simavr 1.6 and serves the protocol of
 * sim_hil/README.md on stdin/stdout. Everything runs in this one thread: the firmware advances
 * only inside a run or tick request, so a driver steps it in lockstep with a plant. The parts
 * are described in hil.h. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim_elf.h"

#include "hil.h"

static void log_stderr(avr_t *a, const int level, const char *fmt, va_list ap)
{
    (void)a;
    if (level <= LOG_WARNING)
        vfprintf(stderr, fmt, ap);
}

/* The application section of a board's flash as the bootloader wrote it (megafc_board's
 * flash.bin): the code that runs is then what avrdude programmed, not the ELF's sections;
 * the ELF still gives the symbols and the MCU description. */
static int hil_load_flash_image(const char *path)
{
    enum { BOOT_START = 0x3E000 };
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "megafc_hil: cannot open %s\n", path);
        return -1;
    }
    size_t n = fread(hil_avr->flash, 1, BOOT_START, f);
    fclose(f);
    if (n != BOOT_START) {
        fprintf(stderr, "megafc_hil: %s holds %zu bytes, not a 256 KB flash image\n", path, n);
        return -1;
    }
    return 0;
}

static int usage(const char *argv0)
{
    fprintf(stderr,
            "usage: %s [--twi-fast] [--flash flash.bin] firmware.elf < commands   (protocol: sim_hil/README.md)\n"
            "       %s --bare image.elf SECONDS   real-time factor of a plain simavr loop and of\n"
            "                                     the harness loop (profiler off, on) on the image\n",
            argv0, argv0);
    return 2;
}

int main(int argc, char **argv)
{
    const char *elf = NULL;
    bool twi_fast = false;
    avr_global_logger_set(log_stderr);
    if (argc == 4 && !strcmp(argv[1], "--bare")) {
        double s = strtod(argv[3], NULL);
        double bare = hil_run_bare(argv[2], s, false);
        double loop = hil_run_bare(argv[2], s, true);
        hil_prof_on = true;
        double prof = hil_run_bare(argv[2], s, true);
        printf("bare=%.3f harness=%.3f harness_profile=%.3f\n", bare, loop, prof);
        return bare > 0 ? 0 : 1;
    }
    const char *flash_image = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--twi-fast"))
            twi_fast = true;
        else if (!strcmp(argv[i], "--flash") && i + 1 < argc)
            flash_image = argv[++i];
        else if (argv[i][0] != '-' && !elf)
            elf = argv[i];
        else
            return usage(argv[0]);
    }
    if (!elf)
        return usage(argv[0]);

    static elf_firmware_t fw; /* must start zeroed */
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0) {
        fprintf(stderr, "megafc_hil: cannot read %s\n", elf);
        return 1;
    }
    if (hil_elf_load(elf) != 0)
        fprintf(stderr, "megafc_hil: no symbols in %s\n", elf);
    if (!fw.mmcu[0])
        snprintf(fw.mmcu, sizeof fw.mmcu, "atmega2560");
    if (!fw.frequency)
        fw.frequency = HIL_F_CPU_HZ;
    if (!fw.vcc)
        fw.vcc = fw.avcc = fw.aref = 5000;
    hil_avr = avr_make_mcu_by_name(fw.mmcu);
    if (!hil_avr) {
        fprintf(stderr, "megafc_hil: unknown mcu %s\n", fw.mmcu);
        return 1;
    }
    avr_init(hil_avr);
    avr_load_firmware(hil_avr, &fw);
    hil_avr->log = LOG_WARNING;
    if (flash_image && hil_load_flash_image(flash_image) != 0)
        return 1;

    hil_run_init();
    hil_prof_init();
    hil_periph_init(twi_fast, getenv("MEGAFC_HIL_TRACE_TWI") != NULL);

    printf("ready %s %u\n", fw.mmcu, fw.frequency);
    fflush(stdout);
    return hil_serve();
}
