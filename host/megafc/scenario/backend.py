"""The one interface a firmware backend offers the runner; SIL and HIL both implement it."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple, Protocol


class FcSample(NamedTuple):
    """What the runner records of the firmware each tick (the firmware's own view); a tuple
    because the runner builds 250 of them per simulated second."""

    roll: float  # rad, estimate
    pitch: float
    yaw: float
    sp_roll: float  # rad, attitude setpoint
    sp_pitch: float
    sp_yaw_rate: float  # rad/s
    armed: bool
    vbat: float  # V, the firmware's filtered reading


class FirmwareBackend(Protocol):
    name: str  # "sil" | "hil"

    def boot(self, imu: str, asa: Sequence[int]) -> None:
        """Reset and start the firmware at time 0 with the given IMU on its bus."""

    def level_calibrate(self) -> None:
        """Ask for the gyro + accelerometer-level calibration (the board sits level)."""

    def set_param(self, name: str, value: float) -> None: ...

    def param(self, name: str) -> float: ...

    def tick(self, now_us: int, mpu: bytes, mag: bytes | None, adc: int,
             sticks: Sequence[float]) -> tuple[int, int, int, int]:
        """Deliver sensors (mag None: no new magnetometer sample), battery ADC counts and the
        receiver's stick widths (roll, pitch, throttle, yaw, aux in us; the backend turns them
        into the pulses its firmware sees), run one 4 ms tick, return the ESC pulses."""

    def sample(self) -> FcSample: ...

    def loop_overruns(self) -> int: ...

    def close(self) -> None: ...
