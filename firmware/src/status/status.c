/* status.c - sensor bits and LED from the core state (status.h). */
#include "status/status.h"

#include "fc_cache.h"
#include "fc_imu.h"
#include "flight/units.h"
#include "hal/hal.h"
#include "hal/hal_rom.h"
#include "sensors/compass.h"

/* Direct addressing on the AVR: a pointer into the large fc_t costs an offset per field. */
extern fc_t fc;

/* Each state's period and on-time, ms (FC_LED_* order; steady on is answered before); the
 * double flash is on for the first and third tenth of its second. */
#define STATUS_LED_T(period, on) ((uint32_t)(period) | (uint32_t)(on) << 16)
static const uint32_t status_led_times[5] HAL_ROM = {
    STATUS_LED_T(100u, 50u), STATUS_LED_T(1000u, 500u), STATUS_LED_T(1u, 1u) /* unused */,
    STATUS_LED_T(1000u, 100u), STATUS_LED_T(300u, 150u)};
#undef STATUS_LED_T

bool status_led_pattern(fc_led_state_t state, uint16_t ms)
{
    if (state == FC_LED_ARMED) {
        return true; /* steady, and the flight's state: no division */
    }
    if ((unsigned)state > (unsigned)FC_LED_FAULT) {
        return false;
    }
    uint32_t t = hal_rom_u32(&status_led_times[state]);
    uint16_t at = (uint16_t)(ms % (uint16_t)t);
    if (state == FC_LED_LOW_BATTERY && at >= 200u) {
        at = (uint16_t)(at - 200u); /* the second flash */
    }
    return at < (uint16_t)(t >> 16);
}
typedef char status_led_order_check[(FC_LED_CALIBRATING == 0 && FC_LED_READY == 1 &&
                                     FC_LED_ARMED == 2 && FC_LED_LOW_BATTERY == 3 &&
                                     FC_LED_FAULT == 4)
                                        ? 1 : -1];

void status_update(bool rc_ok)
{
    /* The calls first: the bit work after them then needs no saved registers. */
    bool armed = arm_is_armed(&fc.arm);
    bool imu_ok = fc_imu_ok();
    /* (compass_refresh checks its own cache too: only a moved generation can change use) */
    if (fc_param_stale_bit(FC_PC_COMPASS)) {
        compass_refresh(&fc.compass);
    }
    /* volts > 1.0f by its bits (exact, NaN false): no float library call */
    int32_t vbits = (int32_t)units_bits(fc.bat.volts);
    bool bat_present = vbits > 0x3F800000 && vbits <= 0x7F800000;

    uint32_t present = 0, health = 0;
    if (fc.mpu.kind != MPU_KIND_NONE) {
        present |= FC_SENSOR_GYRO | FC_SENSOR_ACCEL;
        if (imu_ok) {
            health |= FC_SENSOR_GYRO | FC_SENSOR_ACCEL;
        }
    }
    /* The magnetometer is enabled when calibrated and used for the heading; healthy when it
     * reads and its last sample was inside the field window. */
    bool mag_reads = fc.mpu.mag_present && (fc.mpu.mag_errors == 0 || imu_ok);
    if (fc.mpu.mag_present) {
        present |= FC_SENSOR_MAG;
        if (mag_reads && (!fc.compass.use || fc.compass.healthy)) {
            health |= FC_SENSOR_MAG;
        }
    }
    if (fc.rc.pulses > 0) {
        present |= FC_SENSOR_RC;
        if (rc_ok) {
            health |= FC_SENSOR_RC;
        }
    }
    if (bat_present) {
        present |= FC_SENSOR_BATTERY;
        if (!fc.bat.low) {
            health |= FC_SENSOR_BATTERY;
        }
    }
    fc.sensors_present = present;
    fc.sensors_health = health;
    fc.sensors_enabled = (fc.mpu.mag_present && fc.compass.use)
                             ? present
                             : (present & ~(uint32_t)FC_SENSOR_MAG);

    if (!imu_ok) {
        fc.led_state = FC_LED_FAULT;
    } else if (fc.calibrating) {
        fc.led_state = FC_LED_CALIBRATING;
    } else if (fc.bat.low) {
        fc.led_state = FC_LED_LOW_BATTERY;
    } else if (armed) {
        fc.led_state = FC_LED_ARMED;
    } else {
        fc.led_state = FC_LED_READY;
    }
    /* LED time runs at 4 ms per tick over a 3 s cycle, a multiple of every pattern's period:
     * it stays inside the cycle, so the wrap is a compare (a 16-bit division a tick otherwise). */
    uint16_t ms = (uint16_t)(fc.led_ms + HAL_TICK_US / 1000);
    if (ms >= STATUS_LED_CYCLE_MS) {
        ms = (uint16_t)(ms - STATUS_LED_CYCLE_MS);
    }
    fc.led_ms = ms;
    fc.led_on = status_led_pattern(fc.led_state, fc.led_ms);
    hal_led_set(fc.led_on);
}
