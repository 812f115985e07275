/* param_list.h - the one parameter table: protocol, validation and EEPROM image all come from it.
 *
 * X(ID, type, default, min, max, flags)  -- the MAVLink name is the ID spelled as a string
 * (16 characters at most). Units are in the comments at the right. Adding, removing or reordering
 * an entry changes the table hash stored in EEPROM, so an old image falls back to defaults instead
 * of being read into the wrong slots.
 *
 * Defaults: chapter 4 of the thesis (YMFC-style loop: PID outputs in microseconds of ESC pulse,
 * 1800 us maximum, self-level from the accelerometer), converted from per-tick to per-second gains
 * and then tuned in the SIL where the thesis's values missed the step goals (see README).
 */
#ifndef PARAM_LIST_H
#define PARAM_LIST_H

#define PARAM_LIST(X) \
    X(RATE_RP_P,     PARAM_T_FLOAT, 2.0f,    0.0f, 20.0f, 0)  /* us per deg/s */           \
    X(RATE_RP_I,     PARAM_T_FLOAT, 10.0f,   0.0f, 200.0f, 0) /* us per deg */             \
    X(RATE_RP_D,     PARAM_T_FLOAT, 0.03f,  0.0f, 2.0f, 0)   /* us per deg/s^2 */         \
    X(RATE_Y_P,      PARAM_T_FLOAT, 8.0f,    0.0f, 20.0f, 0)  /* us per deg/s */           \
    X(RATE_Y_I,      PARAM_T_FLOAT, 5.0f,    0.0f, 200.0f, 0) /* us per deg */             \
    X(RATE_Y_D,      PARAM_T_FLOAT, 0.0f,    0.0f, 2.0f, 0)   /* us per deg/s^2 */         \
    X(RATE_I_MAX,    PARAM_T_FLOAT, 100.0f,  0.0f, 400.0f, 0) /* us, integrator clamp */   \
    X(RATE_OUT_MAX,  PARAM_T_FLOAT, 400.0f,  0.0f, 500.0f, 0) /* us, PID output clamp */   \
    X(RATE_D_LPF,    PARAM_T_FLOAT, 60.0f,   5.0f, 120.0f, 0) /* Hz, derivative filter */  \
    X(ANGLE_P,       PARAM_T_FLOAT, 13.0f,    0.0f, 40.0f, 0)  /* deg/s per deg */          \
    X(ANGLE_MAX,     PARAM_T_FLOAT, 33.0f,   5.0f, 60.0f, 0)  /* deg at full stick */      \
    X(ANGLE_RATE_MAX,PARAM_T_FLOAT, 200.0f,  30.0f, 720.0f, 0)/* deg/s, angle loop limit */ \
    X(YAW_RATE_MAX,  PARAM_T_FLOAT, 164.0f,  10.0f, 720.0f, 0)/* deg/s at full stick */    \
    X(RC_DEADBAND,   PARAM_T_INT,   8.0f,    0.0f, 50.0f, 0)  /* us around centre */       \
    X(ATT_TAU,       PARAM_T_FLOAT, 10.0f,    0.1f, 60.0f, 0)  /* s, accel correction */    \
    X(ATT_ACC_WIN,   PARAM_T_FLOAT, 0.15f,   0.01f, 1.0f, 0)  /* g, |a|-1g gate */         \
    X(ATT_ACC_TILT,  PARAM_T_FLOAT, 5.0f,    1.0f, 90.0f, 0)  /* deg, accel gate on tilt */\
    X(ESC_IDLE,      PARAM_T_INT,   1100.0f, 1000.0f, 1300.0f, PARAM_F_DISARMED) /* us */  \
    X(ESC_MAX,       PARAM_T_INT,   1800.0f, 1300.0f, 2000.0f, PARAM_F_DISARMED) /* us */  \
    X(ESC_LIMIT,     PARAM_T_INT,   2000.0f, 1300.0f, 2000.0f, PARAM_F_DISARMED) /* us */  \
    X(THR_MAX,       PARAM_T_INT,   1700.0f, 1200.0f, 2000.0f, 0) /* us, throttle cap */   \
    X(FRAME,         PARAM_T_INT,   0.0f,    0.0f, 1.0f, PARAM_F_DISARMED) /* 0 X, 1 + */  \
    X(BAT_SCALE,     PARAM_T_FLOAT, 0.0163f, 0.001f, 0.1f, 0) /* V per ADC count */        \
    X(BAT_LPF,       PARAM_T_FLOAT, 1.0f,    0.05f, 20.0f, 0) /* Hz, voltage filter */     \
    X(BAT_COMP,      PARAM_T_INT,   1.0f,    0.0f, 1.0f, 0)   /* compensation on/off */    \
    X(BAT_V_REF,     PARAM_T_FLOAT, 12.4f,   5.0f, 26.0f, 0)  /* V, no compensation here */\
    X(BAT_COMP_MIN,  PARAM_T_FLOAT, 9.0f,    3.0f, 26.0f, 0)  /* V, plausible window low */\
    X(BAT_COMP_MAX,  PARAM_T_FLOAT, 13.0f,   3.0f, 26.0f, 0)  /* V, plausible window high*/\
    X(BAT_LOW,       PARAM_T_FLOAT, 10.5f,   3.0f, 26.0f, 0)  /* V, low-battery warning */ \
    X(FS_RX_TIMEOUT, PARAM_T_FLOAT, 0.2f,    0.05f, 2.0f, 0)  /* s without valid pulses */ \
    X(FS_GUARD,      PARAM_T_FLOAT, 1.0f,    0.0f, 10.0f, 0)  /* s level+hold before land */\
    /* failsafe landing, land detector, crash check, disarm guards, battery failsafe */        \
    X(FS_LAND_RATE,  PARAM_T_FLOAT, 0.5f,    0.2f, 2.0f, 0)   /* m/s failsafe descent */    \
    X(FS_VZ_P,       PARAM_T_FLOAT, 200.0f,  10.0f, 500.0f, 0)/* us per m/s speed error */  \
    X(FS_VZ_I,       PARAM_T_FLOAT, 100.0f,  0.0f, 500.0f, 0) /* us per m/s per s */       \
    X(FS_PROBE,      PARAM_T_FLOAT, 0.5f,    0.1f, 5.0f, 0)   /* s between ground probes */ \
    X(FS_SINK,       PARAM_T_FLOAT, 0.0f,    0.0f, 50.0f, 0)  /* us below the speed loop */ \
    X(FS_IDLE_TIME,  PARAM_T_FLOAT, 0.3f,    0.0f, 5.0f, 0)   /* s idle after touchdown */  \
    X(HOVER_THR,     PARAM_T_FLOAT, 1500.0f, 1200.0f, 1800.0f, 0) /* us hover seed, band */ \
    X(HOVER_LEARN,   PARAM_T_INT,   1.0f,    0.0f, 1.0f, 0)   /* learn hover in flight */   \
    X(HOVER_TC,      PARAM_T_FLOAT, 10.0f,   1.0f, 60.0f, 0)  /* s hover learning filter */ \
    X(VZ_TAU,        PARAM_T_FLOAT, 8.0f,    1.0f, 60.0f, 0)  /* s vertical speed leak */   \
    X(LAND_FLOOR,    PARAM_T_FLOAT, 40.0f,   10.0f, 300.0f, 0)/* us below hover: low */     \
    X(LAND_ACC,      PARAM_T_FLOAT, 0.5f,    0.1f, 3.0f, 0)   /* m/s^2 counts as 1 g */     \
    X(LAND_RATE,     PARAM_T_FLOAT, 15.0f,   1.0f, 90.0f, 0)  /* deg/s counts as still */   \
    X(LAND_TIME,     PARAM_T_FLOAT, 0.25f,   0.05f, 5.0f, 0)  /* s conditions held */       \
    X(CRASH_CHECK,   PARAM_T_INT,   1.0f,    0.0f, 1.0f, 0)   /* crash check on/off */      \
    X(CRASH_ANGLE,   PARAM_T_FLOAT, 30.0f,   10.0f, 90.0f, 0) /* deg attitude error */      \
    X(CRASH_TIME,    PARAM_T_FLOAT, 2.0f,    0.1f, 10.0f, 0)  /* s beyond CRASH_ANGLE */    \
    X(CRASH_INV_TIME,PARAM_T_FLOAT, 0.5f,    0.0f, 5.0f, 0)   /* s inverted */              \
    X(ARM_HOLD,      PARAM_T_FLOAT, 1.0f,    0.2f, 5.0f, 0)   /* s stick gesture hold */    \
    X(BAT_CRIT,      PARAM_T_FLOAT, 9.9f,    3.0f, 26.0f, 0)  /* V: failsafe landing */     \
    X(BAT_HYST,      PARAM_T_FLOAT, 0.3f,    0.0f, 2.0f, 0)   /* V low/crit hysteresis */   \
    X(BAT_TIME,      PARAM_T_FLOAT, 1.5f,    0.1f, 10.0f, 0)  /* s low/crit debounce */     \
    X(BAT_COMP_TAPER,PARAM_T_FLOAT, 0.5f,    0.05f, 3.0f, 0)  /* V taper beyond window */   \
    X(BAT_FADE,      PARAM_T_FLOAT, 2.0f,    0.1f, 10.0f, 0)  /* s gain fade, bad reading */\
    X(GYRO_CAL_TIME, PARAM_T_FLOAT, 2.0f,    0.5f, 10.0f, 0)  /* s of samples averaged */  \
    X(GYRO_CAL_MOVE, PARAM_T_FLOAT, 3.0f,    0.5f, 20.0f, 0)  /* deg/s: moving, restart */ \
    X(ACC_TRIM_X,    PARAM_T_FLOAT, 0.0f,    -0.3f, 0.3f, 0)  /* g, level calibration */   \
    X(ACC_TRIM_Y,    PARAM_T_FLOAT, 0.0f,    -0.3f, 0.3f, 0)  /* g */                      \
    X(MAG_OFS_X,     PARAM_T_FLOAT, 0.0f,    -500.0f, 500.0f, 0) /* uT hard iron */        \
    X(MAG_OFS_Y,     PARAM_T_FLOAT, 0.0f,    -500.0f, 500.0f, 0)                           \
    X(MAG_OFS_Z,     PARAM_T_FLOAT, 0.0f,    -500.0f, 500.0f, 0)                           \
    X(MAG_SCL_X,     PARAM_T_FLOAT, 1.0f,    0.2f, 5.0f, 0)   /* soft iron, diagonal */    \
    X(MAG_SCL_Y,     PARAM_T_FLOAT, 1.0f,    0.2f, 5.0f, 0)                                \
    X(MAG_SCL_Z,     PARAM_T_FLOAT, 1.0f,    0.2f, 5.0f, 0)                                \
    X(OFFB_TIMEOUT,  PARAM_T_FLOAT, 0.5f,    0.1f, 5.0f, 0)   /* s setpoint watchdog */    \
    X(OFFB_MAX_TILT, PARAM_T_FLOAT, 30.0f,   5.0f, 60.0f, 0)  /* deg clamp */              \
    X(MAV_SYSID,     PARAM_T_INT,   1.0f,    1.0f, 250.0f, 0)                              \
    X(MAV_RATE_ATT,  PARAM_T_FLOAT, 50.0f,   0.0f, 100.0f, 0) /* Hz ATTITUDE */            \
    X(MAV_RATE_STR,  PARAM_T_FLOAT, 10.0f,   0.0f, 50.0f, 0)  /* Hz other streams */

#endif
