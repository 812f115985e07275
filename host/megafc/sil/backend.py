"""SIL backend: the native firmware build behind the runner's FirmwareBackend interface."""

from __future__ import annotations

from collections.abc import Sequence

from megafc._fc import lib
from megafc.scenario.backend import FaultUnsupported, FcSample
from megafc.sil.chips import MPU_ADDR
from megafc.sil.native import Firmware
from megafc.sil.rc import RcEncoder

_ARMED = lib.ARM_ARMED
_new_tuple = tuple.__new__


class SilBackend:
    name = "sil"
    imu_faults = frozenset({"absent", "present", "nack_once"})

    def __init__(self) -> None:
        self.fw: Firmware | None = None

    def boot(self, imu: str, asa: Sequence[int]) -> None:
        self.rc = RcEncoder()  # the receiver: stick widths -> pin-change edges
        self.fw = Firmware(imu=imu, asa=asa, erase_eeprom=True)
        self.fw.boot(0)
        self._state = self.fw.state

    def _firmware(self) -> Firmware:
        if self.fw is None:
            raise RuntimeError("backend not booted")
        return self.fw

    def level_calibrate(self) -> None:
        fw = self._firmware()
        if not lib.fc_level_calibrate(fw.now_us):
            raise RuntimeError("firmware refused the level calibration")

    def set_param(self, name: str, value: float) -> None:
        self._firmware().set_param(name, value)

    def param(self, name: str) -> float:
        return self._firmware().param(name)

    def tick(self, now_us: int, mpu: bytes, mag: bytes | None, adc: int,
             sticks: Sequence[float]) -> tuple[int, int, int, int]:
        # The runner's hot path (250 calls per simulated second): the Firmware wrapper's own
        # methods, inlined.
        fw = self._firmware()
        fw.set_imu_bytes(mpu)
        if mag is not None:
            fw.set_mag_bytes(mag)
        hal = fw.hal
        hal.adc = adc
        rc = self.rc
        rc.set(sticks)
        edge = lib.fc_sim_rc_edge
        for levels, stamp in rc.edges_until(now_us):
            edge(levels, stamp)
        fw.now_us = now_us
        t = now_us & 0xFFFFFFFF
        hal.now_us = t
        lib.loop_tick(t)
        e = hal.esc_us
        return (e[0], e[1], e[2], e[3])

    def sample(self) -> FcSample:
        s = self._state
        att, sp = s.att, s.sp
        # tuple.__new__ skips the NamedTuple constructor's argument handling (3x faster).
        return _new_tuple(FcSample, (att.roll, att.pitch, att.yaw, sp.roll, sp.pitch,
                                     sp.yaw_rate, s.arm.state == _ARMED, s.bat.volts,
                                     s.fs.phase, s.mode, s.sensors_health))

    # ---- fault injection ----
    def rc_signal(self, on: bool) -> None:
        self.rc.enabled = on

    def imu_fault(self, kind: str) -> None:
        fw = self._firmware()
        if kind == "nack_once":
            fw.i2c_fault(MPU_ADDR, "nack", after=0, count=1)
        elif kind in ("absent", "present"):
            fw.i2c_fault(MPU_ADDR, kind)
        else:
            raise FaultUnsupported(f"IMU fault {kind!r}")

    def uart_rx(self, data: bytes) -> int:
        """Bytes to the firmware's serial port (the caller paces them like the line)."""
        return self._firmware().uart_rx(data)

    def uart_tx(self, max_bytes: int) -> bytes:
        return self._firmware().uart_tx(max_bytes)

    def loop_overruns(self) -> int:
        return int(self._state.overruns)

    def close(self) -> None:
        self.fw = None
