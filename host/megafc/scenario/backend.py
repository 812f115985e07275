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
    fs_phase: int  # receiver/battery failsafe phase (fs_phase_t; 0 = idle)
    mode: int  # fc_mode_t: 0 stabilize, 1 offboard
    health: int  # sensors_health bits (MAV_SYS_STATUS_SENSOR meaning)


class FaultUnsupported(RuntimeError):
    """The backend cannot inject this fault (e.g. bus errors mid-transfer in simavr)."""


class FirmwareBackend(Protocol):
    name: str  # "sil" | "hil"
    imu_faults: frozenset[str]  # the imu_fault kinds this backend can inject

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

    # ---- fault injection (scenario/faults.py); a backend that cannot do one raises
    # FaultUnsupported ----
    def rc_signal(self, on: bool) -> None:
        """Receiver on (pulses every frame) or off (no pulses at all: a dead receiver)."""

    def imu_fault(self, kind: str) -> None:
        """The MPU on the bus: 'absent' (stops answering: NACK), 'present', or 'nack_once'
        (the next transfer fails after the address)."""

    def uart_rx(self, data: bytes) -> int:
        """Bytes to the firmware's serial port now (the caller paces them like the line);
        returns how many were taken."""

    def uart_tx(self, max_bytes: int) -> bytes:
        """At most max_bytes of what the firmware sent."""
