/* param_list.h - the one parameter table: protocol, validation and EEPROM image all come from it.
 *
 * X(ID, type, default, min, max, in_flight)  -- the MAVLink name is the ID spelled as a string
 * (16 characters at most). Units are in the comments at the right. in_flight says what may
 * change while armed: PARAM_GROUND (nothing: frame, ids, sensor calibration, ESC range, failsafe
 * configuration, storage layout), PARAM_FLIGHT (any value of the range) or
 * PARAM_FLIGHT_IN(lo, hi) (tuning, only within bounds that keep the vehicle flyable). Rows may
 * be added, removed or reordered: the EEPROM store (param_store.c) keys every value by a hash
 * of its name and type, so an update keeps every value whose row still exists and is in range.
 *
 * Defaults: chapter 4 of the thesis (YMFC-style loop: PID outputs in microseconds of ESC pulse,
 * 1800 us maximum, self-level from the accelerometer), converted from per-tick to per-second gains
 * and then tuned in the SIL where the thesis's values missed the step goals (see README).
 */
#ifndef PARAM_LIST_H
#define PARAM_LIST_H

#define PARAM_LIST(X) \
    X(RATE_RP_P,     PARAM_T_FLOAT, 2.0f,    0.0f, 20.0f, PARAM_FLIGHT_IN(0.5f, 5.0f))  /* us per deg/s */           \
    X(RATE_RP_I,     PARAM_T_FLOAT, 10.0f,   0.0f, 200.0f, PARAM_FLIGHT_IN(0.0f, 50.0f)) /* us per deg */             \
    X(RATE_RP_D,     PARAM_T_FLOAT, 0.03f,  0.0f, 2.0f, PARAM_FLIGHT_IN(0.0f, 0.1f))   /* us per deg/s^2 */         \
    X(RATE_Y_P,      PARAM_T_FLOAT, 8.0f,    0.0f, 20.0f, PARAM_FLIGHT_IN(1.0f, 16.0f))  /* us per deg/s */           \
    X(RATE_Y_I,      PARAM_T_FLOAT, 5.0f,    0.0f, 200.0f, PARAM_FLIGHT_IN(0.0f, 50.0f)) /* us per deg */             \
    X(RATE_Y_D,      PARAM_T_FLOAT, 0.0f,    0.0f, 2.0f, PARAM_FLIGHT_IN(0.0f, 0.1f))   /* us per deg/s^2 */         \
    X(RATE_I_MAX,    PARAM_T_FLOAT, 100.0f,  0.0f, 400.0f, PARAM_FLIGHT_IN(0.0f, 200.0f)) /* us, integrator clamp */   \
    X(RATE_OUT_MAX,  PARAM_T_FLOAT, 400.0f,  0.0f, 500.0f, PARAM_FLIGHT_IN(200.0f, 500.0f)) /* us, PID output clamp */   \
    X(RATE_D_LPF,    PARAM_T_FLOAT, 60.0f,   5.0f, 120.0f, PARAM_FLIGHT_IN(20.0f, 120.0f)) /* Hz, derivative filter */  \
    X(ANGLE_P,       PARAM_T_FLOAT, 13.0f,    0.0f, 40.0f, PARAM_FLIGHT_IN(4.0f, 25.0f))  /* deg/s per deg */          \
    X(ANGLE_MAX,     PARAM_T_FLOAT, 33.0f,   5.0f, 60.0f, PARAM_FLIGHT_IN(5.0f, 45.0f))  /* deg at full stick */      \
    X(ANGLE_RATE_MAX,PARAM_T_FLOAT, 200.0f,  30.0f, 720.0f, PARAM_FLIGHT_IN(60.0f, 720.0f))/* deg/s, angle loop limit */ \
    X(YAW_RATE_MAX,  PARAM_T_FLOAT, 164.0f,  10.0f, 720.0f, PARAM_FLIGHT_IN(10.0f, 360.0f))/* deg/s at full stick */    \
    X(RC_DEADBAND,   PARAM_T_INT,   8.0f,    0.0f, 50.0f, PARAM_GROUND)  /* us around centre */       \
    X(ATT_TAU,       PARAM_T_FLOAT, 10.0f,    0.1f, 60.0f, PARAM_FLIGHT_IN(2.0f, 30.0f))  /* s, accel correction */    \
    X(ATT_ACC_WIN,   PARAM_T_FLOAT, 0.15f,   0.01f, 1.0f, PARAM_FLIGHT_IN(0.05f, 0.5f))  /* g, |a|-1g gate */         \
    X(ATT_ACC_TILT,  PARAM_T_FLOAT, 5.0f,    1.0f, 90.0f, PARAM_FLIGHT_IN(2.0f, 20.0f))  /* deg, accel gate on tilt */\
    X(ESC_IDLE,      PARAM_T_INT,   1100.0f, 1000.0f, 1300.0f, PARAM_GROUND) /* us */  \
    X(ESC_MAX,       PARAM_T_INT,   1800.0f, 1300.0f, 2000.0f, PARAM_GROUND) /* us */  \
    X(ESC_LIMIT,     PARAM_T_INT,   2000.0f, 1300.0f, 2000.0f, PARAM_GROUND) /* us */  \
    X(THR_MAX,       PARAM_T_INT,   1700.0f, 1200.0f, 2000.0f, PARAM_FLIGHT_IN(1650.0f, 2000.0f)) /* us, throttle cap */   \
    X(FRAME,         PARAM_T_INT,   0.0f,    0.0f, 1.0f, PARAM_GROUND) /* 0 X, 1 + */  \
    X(BAT_SCALE,     PARAM_T_FLOAT, 0.0163f, 0.001f, 0.1f, PARAM_GROUND) /* V per ADC count */        \
    X(BAT_LPF,       PARAM_T_FLOAT, 1.0f,    0.05f, 20.0f, PARAM_FLIGHT_IN(0.2f, 5.0f)) /* Hz, voltage filter */     \
    X(BAT_COMP,      PARAM_T_INT,   1.0f,    0.0f, 1.0f, PARAM_GROUND)   /* compensation on/off */    \
    X(BAT_V_REF,     PARAM_T_FLOAT, 12.4f,   5.0f, 26.0f, PARAM_GROUND)  /* V, no compensation here */\
    X(BAT_COMP_MIN,  PARAM_T_FLOAT, 9.0f,    3.0f, 26.0f, PARAM_GROUND)  /* V, plausible window low */\
    X(BAT_COMP_MAX,  PARAM_T_FLOAT, 13.0f,   3.0f, 26.0f, PARAM_GROUND)  /* V, plausible window high*/\
    X(BAT_LOW,       PARAM_T_FLOAT, 10.5f,   3.0f, 26.0f, PARAM_GROUND)  /* V, low-battery warning */ \
    X(FS_RX_TIMEOUT, PARAM_T_FLOAT, 0.2f,    0.05f, 2.0f, PARAM_GROUND)  /* s without valid pulses */ \
    X(FS_GUARD,      PARAM_T_FLOAT, 1.0f,    0.0f, 10.0f, PARAM_GROUND)  /* s level+hold before land */\
    /* failsafe landing, land detector, crash check, disarm guards, battery failsafe */        \
    X(FS_LAND_RATE,  PARAM_T_FLOAT, 0.5f,    0.2f, 2.0f, PARAM_GROUND)   /* m/s failsafe descent */    \
    X(FS_VZ_P,       PARAM_T_FLOAT, 200.0f,  10.0f, 500.0f, PARAM_GROUND)/* us per m/s speed error */  \
    X(FS_VZ_I,       PARAM_T_FLOAT, 100.0f,  0.0f, 500.0f, PARAM_GROUND) /* us per m/s per s */       \
    X(FS_PROBE,      PARAM_T_FLOAT, 0.5f,    0.1f, 5.0f, PARAM_GROUND)   /* s between ground probes */ \
    X(FS_SINK,       PARAM_T_FLOAT, 0.0f,    0.0f, 50.0f, PARAM_GROUND)  /* us below the speed loop */ \
    X(FS_IDLE_TIME,  PARAM_T_FLOAT, 0.3f,    0.0f, 5.0f, PARAM_GROUND)   /* s idle after touchdown */  \
    X(HOVER_THR,     PARAM_T_FLOAT, 1500.0f, 1200.0f, 1800.0f, PARAM_GROUND) /* us hover seed, band */ \
    X(HOVER_LEARN,   PARAM_T_INT,   1.0f,    0.0f, 1.0f, PARAM_GROUND)   /* learn hover in flight */   \
    X(HOVER_TC,      PARAM_T_FLOAT, 10.0f,   1.0f, 60.0f, PARAM_GROUND)  /* s hover learning filter */ \
    X(VZ_TAU,        PARAM_T_FLOAT, 8.0f,    1.0f, 60.0f, PARAM_GROUND)  /* s vertical speed leak */   \
    X(LAND_FLOOR,    PARAM_T_FLOAT, 40.0f,   10.0f, 300.0f, PARAM_GROUND)/* us below hover: low */     \
    X(LAND_ACC,      PARAM_T_FLOAT, 0.5f,    0.1f, 3.0f, PARAM_GROUND)   /* m/s^2 counts as 1 g */     \
    X(LAND_RATE,     PARAM_T_FLOAT, 15.0f,   1.0f, 90.0f, PARAM_GROUND)  /* deg/s counts as still */   \
    X(LAND_TIME,     PARAM_T_FLOAT, 0.25f,   0.05f, 5.0f, PARAM_GROUND)  /* s conditions held */       \
    X(CRASH_CHECK,   PARAM_T_INT,   1.0f,    0.0f, 1.0f, PARAM_GROUND)   /* crash check on/off */      \
    X(CRASH_ANGLE,   PARAM_T_FLOAT, 30.0f,   10.0f, 90.0f, PARAM_GROUND) /* deg attitude error */      \
    X(CRASH_TIME,    PARAM_T_FLOAT, 2.0f,    0.1f, 10.0f, PARAM_GROUND)  /* s beyond CRASH_ANGLE */    \
    X(CRASH_INV_TIME,PARAM_T_FLOAT, 0.5f,    0.0f, 5.0f, PARAM_GROUND)   /* s inverted */              \
    X(ARM_HOLD,      PARAM_T_FLOAT, 1.0f,    0.2f, 5.0f, PARAM_GROUND)   /* s stick gesture hold */    \
    X(BAT_CRIT,      PARAM_T_FLOAT, 9.9f,    3.0f, 26.0f, PARAM_GROUND)  /* V: failsafe landing */     \
    X(BAT_HYST,      PARAM_T_FLOAT, 0.3f,    0.0f, 2.0f, PARAM_GROUND)   /* V low/crit hysteresis */   \
    X(BAT_TIME,      PARAM_T_FLOAT, 1.5f,    0.1f, 10.0f, PARAM_GROUND)  /* s low/crit debounce */     \
    X(BAT_COMP_TAPER,PARAM_T_FLOAT, 0.5f,    0.05f, 3.0f, PARAM_GROUND)  /* V taper beyond window */   \
    X(BAT_FADE,      PARAM_T_FLOAT, 2.0f,    0.1f, 10.0f, PARAM_GROUND)  /* s gain fade, bad reading */\
    X(GYRO_CAL_TIME, PARAM_T_FLOAT, 2.0f,    0.5f, 10.0f, PARAM_GROUND)  /* s of samples averaged */  \
    X(GYRO_CAL_MOVE, PARAM_T_FLOAT, 3.0f,    0.5f, 20.0f, PARAM_GROUND)  /* deg/s: moving, restart */ \
    X(ACC_TRIM_X,    PARAM_T_FLOAT, 0.0f,    -0.3f, 0.3f, PARAM_GROUND)  /* g, level calibration */   \
    X(ACC_TRIM_Y,    PARAM_T_FLOAT, 0.0f,    -0.3f, 0.3f, PARAM_GROUND)  /* g */                      \
    /* setup: six-position accelerometer calibration, receiver endpoints, motor test */     \
    X(ACC_OFS_X,     PARAM_T_FLOAT, 0.0f,    -0.5f, 0.5f, PARAM_GROUND)  /* g, body axes, sensor bias */\
    X(ACC_OFS_Y,     PARAM_T_FLOAT, 0.0f,    -0.5f, 0.5f, PARAM_GROUND)  /* g */                      \
    X(ACC_OFS_Z,     PARAM_T_FLOAT, 0.0f,    -0.5f, 0.5f, PARAM_GROUND)  /* g */                      \
    X(ACC_SCL_X,     PARAM_T_FLOAT, 1.0f,    0.8f, 1.2f, PARAM_GROUND)   /* sensor scale correction */\
    X(ACC_SCL_Y,     PARAM_T_FLOAT, 1.0f,    0.8f, 1.2f, PARAM_GROUND)                                \
    X(ACC_SCL_Z,     PARAM_T_FLOAT, 1.0f,    0.8f, 1.2f, PARAM_GROUND)                                \
    X(RC_ROLL_MIN,   PARAM_T_INT,   1000.0f, 900.0f, 1350.0f, PARAM_GROUND) /* us, receiver endpoint */\
    X(RC_ROLL_CTR,   PARAM_T_INT,   1500.0f, 1400.0f, 1600.0f, PARAM_GROUND) /* us, stick centre */   \
    X(RC_ROLL_MAX,   PARAM_T_INT,   2000.0f, 1650.0f, 2200.0f, PARAM_GROUND) /* us */                 \
    X(RC_PITCH_MIN,  PARAM_T_INT,   1000.0f, 900.0f, 1350.0f, PARAM_GROUND)                           \
    X(RC_PITCH_CTR,  PARAM_T_INT,   1500.0f, 1400.0f, 1600.0f, PARAM_GROUND)                          \
    X(RC_PITCH_MAX,  PARAM_T_INT,   2000.0f, 1650.0f, 2200.0f, PARAM_GROUND)                          \
    X(RC_YAW_MIN,    PARAM_T_INT,   1000.0f, 900.0f, 1350.0f, PARAM_GROUND)                           \
    X(RC_YAW_CTR,    PARAM_T_INT,   1500.0f, 1400.0f, 1600.0f, PARAM_GROUND)                          \
    X(RC_YAW_MAX,    PARAM_T_INT,   2000.0f, 1650.0f, 2200.0f, PARAM_GROUND)                          \
    X(RC_THR_MIN,    PARAM_T_INT,   1000.0f, 900.0f, 1300.0f, PARAM_GROUND) /* us */   \
    X(RC_THR_MAX,    PARAM_T_INT,   2000.0f, 1700.0f, 2200.0f, PARAM_GROUND) /* us */  \
    X(RC_REV,        PARAM_T_INT,   0.0f,    0.0f, 15.0f, PARAM_GROUND) /* bits: R P T Y */\
    X(MOT_TEST_MAX,  PARAM_T_INT,   15.0f,   0.0f, 50.0f, PARAM_GROUND)  /* %, motor test ceiling */  \
    X(MAG_OFS_X,     PARAM_T_FLOAT, 0.0f,    -3000.0f, 3000.0f, PARAM_GROUND) /* mG hard iron, body */\
    X(MAG_OFS_Y,     PARAM_T_FLOAT, 0.0f,    -3000.0f, 3000.0f, PARAM_GROUND) /* mG */                \
    X(MAG_OFS_Z,     PARAM_T_FLOAT, 0.0f,    -3000.0f, 3000.0f, PARAM_GROUND) /* mG */                \
    X(MAG_SI_XX,     PARAM_T_FLOAT, 1.0f,    0.2f, 5.0f, PARAM_GROUND)   /* soft iron W, symmetric */ \
    X(MAG_SI_YY,     PARAM_T_FLOAT, 1.0f,    0.2f, 5.0f, PARAM_GROUND)                                \
    X(MAG_SI_ZZ,     PARAM_T_FLOAT, 1.0f,    0.2f, 5.0f, PARAM_GROUND)                                \
    X(MAG_SI_XY,     PARAM_T_FLOAT, 0.0f,    -1.0f, 1.0f, PARAM_GROUND)                               \
    X(MAG_SI_XZ,     PARAM_T_FLOAT, 0.0f,    -1.0f, 1.0f, PARAM_GROUND)                               \
    X(MAG_SI_YZ,     PARAM_T_FLOAT, 0.0f,    -1.0f, 1.0f, PARAM_GROUND)                               \
    X(MAG_FIELD,     PARAM_T_FLOAT, 0.0f,    0.0f, 2000.0f, PARAM_GROUND) /* mG calibrated; 0 none */ \
    X(MAG_FIELD_WIN, PARAM_T_FLOAT, 0.15f,   0.02f, 1.0f, PARAM_GROUND) /* reject | |m|/field-1 | > */\
    X(MAG_TAU,       PARAM_T_FLOAT, 2.0f,    0.0f, 100.0f, PARAM_GROUND) /* s heading fusion; 0 off */\
    X(MAG_DECL,      PARAM_T_FLOAT, 0.0f,    -180.0f, 180.0f, PARAM_GROUND) /* deg declination, E+ */ \
    X(OFFB_TIMEOUT,  PARAM_T_FLOAT, 0.5f,    0.1f, 5.0f, PARAM_GROUND)   /* s setpoint watchdog */    \
    X(OFFB_MAX_TILT, PARAM_T_FLOAT, 30.0f,   5.0f, 60.0f, PARAM_GROUND)  /* deg clamp */              \
    X(MAV_SYSID,     PARAM_T_INT,   1.0f,    1.0f, 250.0f, PARAM_GROUND)                              \
    X(MAV_RATE_ATT,  PARAM_T_FLOAT, 50.0f,   0.0f, 100.0f, PARAM_FLIGHT) /* Hz ATTITUDE */            \
    X(MAV_RATE_STR,  PARAM_T_FLOAT, 10.0f,   0.0f, 50.0f, PARAM_FLIGHT)  /* Hz other streams */ \
    /* IMU health, who may command, offboard hand-back (fc_imu.c, mav_auth.c, offboard.c) */   \
    X(IMU_FAIL_RATE, PARAM_T_FLOAT, 0.25f,   0.05f, 1.0f, PARAM_GROUND)  /* of 32 reads: degraded */ \
    X(IMU_LOST_TIME, PARAM_T_FLOAT, 0.1f,    0.02f, 0.5f, PARAM_GROUND)  /* s no usable sample */  \
    X(IMU_BLIND_DROP,PARAM_T_INT,   25.0f,   0.0f, 200.0f, PARAM_GROUND) /* us below collective */ \
    X(IMU_BLIND_TIME,PARAM_T_FLOAT, 4.0f,    0.0f, 30.0f, PARAM_GROUND)  /* s blind, then off */   \
    X(IMU_LOST_ACT,  PARAM_T_INT,   0.0f,    0.0f, 1.0f, PARAM_GROUND)   /* bus lost: 0 off, 1 sink*/\
    X(MAV_GCS_SYSID, PARAM_T_INT,   255.0f,  0.0f, 255.0f, PARAM_GROUND) /* 0: anyone commands */ \
    X(OFFB_STICK_BAND,PARAM_T_INT,  50.0f,   10.0f, 300.0f, PARAM_GROUND)/* us: pilot takes over */\
    X(OFFB_RC_LOSS,  PARAM_T_INT,   0.0f,    0.0f, 1.0f, PARAM_GROUND)   /* 1: keep while fresh */ \
    X(OFFB_GCS_TIMEOUT,PARAM_T_FLOAT,3.0f,   0.5f, 30.0f, PARAM_GROUND)  /* s GCS heartbeat */ \
    /* Ground-station conventions: every arming check is always on; ARMING_CHECK = 1 ("all")  \
     * says so the way ArduPilot's ground stations read it, and cannot be changed. */         \
    X(ARMING_CHECK,  PARAM_T_INT,   1.0f,    1.0f, 1.0f, PARAM_GROUND)   /* 1 = all, fixed */

#endif
