# sources.mk - the flight sources, shared by every build of the firmware.
# The AVR image adds hal/avr and main_avr.c; the native library adds hal/native and sim/ (the
# simulated devices the host HAL reads).
# Paths are relative to firmware/src.
FC_SRCS := \
	loop.c \
	fc.c \
	fc_imu.c \
	fc_safety.c \
	status/status.c \
	status/events.c \
	config/param.c \
	config/param_store.c \
	drivers/mpu.c \
	rx/rx.c \
	rx/rc_map.c \
	flight/attitude.c \
	flight/fxq.c \
	flight/fxq_trig.c \
	flight/pid.c \
	flight/mixer.c \
	flight/battery.c \
	flight/arming.c \
	flight/failsafe.c \
	flight/vertical.c \
	flight/land.c \
	flight/crash.c \
	flight/offboard.c \
	flight/imu_health.c \
	flight/accel_cal.c \
	flight/motor_test.c \
	flight/heading.c \
	sensors/compass.c \
	sensors/magcal.c \
	sensors/imu_scale.c \
	telemetry/mav.c \
	telemetry/mav_text.c \
	telemetry/mav_auth.c \
	telemetry/mav_setup.c \
	telemetry/mav_linkq.c \
	telemetry/mav_magcal.c \
	crypto/sha256.c

FC_CSTD := -std=c99
FC_WARN := -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes -Wmissing-prototypes
# Host only: on the AVR double is float, and avr-libc's fabsf/sinf are double functions, so the
# warning would only flag its own headers there.
FC_WARN_NATIVE := $(FC_WARN) -Wdouble-promotion
