/* vbus.c - virtual I2C register-file bus. */
#include "sim/vbus.h"

#include <string.h>

static vbus_device_t vbus_devs[VBUS_MAX_DEVICES];
static uint8_t vbus_ndevs;

void vbus_reset(void)
{
    memset(vbus_devs, 0, sizeof(vbus_devs));
    vbus_ndevs = 0;
}

static vbus_device_t *vbus_find(uint8_t addr)
{
    for (uint8_t i = 0; i < vbus_ndevs; i++) {
        if (vbus_devs[i].addr == addr) {
            return &vbus_devs[i];
        }
    }
    return NULL;
}

vbus_device_t *vbus_device(uint8_t addr)
{
    vbus_device_t *d = vbus_find(addr);
    if (d || vbus_ndevs >= VBUS_MAX_DEVICES) {
        return d;
    }
    d = &vbus_devs[vbus_ndevs++];
    memset(d, 0, sizeof(*d));
    d->addr = addr;
    return d;
}

/* The device that answers an address right now, or NULL (absent, or gated off). */
static vbus_device_t *vbus_answering(uint8_t addr)
{
    vbus_device_t *d = vbus_find(addr);
    if (!d || !d->present) {
        return NULL;
    }
    if (d->gate_mask) {
        const vbus_device_t *g = vbus_find(d->gate_addr);
        if (!g || !g->present || !(g->regs[d->gate_reg] & d->gate_mask)) {
            return NULL;
        }
    }
    return d;
}

/* Applies an injected fault to a transaction of len bytes; returns VBUS_OK when none fires. */
static vbus_status_t vbus_fault(vbus_device_t *d, uint8_t len, uint8_t *ok_bytes)
{
    *ok_bytes = len;
    if (d->fault == VBUS_FAULT_NONE || d->fault_count == 0) {
        return VBUS_OK;
    }
    if (d->fault == VBUS_FAULT_NACK_DATA && d->fault_after >= len) {
        return VBUS_OK; /* the fault point lies beyond this transfer */
    }
    vbus_status_t st = (d->fault == VBUS_FAULT_TIMEOUT) ? VBUS_TIMEOUT : VBUS_NACK_DATA;
    *ok_bytes = (st == VBUS_NACK_DATA) ? d->fault_after : 0;
    if (--d->fault_count == 0) {
        d->fault = VBUS_FAULT_NONE;
    }
    return st;
}

vbus_status_t vbus_write(uint8_t addr, const uint8_t *data, uint8_t len)
{
    vbus_device_t *d = vbus_answering(addr);
    if (!d) {
        return VBUS_NACK_ADDR;
    }
    uint8_t ok;
    vbus_status_t st = vbus_fault(d, len, &ok);
    for (uint8_t i = 0; i < ok; i++) {
        vbus_byte_write(addr, data[i], i == 0);
    }
    return st;
}

vbus_status_t vbus_read(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len)
{
    vbus_device_t *d = vbus_answering(addr);
    if (!d) {
        return VBUS_NACK_ADDR;
    }
    uint8_t ok;
    vbus_status_t st = vbus_fault(d, len, &ok);
    d->ptr = reg;
    for (uint8_t i = 0; i < ok; i++) {
        buf[i] = vbus_byte_read(addr);
    }
    return st;
}

bool vbus_start(uint8_t addr)
{
    return vbus_answering(addr) != NULL;
}

bool vbus_byte_write(uint8_t addr, uint8_t byte, bool first)
{
    vbus_device_t *d = vbus_answering(addr);
    if (!d) {
        return false;
    }
    if (first) {
        d->ptr = byte; /* the first byte of a write is the register address */
    } else {
        d->regs[d->ptr++] = byte;
        d->writes++;
    }
    return true;
}

uint8_t vbus_byte_read(uint8_t addr)
{
    vbus_device_t *d = vbus_answering(addr);
    if (!d) {
        return 0xFF; /* an idle bus reads as pulled-up ones */
    }
    uint8_t reg = d->ptr++;
    uint8_t v = d->regs[reg];
    if (d->clear_mask && reg == d->clear_trigger) {
        d->regs[d->clear_reg] &= (uint8_t)~d->clear_mask;
    }
    if (d->noise_reg && reg == d->noise_reg) {
        d->regs[reg] ^= 1u;
    }
    d->reads++;
    return v;
}
