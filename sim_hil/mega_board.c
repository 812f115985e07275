/* mega_board.c - an emulated Arduino Mega 2560 for the flash path: stock bootloader, USB serial.
 *
 * What a real board does and this one does too:
 *   - the fuses select the boot reset vector (BOOTRST, 8 KB boot section at 0x3E000), so every
 *     reset runs the stk500v2 bootloader first; it times out after about a second and jumps to
 *     the application at 0, or programs the flash through SPM when avrdude talks to it;
 *   - UART0 is the USB serial port, here a pseudo-terminal; opening the port resets the chip, as
 *     the Mega's DTR line does through its auto-reset capacitor (opens are seen with inotify);
 *   - flash and EEPROM keep their contents across resets and power cycles (files in the state
 *     folder), so an old image still boots after a refused upload and EEPROM survives a re-flash;
 *   - erased flash (0xFFFF words) runs through to the boot section instead of stopping.
 * Time runs at wall-clock pace (avrdude and the bootloader both keep time), optionally scaled.
 *
 *   megafc_board --bootloader HEX --state DIR --pty LINK [--speed X] [--seconds S]
 *
 * It prints `ready <pty path>` once the port exists and `reset <why>` on every reset, and saves
 * flash and EEPROM when it ends (SIGTERM, SIGINT, or after --seconds).
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/inotify.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "avr_eeprom.h"
#include "avr_extint.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_irq.h"
#include "uart_pace.h"

#define F_CPU_HZ 16000000u
#define FLASH_SIZE (256u * 1024u)
#define EEPROM_SIZE 4096u
#define BOOT_START 0x3E000u
/* Arduino Mega 2560 fuses as shipped: low 0xFF, high 0xD8 (BOOTRST, 4096-word boot), ext 0xFD. */
#define FUSE_LOW 0xFFu
#define FUSE_HIGH 0xD8u
#define FUSE_EXT 0xFDu
#define CHUNK_CYCLES 1600u /* 100 us of emulated time between host I/O and pacing */

static avr_t *avr;
static volatile sig_atomic_t stop;
static int pty_master = -1;
static bool port_open; /* a program holds the serial port open */

/* host -> firmware bytes, fed one per byte time of the UART's current baud rate */
static uint8_t rx_q[4096];
static uart_pace_t rx;
static uint64_t tx_count;

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

static void uart_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    uint8_t b = (uint8_t)value;
    tx_count++;
    /* Nobody listening (port closed) drops the byte, as a USB serial chip does; so does a
     * reader that does not keep up (the pty's buffer is full). */
    if (port_open && write(pty_master, &b, 1) < 0 && errno != EAGAIN && errno != EIO)
        perror("pty write");
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* simavr 1.6 polls a low INTn pin every cycle while ISCn selects level triggering (the reset
 * value); PE4/PE5 are ESC outputs, low most of each frame, so a sleeping CPU could never skip
 * ahead (the harness measured 0.9x -> 41x). Neither the bootloader nor the application uses
 * external interrupts; every reset turns the polling back on, so it goes off after each. */
static void extint_poll_off(void)
{
    for (uint8_t i = 0; i < 8; i++)
        avr_extint_set_strict_lvl_trig(avr, i, 0);
}

static void board_reset(const char *why)
{
    avr_reset(avr);
    extint_poll_off();
    uart_pace_reset(&rx); /* the USB chip's buffer does not survive the reset either */
    printf("reset %s at %.3f s\n", why, now_s());
    fflush(stdout);
}

static int load_file(const char *path, uint8_t *dst, size_t len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    size_t n = fread(dst, 1, len, f);
    fclose(f);
    return n == len ? 0 : -1;
}

static int save_file(const char *dir, const char *name, const uint8_t *src, size_t len)
{
    char path[4096], tmp[4200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "wb");
    if (!f)
        return -1;
    size_t n = fwrite(src, 1, len, f);
    if (fclose(f) != 0 || n != len)
        return -1;
    return rename(tmp, path); /* a board killed mid-save keeps the previous state */
}

/* Intel HEX into flash, every record's checksum checked; start-address records (03, 05) carry
 * nothing for flash and are skipped (simavr's own reader complains about them). */
static int hex_byte(const char *s, unsigned *out)
{
    unsigned v = 0;
    for (int i = 0; i < 2; i++) {
        char c = s[i];
        v <<= 4;
        if (c >= '0' && c <= '9')
            v |= (unsigned)(c - '0');
        else if (c >= 'A' && c <= 'F')
            v |= (unsigned)(c - 'A' + 10);
        else if (c >= 'a' && c <= 'f')
            v |= (unsigned)(c - 'a' + 10);
        else
            return -1;
    }
    *out = v;
    return 0;
}

static int load_bootloader(const char *hex)
{
    FILE *f = fopen(hex, "r");
    if (!f) {
        fprintf(stderr, "error: cannot open bootloader %s: %s\n", hex, strerror(errno));
        return -1;
    }
    char line[600];
    uint32_t base = 0, lo = UINT32_MAX, hi = 0;
    int lineno = 0, rc = -1;
    while (fgets(line, sizeof line, f)) {
        lineno++;
        if (line[0] != ':')
            continue;
        unsigned rec[260], n = 0, sum = 0;
        for (const char *p = line + 1; n < 260 && hex_byte(p, &rec[n]) == 0; p += 2)
            sum += rec[n++];
        if (n < 5 || n != rec[0] + 5u || (sum & 0xFFu) != 0) {
            fprintf(stderr, "error: %s:%d: bad record\n", hex, lineno);
            goto out;
        }
        uint32_t addr = base + ((rec[1] << 8) | rec[2]);
        switch (rec[3]) {
        case 0x00:
            if (addr < BOOT_START || addr + rec[0] > FLASH_SIZE) {
                fprintf(stderr, "error: %s:%d: data at 0x%05x is outside the boot section\n",
                        hex, lineno, addr);
                goto out;
            }
            for (unsigned i = 0; i < rec[0]; i++)
                avr->flash[addr + i] = (uint8_t)rec[4 + i];
            if (addr < lo)
                lo = addr;
            if (addr + rec[0] > hi)
                hi = addr + rec[0];
            break;
        case 0x01:
            rc = hi > lo ? 0 : -1;
            goto out;
        case 0x02:
            base = ((rec[4] << 8) | rec[5]) << 4;
            break;
        case 0x04:
            base = ((rec[4] << 8) | rec[5]) << 16;
            break;
        default:
            break;
        }
    }
    fprintf(stderr, "error: %s: no end-of-file record\n", hex);
out:
    fclose(f);
    if (rc == 0)
        fprintf(stderr, "bootloader: %u B at 0x%05x\n", hi - lo, lo);
    return rc;
}

/* Time is paced against the wall clock in the run loop; simavr's own sleeping would only slow
 * the emulation down below real time. */
static void sleep_noop(avr_t *a, avr_cycle_count_t howlong)
{
    (void)a;
    (void)howlong;
}

static int open_pty(const char *link)
{
    int m = posix_openpt(O_RDWR | O_NOCTTY);
    if (m < 0 || grantpt(m) < 0 || unlockpt(m) < 0 ||
        fcntl(m, F_SETFL, fcntl(m, F_GETFL) | O_NONBLOCK) < 0)
        return -1;
    struct termios t;
    if (tcgetattr(m, &t) == 0) {
        cfmakeraw(&t);
        tcsetattr(m, TCSANOW, &t);
    }
    const char *name = ptsname(m);
    if (!name)
        return -1;
    /* Until a slave has been opened once the master does not report the hang-up that marks a
     * closed port; one open and close puts it in that state. */
    int s = open(name, O_RDWR | O_NOCTTY);
    if (s >= 0)
        close(s);
    unlink(link);
    if (symlink(name, link) < 0) {
        perror("symlink");
        return -1;
    }
    return m;
}


static void usage(void)
{
    fprintf(stderr, "usage: megafc_board --bootloader HEX --state DIR --pty LINK "
                    "[--speed X] [--seconds S]\n");
    exit(2);
}

int main(int argc, char **argv)
{
    const char *boot = NULL, *state = NULL, *link = NULL;
    double speed = 1.0, seconds = 0.0;
    for (int i = 1; i < argc; i++) {
        if (i + 1 >= argc)
            usage();
        if (!strcmp(argv[i], "--bootloader"))
            boot = argv[++i];
        else if (!strcmp(argv[i], "--state"))
            state = argv[++i];
        else if (!strcmp(argv[i], "--pty"))
            link = argv[++i];
        else if (!strcmp(argv[i], "--speed"))
            speed = atof(argv[++i]);
        else if (!strcmp(argv[i], "--seconds"))
            seconds = atof(argv[++i]);
        else
            usage();
    }
    if (!boot || !state || !link || !(speed > 0.0 && speed <= 100.0) || seconds < 0.0)
        usage();

    avr = avr_make_mcu_by_name("atmega2560");
    if (!avr || avr_init(avr) != 0) {
        fprintf(stderr, "error: simavr has no atmega2560\n");
        return 1;
    }
    avr->log = LOG_ERROR;
    avr->frequency = F_CPU_HZ;
    avr->sleep = sleep_noop;
    avr->vcc = avr->avcc = avr->aref = 5000; /* USB-powered board: the ADC needs its references */
    avr->fuse[0] = FUSE_LOW;
    avr->fuse[1] = FUSE_HIGH;
    avr->fuse[2] = FUSE_EXT;
    avr->lockbits = 0xCF; /* as shipped: boot section protected from SPM and LPM from the application */

    char path[4096];
    memset(avr->flash, 0xFF, FLASH_SIZE);
    snprintf(path, sizeof path, "%s/flash.bin", state);
    bool had_flash = load_file(path, avr->flash, FLASH_SIZE) == 0;
    if (load_bootloader(boot) != 0)
        return 1;
    avr->codeend = FLASH_SIZE - 1u;

    uint8_t ee[EEPROM_SIZE];
    memset(ee, 0xFF, sizeof ee);
    snprintf(path, sizeof path, "%s/eeprom.bin", state);
    load_file(path, ee, sizeof ee);
    avr_eeprom_desc_t ed = {.ee = ee, .offset = 0, .size = sizeof ee};
    avr_ioctl(avr, AVR_IOCTL_EEPROM_SET, &ed);

    uart_pace_init(&rx, avr, rx_q, sizeof rx_q, 0, uart_out, NULL); /* byte time: the baud set */

    pty_master = open_pty(link);
    if (pty_master < 0) {
        fprintf(stderr, "error: cannot create the serial port %s\n", link);
        return 1;
    }
    signal(SIGTERM, on_signal);
    signal(SIGINT, on_signal);
    signal(SIGPIPE, SIG_IGN);

    avr->reset_pc = BOOT_START; /* BOOTRST programmed */
    board_reset(had_flash ? "power-on" : "power-on (flash erased)");
    printf("ready %s\n", ptsname(pty_master));
    fflush(stdout);

    /* The Mega resets on every open of its port (DTR through the auto-reset capacitor). A pty
     * has no DTR; inotify reports every open and close of its slave, queued, so an open that
     * follows a close within microseconds still resets the board, as the real pulse would. */
    int ino = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
    if (ino < 0 || inotify_add_watch(ino, ptsname(pty_master),
                                     IN_OPEN | IN_CLOSE_WRITE | IN_CLOSE_NOWRITE) < 0) {
        perror("inotify");
        return 1;
    }
    struct pollfd pfd[2] = {{.fd = pty_master, .events = POLLIN}, {.fd = ino, .events = POLLIN}};
    int openers = 0;
    double t0 = now_s();
    uint64_t c0 = avr->cycle;
    int crashes = 0;
    while (!stop) {
        uint64_t until = avr->cycle + CHUNK_CYCLES;
        while (avr->cycle < until) {
            if (avr->pc == BOOT_START)
                extint_poll_off(); /* also after a watchdog reset inside simavr */
            int st = avr_run(avr);
            if (st == cpu_Crashed || st == cpu_Done) {
                /* Erased words are not valid opcodes for simavr; a real chip runs over them into
                 * the boot section, which is what an erased board does after the timeout. */
                if (++crashes <= 3)
                    fprintf(stderr, "note: execution stopped at 0x%05x, continuing at the boot "
                                    "section\n", avr->pc);
                avr->state = cpu_Running;
                avr->pc = BOOT_START;
            }
        }
        /* Host side: DTR auto-reset when the port is opened, bytes in at the line rate. */
        char evbuf[4096] __attribute__((aligned(__alignof__(struct inotify_event))));
        ssize_t len;
        while ((len = read(ino, evbuf, sizeof evbuf)) > 0) {
            for (char *p = evbuf; p < evbuf + len;) {
                const struct inotify_event *ev = (const struct inotify_event *)p;
                if (ev->mask & IN_OPEN) {
                    if (openers++ == 0) {
                        board_reset("port opened (DTR)");
                        c0 = avr->cycle;
                        t0 = now_s();
                    }
                } else if (ev->mask & (IN_CLOSE_WRITE | IN_CLOSE_NOWRITE)) {
                    if (openers > 0 && --openers == 0) {
                        printf("closed at %.3f s\n", now_s());
                        fflush(stdout);
                    }
                }
                p += sizeof *ev + ev->len;
            }
        }
        port_open = openers > 0;
        if (port_open) {
            while (uart_pace_room(&rx) > 0) {
                uint8_t b;
                ssize_t n = read(pty_master, &b, 1);
                if (n != 1)
                    break;
                uart_pace_push(&rx, &b, 1);
            }
        }
        /* Wall-clock pacing: never run ahead of real time (times the speed factor); the wait
         * ends early when bytes arrive or the port is opened or closed. */
        double emu = (double)(avr->cycle - c0) / F_CPU_HZ;
        double ahead = emu / speed - (now_s() - t0);
        if (ahead > 0.001) {
            pfd[0].fd = port_open ? pty_master : -1; /* a closed port's hang-up is not news */
            poll(pfd, 2, (int)(ahead * 1000.0));
        }
        if (seconds > 0.0 && avr->cycle / (double)F_CPU_HZ > seconds)
            break;
    }

    int rc = 0;
    if (save_file(state, "flash.bin", avr->flash, FLASH_SIZE) != 0) {
        fprintf(stderr, "error: cannot save flash to %s\n", state);
        rc = 1;
    }
    avr_eeprom_desc_t out = {.ee = NULL, .offset = 0, .size = EEPROM_SIZE};
    avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &out); /* 1.6 returns -1 even on success */
    if (out.ee &&
        save_file(state, "eeprom.bin", out.ee, EEPROM_SIZE) != 0) {
        fprintf(stderr, "error: cannot save EEPROM to %s\n", state);
        rc = 1;
    }
    unlink(link);
    printf("stopped after %.2f s emulated, pc 0x%05x, %llu bytes sent\n",
           avr->cycle / (double)F_CPU_HZ, avr->pc, (unsigned long long)tx_count);
    return rc;
}
