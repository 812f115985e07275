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
    X(FS_LAND_THR,   PARAM_T_INT,   1400.0f, 1000.0f, 1800.0f, 0) /* us descent throttle */ \
    X(FS_LAND_TIME,  PARAM_T_FLOAT, 10.0f,   0.0f, 60.0f, 0)  /* s of descent, then off */ \
    X(GYRO_CAL_TIME, PARAM_T_FLOAT, 2.0f,    0.5f, 10.0f, 0)  /* s of samples averaged */  \
    X(GYRO_CAL_MOVE, PARAM_T_FLOAT, 3.0f,    0.5f, 20.0f, 0)  /* deg/s: moving, restart */ \
    X(ACC_TRIM_X,    PARAM_T_FLOAT, 0.0f,    -0.3f, 0.3f, 0)  /* g, level calibration */   \
    X(ACC_TRIM_Y,    PARAM_T_FLOAT, 0.0f,    -0.3f, 0.3f, 0)  /* g */                      \
    X(MAG_OFS_X,     PARAM_T_FLOAT, 0.0f,    -3000.0f, 3000.0f, 0) /* mG hard iron, body */\
    X(MAG_OFS_Y,     PARAM_T_FLOAT, 0.0f,    -3000.0f, 3000.0f, 0) /* mG */                \
    X(MAG_OFS_Z,     PARAM_T_FLOAT, 0.0f,    -3000.0f, 3000.0f, 0) /* mG */                \
    X(MAG_SI_XX,     PARAM_T_FLOAT, 1.0f,    0.2f, 5.0f, 0)   /* soft iron W, symmetric */ \
    X(MAG_SI_YY,     PARAM_T_FLOAT, 1.0f,    0.2f, 5.0f, 0)                                \
    X(MAG_SI_ZZ,     PARAM_T_FLOAT, 1.0f,    0.2f, 5.0f, 0)                                \
    X(MAG_SI_XY,     PARAM_T_FLOAT, 0.0f,    -1.0f, 1.0f, 0)                               \
    X(MAG_SI_XZ,     PARAM_T_FLOAT, 0.0f,    -1.0f, 1.0f, 0)                               \
    X(MAG_SI_YZ,     PARAM_T_FLOAT, 0.0f,    -1.0f, 1.0f, 0)                               \
    X(MAG_FIELD,     PARAM_T_FLOAT, 0.0f,    0.0f, 2000.0f, 0) /* mG calibrated; 0 none */ \
    X(MAG_FIELD_WIN, PARAM_T_FLOAT, 0.15f,   0.02f, 1.0f, 0) /* reject | |m|/field-1 | > */\
    X(MAG_TAU,       PARAM_T_FLOAT, 2.0f,    0.0f, 100.0f, 0) /* s heading fusion; 0 off */\
    X(MAG_DECL,      PARAM_T_FLOAT, 0.0f,    -180.0f, 180.0f, 0) /* deg declination, E+ */ \
    X(OFFB_TIMEOUT,  PARAM_T_FLOAT, 0.5f,    0.1f, 5.0f, 0)   /* s setpoint watchdog */    \
    X(OFFB_MAX_TILT, PARAM_T_FLOAT, 30.0f,   5.0f, 60.0f, 0)  /* deg clamp */              \
    X(MAV_SYSID,     PARAM_T_INT,   1.0f,    1.0f, 250.0f, 0)                              \
    X(MAV_RATE_ATT,  PARAM_T_FLOAT, 50.0f,   0.0f, 100.0f, 0) /* Hz ATTITUDE */            \
    X(MAV_RATE_STR,  PARAM_T_FLOAT, 10.0f,   0.0f, 50.0f, 0)  /* Hz other streams */

#endif
