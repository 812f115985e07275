/* mpu.c - MPU6050 / MPU9250 and AK8963 driver. */
/* AVR: the Chaitin-Briggs register allocator gives this file smaller code (measured: 60 B). */
#if defined(__AVR__)
#pragma GCC optimize("ira-algorithm=CB")
#endif
#include "drivers/mpu.h"

#include <string.h>

#include "hal/hal.h"
#include "hal/hal_rom.h"

enum {
    REG_SMPLRT_DIV = 0x19,
    REG_CONFIG = 0x1A,
    REG_GYRO_CONFIG = 0x1B,
    REG_ACCEL_CONFIG = 0x1C,
    REG_ACCEL_CONFIG2 = 0x1D, /* MPU9250 only */
    REG_INT_PIN_CFG = 0x37,
    REG_ACCEL_XOUT_H = 0x3B,
    REG_USER_CTRL = 0x6A,
    REG_PWR_MGMT_1 = 0x6B,
    REG_WHO_AM_I = 0x75,

    GYRO_FS_500 = 0x08,
    ACCEL_FS_8G = 0x10,
    DLPF_42HZ = 0x03,
    BYPASS_EN = 0x02,
    PWR_RESET = 0x80,
    PWR_CLK_PLL_X = 0x01,

    AK_WIA = 0x00,
    AK_ST1 = 0x02,
    AK_CNTL1 = 0x0A,
    AK_CNTL2 = 0x0B,
    AK_ASAX = 0x10,
    AK_ST1_DRDY = 0x01,
    AK_ST2_HOFL = 0x08,
    AK_MODE_POWER_DOWN = 0x00,
    AK_MODE_FUSE_ROM = 0x0F,
    AK_MODE_CONT2_16BIT = 0x16, /* 100 Hz continuous, 16-bit output */
    AK_SOFT_RESET = 0x01
};

static bool mpu_write_reg(mpu_t *m, uint8_t addr, uint8_t reg, uint8_t val)
{
    uint8_t buf[2] = {reg, val};
    if (hal_i2c_write(addr, buf, 2) != HAL_I2C_OK) {
        m->errors++;
        return false;
    }
    return true;
}

static bool mpu_read_regs(mpu_t *m, uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len)
{
    if (hal_i2c_read(addr, reg, buf, len) != HAL_I2C_OK) {
        m->errors++;
        return false;
    }
    return true;
}

static int16_t mpu_be16(const uint8_t *p)
{
    return (int16_t)(((uint16_t)p[0] << 8) | p[1]);
}

static int16_t mpu_le16(const uint8_t *p)
{
    return (int16_t)(((uint16_t)p[1] << 8) | p[0]);
}

/* One AK8963 stage (MPU_SETUP_MAG_*): the next stage and its 1 ms wait, true when the
 * magnetometer is running, false on the first failure (the IMU stays usable without it). */
static bool mpu_mag_step(mpu_t *m, uint32_t *wait_us)
{
    uint8_t v;
    uint8_t stage = m->setup_stage;
    bool ok;
    if (stage == MPU_SETUP_MAG_RESET) {
        ok = mpu_read_regs(m, MPU_AK8963_ADDR, AK_WIA, &v, 1) && v == MPU_AK8963_WIA &&
             mpu_write_reg(m, MPU_AK8963_ADDR, AK_CNTL2, AK_SOFT_RESET);
    } else if (stage == MPU_SETUP_MAG_FUSE) {
        /* Sensitivity adjustment values are only readable in fuse-ROM mode. */
        ok = mpu_write_reg(m, MPU_AK8963_ADDR, AK_CNTL1, AK_MODE_FUSE_ROM);
    } else if (stage == MPU_SETUP_MAG_ASA) {
        uint8_t asa[3];
        ok = mpu_read_regs(m, MPU_AK8963_ADDR, AK_ASAX, asa, 3);
        for (int i = 0; ok && i < 3; i++) {
            /* (asa - 128) / 256 + 1, exactly: every step of either form is exact */
            m->mag_asa[i] = (float)(asa[i] + 128) * (1.0f / 256.0f);
        }
        ok = ok && mpu_write_reg(m, MPU_AK8963_ADDR, AK_CNTL1, AK_MODE_POWER_DOWN);
    } else if (stage == MPU_SETUP_MAG_MODE) {
        ok = mpu_write_reg(m, MPU_AK8963_ADDR, AK_CNTL1, AK_MODE_CONT2_16BIT);
    } else {
        m->setup_stage = MPU_SETUP_RESET;
        m->mag_present = mpu_read_regs(m, MPU_AK8963_ADDR, AK_CNTL1, &v, 1) &&
                         v == AK_MODE_CONT2_16BIT;
        return m->mag_present;
    }
    m->setup_stage = ok ? (uint8_t)(stage + 1u) : (uint8_t)MPU_SETUP_RESET;
    *wait_us = 1000u;
    return ok;
}

/* The configuration's register writes (register, value). */
enum { MPU_CONFIG_WRITES = 8, MPU_CONFIG_WRITES_6050 = 5 };
static const uint8_t mpu_config[MPU_CONFIG_WRITES][2] HAL_ROM = {
    {REG_PWR_MGMT_1, PWR_CLK_PLL_X}, {REG_SMPLRT_DIV, 0},           {REG_CONFIG, DLPF_42HZ},
    {REG_GYRO_CONFIG, GYRO_FS_500},  {REG_ACCEL_CONFIG, ACCEL_FS_8G},
    /* MPU9250 only */
    {REG_ACCEL_CONFIG2, DLPF_42HZ},  {REG_USER_CTRL, 0},            {REG_INT_PIN_CFG, BYPASS_EN}};

/* One stage of the configuration; MPU_IN_PROGRESS with *wait_us = how long to wait before the
 * next stage. Staged so the loop can re-initialise a faulted IMU without blocking for the 100 ms
 * the chip reset takes. */
mpu_status_t mpu_setup_step(mpu_t *m, uint32_t *wait_us)
{
    *wait_us = 0;
    if (m->setup_stage >= MPU_SETUP_MAG_RESET) {
        if (!mpu_mag_step(m, wait_us)) {
            m->mag_present = false;
            return MPU_ERR_MAG;
        }
        return (m->setup_stage == MPU_SETUP_RESET) ? MPU_OK : MPU_IN_PROGRESS;
    }
    if (m->setup_stage == MPU_SETUP_RESET) {
        uint8_t who;
        hal_i2c_status_t st = hal_i2c_read(MPU_ADDR, REG_WHO_AM_I, &who, 1);
        if (st == HAL_I2C_BUSY) { /* a background read still holds the bus: not the chip's fault */
            *wait_us = 1000u;
            return MPU_IN_PROGRESS;
        }
        if (st != HAL_I2C_OK) {
            m->errors++;
            return (st == HAL_I2C_NACK_ADDR) ? MPU_ERR_ABSENT : MPU_ERR_BUS;
        }
        m->whoami = who;
        if (who == MPU_WHOAMI_6050) {
            m->kind = MPU_KIND_6050;
        } else if (who == MPU_WHOAMI_9250 || who == MPU_WHOAMI_9255) {
            m->kind = MPU_KIND_9250;
        } else {
            return MPU_ERR_WHOAMI;
        }
        if (!mpu_write_reg(m, MPU_ADDR, REG_PWR_MGMT_1, PWR_RESET)) {
            return MPU_ERR_BUS;
        }
        m->setup_stage = MPU_SETUP_CONFIGURE;
        *wait_us = 100000u; /* datasheet: registers are back to defaults within 100 ms */
        return MPU_IN_PROGRESS;
    }
    m->setup_stage = MPU_SETUP_RESET; /* whatever follows, a new setup starts from the top */
    /* in order, up to the first failure; the MPU9250 takes the last three too */
    uint8_t n = (m->kind == MPU_KIND_9250) ? MPU_CONFIG_WRITES : MPU_CONFIG_WRITES_6050;
    for (uint8_t i = 0; i < n; i++) {
        if (!mpu_write_reg(m, MPU_ADDR, hal_rom_byte(&mpu_config[i][0]),
                           hal_rom_byte(&mpu_config[i][1]))) {
            return MPU_ERR_BUS;
        }
    }
    /* Read the ranges back: a scale we did not set would silently corrupt every reading. */
    uint8_t cfg[2];
    if (!mpu_read_regs(m, MPU_ADDR, REG_GYRO_CONFIG, cfg, 2) || (cfg[0] & 0x18) != GYRO_FS_500 ||
        (cfg[1] & 0x18) != ACCEL_FS_8G) {
        return MPU_ERR_BUS;
    }
    m->healthy = true;
    m->consecutive_errors = 0;
    if (m->kind == MPU_KIND_9250) {
        m->mag_present = false;
        m->setup_stage = MPU_SETUP_MAG_RESET;
        return MPU_IN_PROGRESS; /* at once: the AK8963 needs no wait before its first stage */
    }
    return MPU_OK;
}

mpu_status_t mpu_init(mpu_t *m)
{
    memset(m, 0, sizeof(*m));
    m->mag_asa[0] = m->mag_asa[1] = m->mag_asa[2] = 1.0f;
    for (;;) {
        uint32_t wait_us;
        mpu_status_t st = mpu_setup_step(m, &wait_us);
        if (st != MPU_IN_PROGRESS) {
            return st;
        }
        while (wait_us > 0u) { /* bounded: one reset wait */
            uint16_t d = (wait_us > 50000u) ? 50000u : (uint16_t)wait_us;
            hal_delay_us(d);
            wait_us -= d;
        }
    }
}

void mpu_reinit_begin(mpu_t *m)
{
    hal_i2c_recover(); /* a slave stuck mid-byte would NACK everything that follows */
    m->pending = MPU_PENDING_NONE;
    m->healthy = false;
    m->setup_stage = MPU_SETUP_RESET;
    m->reinits++;
}

static void mpu_count_failure(mpu_t *m)
{
    m->errors++;
    if (m->consecutive_errors < 255) {
        m->consecutive_errors++;
    }
    if (m->consecutive_errors >= MPU_UNHEALTHY_AFTER) {
        m->healthy = false;
    }
}

/* Waits for the started transfer; bounded by the HAL's per-byte timeout. */
static hal_i2c_status_t mpu_wait(void)
{
    hal_i2c_status_t st;
    while ((st = hal_i2c_poll()) == HAL_I2C_BUSY) {
    }
    return st;
}

bool mpu_read_start(mpu_t *m)
{
    if (m->kind == MPU_KIND_NONE || m->pending != MPU_PENDING_NONE) {
        return false;
    }
    if (hal_i2c_read_start(MPU_ADDR, REG_ACCEL_XOUT_H, m->xfer, 14) != HAL_I2C_OK) {
        mpu_count_failure(m);
        return false;
    }
    m->pending = MPU_PENDING_IMU;
    return true;
}

bool mpu_read_finish(mpu_t *m)
{
    if (m->pending != MPU_PENDING_IMU) {
        return false;
    }
    m->pending = MPU_PENDING_NONE;
    if (mpu_wait() != HAL_I2C_OK) {
        mpu_count_failure(m); /* a torn sample is not used: old values stay */
        return false;
    }
    const uint8_t *b = m->xfer;
    for (int i = 0; i < 3; i++) {
        m->accel[i] = mpu_be16(&b[2 * i]);
        m->gyro[i] = mpu_be16(&b[8 + 2 * i]);
    }
    m->temp = mpu_be16(&b[6]);
    m->consecutive_errors = 0;
    m->healthy = true;
    m->reads++;
    return true;
}

bool mpu_read(mpu_t *m)
{
    return mpu_read_start(m) && mpu_read_finish(m);
}

/* Saturating: the status only asks whether there was any (no wrap back to none). */
static void mpu_mag_error(mpu_t *m)
{
    if (m->mag_errors != UINT8_MAX) {
        m->mag_errors++;
    }
}

bool mpu_read_mag_start(mpu_t *m)
{
    m->mag_fresh = false;
    if (!m->mag_present || m->pending != MPU_PENDING_NONE) {
        return false;
    }
    /* ST1, six data bytes, ST2 in one transfer: reading ST2 releases the data registers. */
    if (hal_i2c_read_start(MPU_AK8963_ADDR, AK_ST1, m->xfer, 8) != HAL_I2C_OK) {
        mpu_mag_error(m);
        return false;
    }
    m->pending = MPU_PENDING_MAG;
    return true;
}

bool mpu_read_mag_finish(mpu_t *m)
{
    if (m->pending != MPU_PENDING_MAG) {
        return false;
    }
    m->pending = MPU_PENDING_NONE;
    if (mpu_wait() != HAL_I2C_OK) {
        mpu_mag_error(m);
        return false;
    }
    const uint8_t *b = m->xfer;
    if (!(b[0] & AK_ST1_DRDY)) {
        return true;
    }
    if (b[7] & AK_ST2_HOFL) {
        m->mag_overflows++;
        return true;
    }
    for (int i = 0; i < 3; i++) {
        m->mag[i] = mpu_le16(&b[1 + 2 * i]);
    }
    m->mag_fresh = true;
    return true;
}

bool mpu_read_mag(mpu_t *m)
{
    return mpu_read_mag_start(m) && mpu_read_mag_finish(m);
}
