"""The vehicle a lab flight flies: plant + firmware in-process (SIL, one lockstep tick per step).

The plant and the firmware are stepped by the one lockstep of `megafc.scenario.lockstep` (the
scenario runner's and the SIL server's); the lab's ground-station link pours its bytes into the
firmware's UART before each tick and reads the answer after it, at the line's rate. What the
sensors said each tick (the MPU and magnetometer registers the firmware read) is kept for the
feedback and estimators that fuse the IMU.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from time import perf_counter

import numpy as np

from megafc.lab.link import LabLink
from megafc.plant import Quadrotor, SensorConfig, get_preset
from megafc.plant.disturbance import DisturbanceConfig
from megafc.plant.sensors import MagConfig
from megafc.scenario.backend import FcSample
from megafc.scenario.lockstep import TICK_US, Lockstep
from megafc.scenario.runner import prepare_backend
from megafc.sil.backend import SilBackend

STICKS = (1500.0, 1500.0, 1000.0, 1500.0)  # receiver present, sticks centred, throttle low
WINDS = ("thesis", "strong", "none")


def wind(name: str, mass: float) -> DisturbanceConfig:
    """Named winds: the plant's default gusts, strong wind (1 N gusts + 0.6 N steady push,
    scaled to the airframe's weight from the thesis's 1 kg), or none."""
    base = DisturbanceConfig()
    if name == "thesis":
        return base
    if name == "strong":
        s = mass / 1.0
        return DisturbanceConfig(gust_sigma_xy=1.0 * s, gust_sigma_z=0.3 * s,
                                 gust_period=base.gust_period, mean_force=(0.6 * s, 0.0, 0.0),
                                 actuator_noise=base.actuator_noise)
    if name == "none":
        return DisturbanceConfig.none()
    raise ValueError(f"unknown wind {name!r} ({', '.join(WINDS)})")


@dataclass(frozen=True)
class RawSensors:
    """The registers the firmware read this tick (mag None when the chip had no new sample)."""

    t: float
    mpu: bytes
    mag: bytes | None


class RecordingSil(SilBackend):
    """The native firmware, keeping what the sensors gave it at the last tick."""

    last: RawSensors | None = None

    def tick(self, now_us: int, mpu: bytes, mag: bytes | None, adc: int,
             sticks: Sequence[float]) -> tuple[int, int, int, int]:
        self.last = RawSensors(now_us * 1e-6, mpu, mag)
        return super().tick(now_us, mpu, mag, adc, sticks)


class LocalVehicle:
    """Plant + native firmware in lockstep; `step()` = one 4 ms tick."""

    backend_name = "sil"

    def __init__(self, preset: str, wind_name: str, seed: int,
                 mag_calibrated: bool = False) -> None:
        self.vehicle = get_preset(preset)
        self.sensor_config = SensorConfig()
        if mag_calibrated:
            # No hard/soft iron: the firmware (whose MAG_* calibration is at its defaults) and
            # the host's estimators see the same calibrated field (megafc lab --estimators).
            m = self.sensor_config.mag
            self.sensor_config = SensorConfig(
                imu=self.sensor_config.imu, adc=self.sensor_config.adc,
                mag=MagConfig(m.field_ut, m.inclination_deg, m.declination_deg,
                              (0.0, 0.0, 0.0), ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                                                (0.0, 0.0, 1.0)), m.noise_ut, m.asa))
        self.plant = Quadrotor(self.vehicle, np.random.default_rng(seed),
                               disturbance=wind(wind_name, self.vehicle.mass),
                               sensors=self.sensor_config)
        self.backend = RecordingSil()
        prepare_backend(self.backend, "mpu9250", self.sensor_config, self.vehicle.frame, {})
        self.link = LabLink(self.backend)
        self.lock = Lockstep(self.plant, self.backend)
        # Wall time inside the lockstep (plant + firmware): the reference the lab's own speed
        # is measured against in the same run (the machine's speed swings, a ratio does not).
        self.lockstep_wall = 0.0

    @property
    def t(self) -> float:
        return self.lock.t_us * 1e-6

    def step(self) -> float:
        self.link.before_tick()
        w0 = perf_counter()
        self.lock.step(_sticks)
        self.lockstep_wall += perf_counter() - w0
        self.link.after_tick()
        return self.t

    def run_until(self, t_end: float) -> None:
        while self.t < t_end - 1e-9:
            self.step()

    @property
    def raw(self) -> RawSensors | None:
        return self.backend.last

    def truth(self) -> Sequence[float]:
        return self.plant.state

    def firmware(self) -> FcSample:
        return self.backend.sample()

    def armed(self) -> bool:
        return bool(self.backend.sample().armed)

    @property
    def on_ground(self) -> bool:
        return bool(self.plant.on_ground)

    @property
    def contact_time(self) -> float | None:
        """Plant time of the last ground contact (a touch may lift off within the tick)."""
        t = self.plant.touchdown_time
        return None if t is None else float(t)

    @property
    def crashed(self) -> bool:
        return bool(self.plant.crashed)

    def param(self, name: str) -> float:
        return float(self.backend.param(name))

    def close(self) -> None:
        pass


def _sticks(_t_us: int) -> tuple[float, float, float, float]:
    return STICKS


def tilt_deg(st: Sequence[float]) -> float:
    return math.degrees(math.acos(max(-1.0, min(1.0, math.cos(st[6]) * math.cos(st[7])))))


TICK_S = TICK_US * 1e-6
