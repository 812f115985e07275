"""Register-level IMU, magnetometer and battery ADC output."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from megafc.plant import DisturbanceConfig, MagConfig, Quadrotor, SensorConfig, get_preset
from megafc.plant.rigid_body import world_to_body
from megafc.plant.sensors import (
    AdcConfig,
    ImuConfig,
    adc_counts,
    ak8963_registers,
    asa_factor,
    mpu_registers,
)

G = 9.80665
IDEAL = SensorConfig.ideal()
ZERO7 = [0.0] * 7


def mpu(f: tuple[float, float, float], w: tuple[float, float, float] = (0.0, 0.0, 0.0),
        cfg: ImuConfig = IDEAL.imu) -> tuple[int, ...]:
    return struct.unpack(">7h", mpu_registers(f, w, cfg, ZERO7))


def gravity_in_body(roll: float, pitch: float) -> tuple[float, float, float]:
    return world_to_body(roll, pitch, 0.3, (0.0, 0.0, -G))


def plant(sensors: SensorConfig = IDEAL) -> Quadrotor:
    return Quadrotor(get_preset("q450"), np.random.default_rng(0), DisturbanceConfig.none(),
                     sensors)


def test_level_at_rest_reads_plus_one_g_on_sensor_z() -> None:
    mpu14, mag7, adc = plant().sensor_bytes()
    assert len(mpu14) == 14 and len(mag7) == 7
    ax, ay, az, _, gx, gy, gz = struct.unpack(">7h", mpu14)
    assert (ax, ay, az, gx, gy, gz) == (0, 0, 4096, 0, 0, 0)
    assert mpu14[4:6] == b"\x10\x00"  # big-endian: high byte first
    assert adc == round(12.6 / 0.0163 - 0.35 * 0.04 / 0.0163)  # resting pack minus avionics


def test_tilt_signs_on_accel_x_and_y() -> None:
    ax, ay, az, *_ = mpu(gravity_in_body(math.radians(30.0), 0.0))  # right side down
    assert ax == 0 and ay == 2048 and az == round(4096 * math.cos(math.radians(30.0)))
    ax, ay, _, *_ = mpu(gravity_in_body(0.0, math.radians(30.0)))  # nose up
    assert ax == 2048 and ay == 0
    # The firmware's formulas (conventions.md) recover the angles from the body axes.
    f = gravity_in_body(0.2, -0.1)
    assert math.atan2(-f[1], -f[2]) == pytest.approx(0.2)
    assert math.atan2(f[0], math.hypot(f[1], f[2])) == pytest.approx(-0.1)


def test_free_fall_reads_zero_and_hover_reads_thrust() -> None:
    p = plant()
    p.set_state(pos=(0.0, 0.0, -50.0), euler=(0.4, 0.2, 0.0))
    p.step((1000.0,) * 4)
    ax, ay, az, *_ = struct.unpack(">7h", p.sensor_bytes()[0])
    assert abs(ax) <= 1 and abs(ay) <= 1 and abs(az) <= 1
    w = p.hover_rotor_speed()
    p.set_state(pos=(0.0, 0.0, -50.0), euler=(0.4, 0.2, 0.0), rotor_speeds=(w,) * 4)
    p.command_rotor_speeds((w,) * 4)
    ax, ay, az, *_ = struct.unpack(">7h", p.sensor_bytes()[0])
    assert abs(ax) <= 2 and abs(ay) <= 2 and az == pytest.approx(4096, abs=3)


def test_gyro_counts_match_rates_in_sensor_axes() -> None:
    *_, gx, gy, gz = mpu((0.0, 0.0, -G), (0.5, -0.25, 1.0))
    k = 65.5 * 180.0 / math.pi
    assert (gx, gy, gz) == (round(0.5 * k), round(0.25 * k), round(-1.0 * k))


def test_saturation_and_quantisation() -> None:
    *_, gx, gy, gz = mpu((0.0, 0.0, -G), (10.0, 10.0, -10.0))  # 573 deg/s > 500
    assert (gx, gy, gz) == (32767, -32768, 32767)
    ax, _, az, *_ = mpu((-10.0 * G, 0.0, 10.0 * G))
    assert (ax, az) == (-32768, -32768)
    lsb = G / 4096.0
    assert mpu((100.4 * lsb, 0.0, 0.0))[0] == 100
    assert mpu((100.6 * lsb, 0.0, 0.0))[0] == 101


def test_bias_and_noise_move_counts() -> None:
    cfg = ImuConfig(accel_bias_g=(0.01, 0.0, 0.0), gyro_bias_dps=(0.0, 1.0, 0.0),
                    accel_noise_g=0.0, gyro_noise_dps=0.0)
    ax, *_, gy, _ = mpu((0.0, 0.0, -G), cfg=cfg)
    assert ax == round(0.01 * 4096) and gy == round(65.5)
    noisy = SensorConfig()
    p = plant(sensors=noisy)
    reads = {p.sensor_bytes()[0] for _ in range(20)}
    assert len(reads) > 10


def test_temperature_register() -> None:
    t6 = mpu((0.0, 0.0, -G), cfg=ImuConfig(temperature_c=25.0, temp_noise_c=0.0))[3]
    assert t6 / 340.0 + 36.53 == pytest.approx(25.0, abs=0.01)
    cfg9 = ImuConfig(model="mpu9250", temperature_c=25.0, temp_noise_c=0.0)
    t9 = mpu((0.0, 0.0, -G), cfg=cfg9)[3]
    assert t9 / 333.87 + 21.0 == pytest.approx(25.0, abs=0.01)
    with pytest.raises(ValueError):
        ImuConfig(model="bmi088")


def test_ak8963_axes_little_endian_and_st2() -> None:
    b = (24.0, -3.0, 41.57)  # body FRD, uT
    raw = ak8963_registers(b, IDEAL.mag, [0.0] * 3)
    hx, hy, hz, st2 = struct.unpack("<3hB", raw)
    assert (hx, hy, hz) == (round(3.0 / 0.15), round(24.0 / 0.15), round(41.57 / 0.15))
    assert raw[0] | (raw[1] << 8) == hx & 0xFFFF  # low byte first
    assert st2 == 0x10


def test_ak8963_raw_is_before_asa_and_includes_iron() -> None:
    cfg = MagConfig(hard_iron_ut=(5.0, -2.0, 1.0),
                    soft_iron=((1.1, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 0.9)),
                    noise_ut=0.0)
    assert cfg.asa == (0xB0, 0xB4, 0xA8)
    hx, hy, hz, _ = struct.unpack("<3hB", ak8963_registers((24.0, 0.0, 40.0), cfg, [0.0] * 3))
    # The firmware applies adj = raw * ASA factor, then removes the iron: that is the field.
    adj = [r * asa_factor(a) * 0.15 for r, a in zip((hx, hy, hz), cfg.asa, strict=True)]
    assert adj[0] == pytest.approx(5.0, abs=0.2)
    assert adj[1] == pytest.approx(24.0 - 2.0, abs=0.2)
    assert adj[2] == pytest.approx(0.9 * 40.0 + 1.0, abs=0.2)


def test_heading_east_rotates_field_in_body() -> None:
    p = plant()
    p.set_state(euler=(0.0, 0.0, math.pi / 2))
    bx, by, bz = p.magnetic_field_body()
    assert bx == pytest.approx(0.0, abs=1e-9) and by == pytest.approx(-24.0)
    assert bz == pytest.approx(48.0 * math.sin(math.radians(60.0)))
    hx, hy, _, _ = struct.unpack("<3hB", p.sensor_bytes()[1])
    assert hx == 160 and hy == 0  # x_m = -y_b


def test_adc_counts_clamp_and_round() -> None:
    cfg = AdcConfig(noise_counts=0.0)
    assert adc_counts(12.6, cfg, 0.0) == round(12.6 / 0.0163)
    assert adc_counts(20.0, cfg, 0.0) == 1023
    assert adc_counts(-1.0, cfg, 0.0) == 0
