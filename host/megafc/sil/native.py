"""The native firmware build, as Python sees it: one flight core per process.

The C side keeps its state in globals (exactly as on the board), so `Firmware()` resets and boots
that one instance; a second Firmware replaces the first.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from megafc._fc import ffi, lib
from megafc.sil.chips import AK8963_ADDR, AK_ST1, MPU_ADDR, REG_ACCEL_XOUT_H, imu_chips

TICK_US: int = lib.HAL_TICK_US


class ParamError(ValueError):
    """A parameter set the firmware refused; the message is the firmware's reason."""


class Firmware:
    """Reset, wire the virtual sensors, boot; then tick in lockstep with a plant."""

    def __init__(self, imu: str = "mpu9250", asa: Sequence[int] = (128, 128, 128),
                 erase_eeprom: bool = False, temp_noise: bool = True) -> None:
        chips = imu_chips(imu, asa)  # validates imu
        lib.fc_sim_reset()
        if erase_eeprom:
            lib.fc_sim_eeprom_erase()
        self.hal = lib.fc_sim_hal()
        devs = {}
        for chip in chips:
            d = devs[chip.addr] = lib.vbus_device(chip.addr)
            d.present = True
            for reg, value in chip.regs.items():
                d.regs[reg] = value
            if chip.gate:
                d.gate_addr, d.gate_reg, d.gate_mask = chip.gate
            if chip.clear:
                d.clear_trigger, d.clear_reg, d.clear_mask = chip.clear
        self.mpu: Any = devs.get(MPU_ADDR)
        self.mag: Any = devs.get(AK8963_ADDR)
        self.state = lib.fc_state()
        self.now_us = 0
        self.temp_noise = temp_noise  # tick() only; the scenario backend writes plant bytes
        self._mpu_regs = self.mpu.regs + REG_ACCEL_XOUT_H if self.mpu is not None else None
        self._mag_regs = self.mag.regs + AK_ST1 if self.mag is not None else None

    # ---- lifecycle ----
    def boot(self, now_us: int = 0) -> None:
        self.now_us = now_us
        lib.fc_sim_set_time(now_us & 0xFFFFFFFF)
        lib.loop_init(now_us & 0xFFFFFFFF)

    def tick(self, now_us: int | None = None) -> None:
        if now_us is None:
            now_us = self.now_us + TICK_US
        self.now_us = now_us
        if self.temp_noise and self._mpu_regs is not None:
            # A real MPU's temperature reading carries a count of noise: a bench board whose
            # other bytes stand still must not read as frozen (the firmware's IMU health check).
            self._mpu_regs[7] ^= 1
        t = now_us & 0xFFFFFFFF
        lib.fc_sim_set_time(t)
        lib.loop_tick(t)

    # ---- inputs ----
    def set_imu_bytes(self, data: bytes) -> None:
        """The 14 bytes of ACCEL_XOUT_H..GYRO_ZOUT_L."""
        if self._mpu_regs is not None:
            ffi.memmove(self._mpu_regs, data, 14)

    def set_mag_bytes(self, data: bytes) -> None:
        """HXL..HZH and ST2 (7 bytes); marks a new sample ready (ST1 DRDY)."""
        if self._mag_regs is not None:
            ffi.memmove(self._mag_regs + 1, data, 7)
            self._mag_regs[0] = 1

    def set_adc(self, counts: int) -> None:
        self.hal.adc = max(0, min(1023, int(counts)))

    def rc_edges(self, edges: Sequence[tuple[int, int]]) -> None:
        for levels, stamp in edges:
            lib.fc_sim_rc_edge(levels, stamp)

    def i2c_fault(self, addr: int, kind: str, after: int = 0, count: int = 1) -> None:
        """Inject a bus fault: 'nack' after `after` bytes, or 'timeout', for `count` transfers;
        'absent' removes the device, 'present' brings it back."""
        dev = lib.vbus_device(addr)
        if kind == "absent":
            dev.present = False
        elif kind == "present":
            dev.present = True
        elif kind in ("nack", "timeout"):
            dev.fault = lib.VBUS_FAULT_NACK_DATA if kind == "nack" else lib.VBUS_FAULT_TIMEOUT
            dev.fault_after, dev.fault_count = after, count
        else:
            raise ValueError(f"unknown fault {kind!r}")

    # ---- serial link ----
    def uart_rx(self, data: bytes) -> int:
        return lib.fc_sim_uart_rx_push(data, len(data)) if data else 0

    def uart_tx(self, max_bytes: int = 4096) -> bytes:
        buf = ffi.new("uint8_t[]", max_bytes)
        n = lib.fc_sim_uart_tx_pop(buf, max_bytes)
        return bytes(ffi.buffer(buf, n))

    # ---- outputs ----
    def esc(self) -> tuple[int, int, int, int]:
        e = self.hal.esc_us
        return (e[0], e[1], e[2], e[3])

    @property
    def armed(self) -> bool:
        return bool(lib.arm_is_armed(ffi.addressof(self.state, "arm")))

    def attitude(self) -> tuple[float, float, float]:
        a = self.state.att
        return (a.roll, a.pitch, a.yaw)

    def events(self) -> list[tuple[int, int]]:
        ev = ffi.new("fc_event_t *")
        out = []
        while lib.fc_event_pop(ev):
            out.append((ev.code, ev.arg))
        return out

    # ---- parameters and EEPROM ----
    def param(self, name: str) -> float:
        idx = lib.param_find(name.encode())
        if idx < 0:
            raise KeyError(name)
        return float(lib.param_values[idx])

    def set_param(self, name: str, value: float) -> None:
        idx = lib.param_find(name.encode())
        if idx < 0:
            raise ParamError(f"{name}: unknown parameter")
        r = lib.param_set(idx, value)
        if r != lib.PARAM_OK:
            raise ParamError(f"{name}={value}: {ffi.string(lib.param_result_str(r)).decode()}")

    def param_names(self) -> list[str]:
        return self.param_names_static()

    @staticmethod
    def param_names_static() -> list[str]:
        """The parameter table's names in index order (no firmware instance needed)."""
        buf = ffi.new("char[17]")
        names = []
        for i in range(lib.PARAM_COUNT):
            lib.param_name(i, buf)
            names.append(ffi.string(buf).decode())
        return names

    @property
    def eeprom(self) -> Any:
        """The 4 KB EEPROM as a writable buffer (it survives Firmware() resets, like a board)."""
        return ffi.buffer(lib.fc_sim_eeprom(), lib.HAL_EEPROM_SIZE)
