/* fc_layout.c - compiled with avr-gcc -S only: prints the AVR layout of fc_t and the enum
 * values the harness's users need (tests, bench, the Python HIL driver), so nobody hard-codes
 * an offset, a type or an enum value.
 * Output lines in the .s file: "@@LAYOUT <field> <offset> <size> <kind>" (kind: the ASCII
 * code of f float, i signed, u unsigned, bool or aggregate) and "@@ENUM <name> <value>". */
#include <stddef.h>

#include "fc.h"
#include "loop_stage.h"

#define KIND(x) _Generic((x), float: 'f', int8_t: 'i', int16_t: 'i', int32_t: 'i', default: 'u')
#define F(name, member)                                                                        \
    __asm__ volatile("\n@@LAYOUT " name " %0 %1 %2" ::"n"(offsetof(fc_t, member)),          \
                     "n"(sizeof(((fc_t *)0)->member)), "n"(KIND(((fc_t *)0)->member)))
#define E(name) __asm__ volatile("\n@@ENUM " #name " %0" ::"n"((int)(name)))

void fc_layout(void);
void fc_layout(void)
{
    __asm__ volatile("\n@@LAYOUT fc_t 0 %0 117" ::"n"(sizeof(fc_t)));
    F("ticks", ticks);
    F("now_us", now_us);
    F("overruns", overruns);
    F("busy_last", busy_last);
    F("busy_max", busy_max);
    F("busy_acc", busy_acc);
    F("rc", rc);
    F("rc.width_us", rc.width_us);
    F("rc.last_valid_us", rc.last_valid_us);
    F("rc.seen", rc.seen);
    F("rc.pulses", rc.pulses);
    F("rc.glitches", rc.glitches);
    F("imu_status", imu_status);
    F("imuh.fault", imuh.fault);
    F("imuh.level", imuh.level);
    F("mpu.reinits", mpu.reinits);
    F("imu_blind", imu_blind);
    F("arm.state", arm.state);
    F("arm.last_refusal", arm.last_refusal);
    F("arm.refusals", arm.refusals);
    F("calibrating", calibrating);
    F("mode", mode);
    F("esc_us", esc_us);
    F("bat_gain", bat_gain);
    F("sensors_present", sensors_present);
    F("sensors_health", sensors_health);
    F("led_state", led_state);
    F("led_on", led_on);
    F("att", att);
    F("sp", sp);
    F("bat", bat);
    F("bat.volts", bat.volts);
    F("att.roll", att.roll);
    F("att.pitch", att.pitch);
    F("att.yaw", att.yaw);
    F("sp.roll", sp.roll);
    F("sp.pitch", sp.pitch);
    F("sp.yaw_rate", sp.yaw_rate);
    F("sp.throttle", sp.throttle);
    F("mpu.consecutive_errors", mpu.consecutive_errors);
    F("mpu.healthy", mpu.healthy);
    F("fs.phase", fs.phase);
#if FC_ONBOARD_MAGCAL
    F("compass.cal_run.state", compass.cal_run.state);
    F("compass.cal_run.n", compass.cal_run.n);
    F("compass.cal_run.res", compass.cal_run.res);
#endif
    F("compass.hdg.accepted", compass.hdg.accepted);
    E(ARM_DISARMED);
    E(ARM_STARTING);
    E(ARM_ARMED);
    E(MPU_OK);
    E(MPU_ERR_ABSENT);
    E(MPU_ERR_BUS);
    E(FS_IDLE);
    E(FS_GUARD);
    E(FS_LANDING);
    E(FS_LANDED);
    E(FC_MODE_STABILIZE);
    E(FC_MODE_OFFBOARD);
    E(FC_STAGE_IDLE);
    E(FC_STAGE_COUNT);
}
