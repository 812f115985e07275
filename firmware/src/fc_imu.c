/* fc_imu.c - the flight core's side of IMU health: reads through the health check, what a
 * fault means armed and disarmed, and the re-initialisation of a faulted IMU on the ground.
 *
 * Armed: a DEGRADED IMU (usable samples still arrive, too few of them) keeps flying on the
 * samples it gets; a LOST IMU whose bus has gone silent stops the motors (IMU_LOST_ACT 0: the
 * chip is not coming back in the air) or sinks blind like frozen data (IMU_LOST_ACT 1); a LOST
 * IMU that answers with frozen or implausible data starts a blind descent: the averaged
 * integrator trims, IMU_BLIND_DROP below the collective, then motors off after IMU_BLIND_TIME
 * (a fall from hover height breaks the airframe, a quick sink does not).
 * Disarmed: a latched fault is re-initialised (bus recovery, WHO_AM_I, reset, configuration) and
 * cleared only by a second of good data after that; the gyro calibration then runs again.
 */
#include "fc_imu.h"
#include "fc_cache.h"

#include "fc.h"

extern fc_t fc;

enum {
    FC_IMU_REINIT_HOLDOFF_US = 500000u, /* fault first seen -> first re-initialisation */
    FC_IMU_REINIT_RETRY_US = 2000000u   /* a re-initialisation that did not cure it */
};

static bool fc_imu_data_fault(void)
{
    return fc.imuh.cause == IMUH_CAUSE_FROZEN || fc.imuh.cause == IMUH_CAUSE_IMPLAUSIBLE;
}

bool fc_imu_ok(void)
{
    return fc.mpu.kind != MPU_KIND_NONE && !fc.imuh.fault && fc.imu_reinit_stage == 0u;
}

bool fc_imu_read_start(void)
{
    if (fc.imu_reinit_stage != 0u || fc.mpu.kind == MPU_KIND_NONE) {
        return false;
    }
    fc.sched.imu_started = mpu_read_start(&fc.mpu);
    return true;
}

/* One STATUSTEXT per step up of an episode (degraded, lost, blind), not per flicker. */
static void fc_imu_report(uint8_t what)
{
    if (what > fc.imu_reported) {
        fc.imu_reported = what;
        fc_event_push(FC_EVT_IMU_HEALTH, (uint8_t)((what << 4) | (uint8_t)fc.imuh.cause));
    }
}

bool fc_imu_read_finish(uint32_t now_us)
{
    bool read_ok = fc.sched.imu_started && mpu_read_finish(&fc.mpu);
    bool had_fault = fc.imuh.fault;
    /* the two thresholds in integers, redone only when a parameter changed */
    static uint8_t fail_limit;
    static uint32_t lost_us;
    if (fc_param_stale_bit(FC_PC_IMU)) {
        fail_limit = imuh_fail_limit(param_values[P_IMU_FAIL_RATE]);
        lost_us = (uint32_t)(param_values[P_IMU_LOST_TIME] * 1e6f);
    }
    bool usable = imuh_update(&fc.imuh, read_ok, fc.mpu.xfer, now_us, fail_limit, lost_us);
    if (fc.imuh.level != IMUH_OK) {
        fc_imu_report((uint8_t)fc.imuh.level);
    } else if (had_fault && !fc.imuh.fault) {
        fc.imu_reported = FC_IMU_REPORTED_NONE;
        fc_event_push(FC_EVT_IMU_RECOVERED, 0);
    }
    return usable;
}

bool fc_imu_cut(uint32_t now_us)
{
    if (fc.imuh.level != IMUH_LOST && !fc.imu_blind) {
        return false;
    }
    if (!fc.imu_blind && (fc_imu_data_fault() || fc_param_on(P_IMU_LOST_ACT))) {
        fc.imu_blind = true;
        fc.imu_blind_since_us = now_us;
        fc.imu_blind_thr = fc.sp.throttle - param_values[P_IMU_BLIND_DROP];
        fc_imu_report(FC_IMU_REPORTED_BLIND);
        return false;
    }
    if (fc.imu_blind &&
        (float)(uint32_t)(now_us - fc.imu_blind_since_us) * 1e-6f < param_values[P_IMU_BLIND_TIME]) {
        return false;
    }
    fc_imu_report(FC_IMU_REPORTED_CUT);
    return true;
}

void fc_imu_disarmed(uint32_t now_us)
{
    fc.imu_blind = false;
    if (fc.imu_reinit_stage != 0u) {
        if ((int32_t)(now_us - fc.imu_reinit_at_us) < 0) {
            return; /* the chip is resetting */
        }
        uint32_t wait_us;
        mpu_status_t st = mpu_setup_step(&fc.mpu, &wait_us);
        if (st == MPU_IN_PROGRESS) {
            fc.imu_reinit_at_us = now_us + wait_us;
            return;
        }
        fc.imu_reinit_stage = 0u;
        fc.imu_reinit_at_us = now_us + FC_IMU_REINIT_RETRY_US;
        if (st == MPU_OK || st == MPU_ERR_MAG) {
            /* Good data must now follow; a reset chip also needs its gyro bias again. */
            imuh_rearm(&fc.imuh, now_us);
            fc_calibration_start(now_us);
        }
        return;
    }
    if (!fc.imuh.fault || fc.mpu.kind == MPU_KIND_NONE) {
        /* healthy; or no chip at boot: a wiring matter, no bus traffic for nobody */
        fc.imu_reinit_at_us = now_us + FC_IMU_REINIT_HOLDOFF_US;
        return;
    }
    if (fc.imuh.rearmed || (int32_t)(now_us - fc.imu_reinit_at_us) < 0) {
        return; /* waiting for the good data a re-initialisation must bring, or to retry */
    }
    mpu_reinit_begin(&fc.mpu);
    fc.imu_reinit_stage = 1u;
    fc.imu_reinit_at_us = now_us;
}
