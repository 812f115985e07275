/* fuzz_lockstep.c - the firmware in lockstep with a small plant, every input random.
 *
 * Each 16-byte record is one tick: receiver widths (4 x 1 byte, 900..2200 us scaled, so the
 * arming gesture and flight happen), a disturbance torque, an ADC reading, one UART byte and
 * a flag byte (bit 0: receiver silent this tick, bit 1: IMU NACKs). The plant integrates body
 * rates from the motor commands and the disturbance and writes them to the virtual MPU6050.
 * Invariants: ESC 1000 us while disarmed; ESC never outside [1000, 2000] us; parameters change
 * only in a tick in which the firmware received a frame, or while it calibrates; after the run
 * every parameter is in range, and so is every value a reboot reads back from the EEPROM.
 */
#include <math.h>

#include "fuzz_common.h"
#include "sil_rc_fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void fuzz_put16(uint8_t *p, float v)
{
    float c = v > 32767.0f ? 32767.0f : (v < -32768.0f ? -32768.0f : v);
    int16_t x = (int16_t)c;
    p[0] = (uint8_t)((uint16_t)x >> 8);
    p[1] = (uint8_t)x;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 16u * 2000u) {
        return 0;
    }
    fuzz_boot(0);
    vbus_device_t *mpu = vbus_device(0x68);
    float rate[3] = {0, 0, 0};
    for (size_t i = 0; i + 16 <= size; i += 16) {
        const uint8_t *r = &data[i];
        uint16_t w[5];
        for (int ch = 0; ch < 4; ch++) {
            w[ch] = (uint16_t)(900u + (uint32_t)r[ch] * 1300u / 255u);
        }
        w[4] = 1500;
        if (!(r[11] & 1u)) {
            fuzz_rc_widths(fuzz_now + HAL_TICK_US, w);
        }
        mpu->fault = (r[11] & 2u) ? VBUS_FAULT_NACK_DATA : VBUS_FAULT_NONE;
        mpu->fault_count = (r[11] & 2u) ? 1u : 0u;
        fc_sim_hal()->adc = (uint16_t)((r[8] | (r[9] << 8)) & 0x3FF);
        fc_sim_uart_rx_push(&r[10], 1);
        /* plant: rates from the motor differences (X frame) plus the disturbance */
        const fc_sim_hal_t *h = fc_sim_hal();
        float m[4];
        for (int k = 0; k < 4; k++) {
            m[k] = (float)h->esc_us[k] - 1000.0f;
        }
        float dist = ((float)(int8_t)r[4]) * 0.01f;
        rate[0] += 0.004f * (0.002f * (m[1] + m[2] - m[0] - m[3]) + dist);
        rate[1] += 0.004f * (0.002f * (m[0] + m[2] - m[1] - m[3]) - dist);
        rate[2] += 0.004f * (0.001f * (m[0] + m[1] - m[2] - m[3]) + ((float)(int8_t)r[5]) * 0.01f);
        for (int k = 0; k < 3; k++) {
            rate[k] = rate[k] > 20.0f ? 20.0f : (rate[k] < -20.0f ? -20.0f : rate[k]);
            fuzz_put16(&mpu->regs[0x43 + 2 * k], rate[k] * 57.29578f * 65.5f);
        }
        fuzz_put16(&mpu->regs[0x3B], ((float)(int8_t)r[6]) * 16.0f);
        fuzz_put16(&mpu->regs[0x3D], ((float)(int8_t)r[7]) * 16.0f);
        fuzz_put16(&mpu->regs[0x3F], 4096.0f + ((float)(int8_t)r[12]) * 8.0f);

        float before[PARAM_COUNT];
        memcpy(before, param_values, sizeof(before));
        uint32_t frames = mav_stats()->rx_frames;
        bool calibrating = fc_state()->calibrating;
        fuzz_tick();
        for (int k = 0; k < HAL_ESC_COUNT; k++) {
            FUZZ_CHECK(h->esc_us[k] >= 1000u && h->esc_us[k] <= 2000u);
        }
        if (memcmp(before, param_values, sizeof(before)) != 0) {
            FUZZ_CHECK(mav_stats()->rx_frames != frames || calibrating ||
                       fc_state()->calibrating);
        }
    }
    fuzz_check_params();
    fuzz_boot(1); /* whatever the run saved must load back in range */
    fuzz_check_params();
    return 0;
}
