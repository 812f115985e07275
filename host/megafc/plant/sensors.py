"""Register-level sensor models: MPU6050/MPU9250 accel + gyro + temperature, AK8963, battery ADC.

Inputs are the true body-frame (FRD) quantities; outputs are the bytes the chips would put on
the bus. Axis mappings and scales are the contracts of docs/conventions.md:
MPU axes are FLU (x_s = x_b, y_s = -y_b, z_s = -z_b), AK8963 axes are x_m = y_s, y_m = x_s,
z_m = -z_s, i.e. (x_m, y_m, z_m) = (-y_b, x_b, z_b).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass

from .vehicle import GRAVITY

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]

ACCEL_LSB_PER_G = 4096.0  # +-8 g
GYRO_LSB_PER_DPS = 65.5  # +-500 deg/s
MAG_UT_PER_LSB = 0.15  # AK8963 16-bit output
MAG_LIMIT = 32760  # AK8963 16-bit data range is -32760..32760
MAG_OVERFLOW_UT = 4912.0  # HOFL when |X| + |Y| + |Z| exceeds this (datasheet)
ST2_BITM = 0x10  # 16-bit output
ST2_HOFL = 0x08
RAD_TO_DEG = 180.0 / math.pi

_MPU_TEMP = {"mpu6050": (340.0, 36.53), "mpu9250": (333.87, 21.0)}  # LSB/degC, offset degC


@dataclass(frozen=True)
class ImuConfig:
    model: str = "mpu6050"  # "mpu6050" or "mpu9250": only the temperature formula differs
    accel_bias_g: Vec3 = (0.015, -0.010, 0.020)  # sensor axes; MPU6050 zero-g spec is +-50 mg
    gyro_bias_dps: Vec3 = (0.6, -0.4, 0.3)  # sensor axes; spec +-20 dps, calibrated units ~1
    accel_noise_g: float = 0.004  # 400 ug/sqrt(Hz) over the ~100 Hz output band
    gyro_noise_dps: float = 0.05  # 0.005 dps/sqrt(Hz) over ~100 Hz
    temperature_c: float = 28.0
    temp_noise_c: float = 0.05

    def __post_init__(self) -> None:
        if self.model not in _MPU_TEMP:
            raise ValueError(f"IMU model must be one of {sorted(_MPU_TEMP)}, got {self.model!r}")


@dataclass(frozen=True)
class MagConfig:
    field_ut: float = 48.0  # total Earth field
    inclination_deg: float = 60.0  # dip below horizontal (northern mid-latitudes)
    declination_deg: float = 0.0  # east of true north
    hard_iron_ut: Vec3 = (12.0, -8.0, 5.0)  # AK8963 axes, added after soft iron
    soft_iron: Mat3 = ((1.05, 0.02, 0.0), (0.02, 0.97, 0.01), (0.0, 0.01, 1.0))  # AK8963 axes
    noise_ut: float = 0.3
    asa: tuple[int, int, int] = (0xB0, 0xB4, 0xA8)  # fuse ROM sensitivity adjustment

    def __post_init__(self) -> None:
        if not all(0 <= a <= 255 for a in self.asa):
            raise ValueError("ASA values are bytes (0..255)")


@dataclass(frozen=True)
class AdcConfig:
    scale: float = 0.0163  # V per count (BAT_SCALE, conventions.md)
    noise_counts: float = 0.5


@dataclass(frozen=True)
class SensorConfig:
    imu: ImuConfig = ImuConfig()
    mag: MagConfig = MagConfig()
    adc: AdcConfig = AdcConfig()

    @classmethod
    def ideal(cls) -> SensorConfig:
        """No bias, noise or iron distortion; ASA 128 (factor 1). Scales and quantisation stay."""
        return cls(
            imu=ImuConfig(accel_bias_g=(0.0, 0.0, 0.0), gyro_bias_dps=(0.0, 0.0, 0.0),
                          accel_noise_g=0.0, gyro_noise_dps=0.0, temp_noise_c=0.0),
            mag=MagConfig(hard_iron_ut=(0.0, 0.0, 0.0),
                          soft_iron=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
                          noise_ut=0.0, asa=(128, 128, 128)),
            adc=AdcConfig(noise_counts=0.0),
        )


def body_to_imu(v: Sequence[float]) -> Vec3:
    """FRD body vector in the MPU's FLU axes."""
    return (v[0], -v[1], -v[2])


def body_to_mag(v: Sequence[float]) -> Vec3:
    """FRD body vector in the AK8963's axes."""
    return (-v[1], v[0], v[2])


def saturate16(x: float, lo: int = -32768, hi: int = 32767) -> int:
    """Round to the nearest count and clip to the register range."""
    if x != x:  # NaN would make round() raise; a broken sensor reads full scale
        return hi
    n = round(x)
    return lo if n < lo else hi if n > hi else n


def asa_factor(asa: int) -> float:
    """Datasheet sensitivity adjustment: adj = raw * ((ASA - 128) / 256 + 1)."""
    return (asa - 128) / 256.0 + 1.0


def temperature_raw(temp_c: float, model: str) -> int:
    lsb, offset = _MPU_TEMP[model]
    return saturate16((temp_c - offset) * lsb)


def mpu_registers(specific_force: Sequence[float], rates: Sequence[float], cfg: ImuConfig,
                  noise: Sequence[float]) -> bytes:
    """The 14 bytes of 0x3B..0x48: ACCEL_X/Y/Z, TEMP, GYRO_X/Y/Z, each big-endian int16.

    ``specific_force`` is body-frame a - g [m/s^2] (level at rest: (0, 0, -g)), ``rates`` body
    p, q, r [rad/s], ``noise`` 7 standard normal samples (accel xyz, temp, gyro xyz).
    """
    fx, fy, fz = body_to_imu(specific_force)
    wx, wy, wz = body_to_imu(rates)
    ab, gb = cfg.accel_bias_g, cfg.gyro_bias_dps
    an, gn = cfg.accel_noise_g, cfg.gyro_noise_dps
    k = ACCEL_LSB_PER_G / GRAVITY
    ka = ACCEL_LSB_PER_G
    kg = GYRO_LSB_PER_DPS
    kr = GYRO_LSB_PER_DPS * RAD_TO_DEG
    return struct.pack(
        ">7h",
        saturate16(fx * k + (ab[0] + an * noise[0]) * ka),
        saturate16(fy * k + (ab[1] + an * noise[1]) * ka),
        saturate16(fz * k + (ab[2] + an * noise[2]) * ka),
        temperature_raw(cfg.temperature_c + cfg.temp_noise_c * noise[3], cfg.model),
        saturate16(wx * kr + (gb[0] + gn * noise[4]) * kg),
        saturate16(wy * kr + (gb[1] + gn * noise[5]) * kg),
        saturate16(wz * kr + (gb[2] + gn * noise[6]) * kg),
    )


def earth_field_ned(cfg: MagConfig) -> Vec3:
    """Earth's field [uT] in NED from total strength, inclination (down) and declination."""
    inc = math.radians(cfg.inclination_deg)
    dec = math.radians(cfg.declination_deg)
    horizontal = cfg.field_ut * math.cos(inc)
    return (horizontal * math.cos(dec), horizontal * math.sin(dec), cfg.field_ut * math.sin(inc))


def mag_sensed(field_body: Sequence[float], cfg: MagConfig) -> Vec3:
    """Field the AK8963 senses [uT, its axes]: soft iron S, then hard iron h: S b + h."""
    bx, by, bz = -field_body[1], field_body[0], field_body[2]  # body_to_mag, inlined
    (s00, s01, s02), (s10, s11, s12), (s20, s21, s22) = cfg.soft_iron
    hx, hy, hz = cfg.hard_iron_ut
    return (s00 * bx + s01 * by + s02 * bz + hx,
            s10 * bx + s11 * by + s12 * bz + hy,
            s20 * bx + s21 * by + s22 * bz + hz)


def ak8963_registers(field_body: Sequence[float], cfg: MagConfig, noise: Sequence[float]
                     ) -> bytes:
    """The 7 bytes of 0x03..0x09: HXL, HXH, HYL, HYH, HZL, HZH (little-endian int16), ST2.

    The chip's raw output is before the firmware's ASA correction, so the sensed field is
    divided by the ASA factor here (adj = raw * factor must give back the field).
    """
    sx, sy, sz = mag_sensed(field_body, cfg)
    n, asa = cfg.noise_ut, cfg.asa
    st2 = ST2_BITM
    if abs(sx) + abs(sy) + abs(sz) >= MAG_OVERFLOW_UT:
        st2 |= ST2_HOFL
    return struct.pack(
        "<3hB",
        saturate16((sx + n * noise[0]) / (MAG_UT_PER_LSB * asa_factor(asa[0])),
                   -MAG_LIMIT, MAG_LIMIT),
        saturate16((sy + n * noise[1]) / (MAG_UT_PER_LSB * asa_factor(asa[1])),
                   -MAG_LIMIT, MAG_LIMIT),
        saturate16((sz + n * noise[2]) / (MAG_UT_PER_LSB * asa_factor(asa[2])),
                   -MAG_LIMIT, MAG_LIMIT),
        st2,
    )


def adc_counts(voltage: float, cfg: AdcConfig, noise: float) -> int:
    """10-bit battery ADC reading through the divider: round(V / scale) in 0..1023."""
    return saturate16(voltage / cfg.scale + cfg.noise_counts * noise, 0, 1023)
