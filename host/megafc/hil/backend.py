"""HIL backend: the real AVR image in simavr (sim_hil) behind the runner's backend interface.

Each runner tick writes the plant's sensor registers into the harness's virtual MPU, sets the
battery voltage and the receiver widths, and runs exactly 64,000 AVR cycles (one 4 ms frame);
the ESC pulses come back as the harness measured them on the pins. Parameters and the level
calibration go in the way a ground station sends them: MAVLink frames on the serial port.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

from pymavlink.dialects.v20 import common as mavlink2

from megafc.hil import harness
from megafc.scenario.backend import FaultUnsupported, FcSample
from megafc.sil.chips import AK8963_ADDR, AK_ST1, MPU_ADDR, REG_ACCEL_XOUT_H, ST1_DRDY, imu_chips

ADC_REF_MV = 5000.0
TICK_CYCLES = harness.FRAME_CYCLES
_new_tuple = tuple.__new__


class _Bytes:
    """File-like sink pymavlink packs frames into."""

    def __init__(self) -> None:
        self.data = bytearray()

    def write(self, b: bytes) -> None:
        self.data += b


class HilBackend:
    name = "hil"
    # The harness's vbus device answers its address or not (i2c_dev A7 0|1); bus errors inside
    # a transfer are not modelled at the harness's byte level.
    imu_faults = frozenset({"absent", "present"})

    def __init__(self, twi_fast: bool = False) -> None:
        missing = harness.toolchain_missing()
        if missing:
            raise RuntimeError(f"HIL needs the AVR toolchain and simavr: {missing}")
        harness.build()
        self.twi_fast = twi_fast
        self.h: harness.Hil | None = None
        self._out = _Bytes()
        self._gcs = mavlink2.MAVLink(self._out, srcSystem=255, srcComponent=190)
        self._pending_params: dict[str, float] = {}
        self._defaults = _param_defaults()
        self._rc_on = True
        self._tx = bytearray()  # what the firmware sent since the last uart_tx()

    def _hil(self) -> harness.Hil:
        if self.h is None:
            raise RuntimeError("backend not booted")
        return self.h

    def boot(self, imu: str, asa: Sequence[int]) -> None:
        chips = imu_chips(imu, asa)
        self.close()
        self.h = h = harness.Hil(twi_fast=self.twi_fast)
        for chip in chips:
            h.i2c_dev(chip.addr)
            for reg, value in chip.regs.items():
                h.i2c_set(chip.addr, reg, bytes([value]))
            if chip.gate or chip.clear:
                h.i2c_wire(chip.addr, chip.gate, chip.clear)
        self._has_mag = any(c.addr == AK8963_ADDR for c in chips)
        self._pending_params.clear()
        self._lay = h.layout
        self._sp = h.fc_addr + self._lay["sp"][0]
        # att, bat, arm and fs lie close together in fc_t: one peek reads them all each tick.
        lay = self._lay
        fields = ("att", "bat.volts", "arm.state", "fs.phase")
        start = min(lay[f][0] for f in fields)
        self._blk = h.fc_addr + start
        self._blk_len = max(lay[f][0] + lay[f][1] for f in fields) - start
        self._o_att, self._o_volts, self._o_arm, self._o_fs = (lay[f][0] - start for f in fields)
        self._mode = h.fc_addr + self._lay["mode"][0]
        self._health = h.fc_addr + self._lay["sensors_health"][0]
        self._rc_on = True
        self._tx.clear()

    def _send(self, msg: object) -> None:
        self._out.data += msg.pack(self._gcs)  # type: ignore[attr-defined]

    def level_calibrate(self) -> None:
        self._send(self._gcs.command_long_encode(1, 1, mavlink2.MAV_CMD_PREFLIGHT_CALIBRATION,
                                                 0, 0, 0, 0, 0, 2, 0, 0))

    def set_param(self, name: str, value: float) -> None:
        if name not in self._defaults:
            raise ValueError(f"{name}: unknown parameter")
        from megafc._fc import lib

        idx = list(self._defaults).index(name)  # table order: the same table as the image
        ptype = (mavlink2.MAV_PARAM_TYPE_INT32 if lib.param_type(idx) == lib.PARAM_T_INT
                 else mavlink2.MAV_PARAM_TYPE_REAL32)
        self._send(self._gcs.param_set_encode(1, 1, name.encode(), float(value), ptype))
        self._pending_params[name] = float(value)

    def param(self, name: str) -> float:
        """The value the firmware will fly with: set here, else the table default (the harness
        starts with an erased EEPROM)."""
        if name in self._pending_params:
            return self._pending_params[name]
        return self._defaults[name]

    def tick(self, now_us: int, mpu: bytes, mag: bytes | None, adc: int,
             sticks: Sequence[float]) -> tuple[int, int, int, int]:
        del now_us  # the harness keeps its own clock
        h = self._hil()
        h.i2c_set(MPU_ADDR, REG_ACCEL_XOUT_H, mpu)
        if mag is not None and self._has_mag:
            h.i2c_set(AK8963_ADDR, AK_ST1, bytes([ST1_DRDY]) + mag)  # new sample: DRDY
        h.adc(round(adc * ADC_REF_MV / 1024.0))
        if self._rc_on:
            h.rc(*(round(w) for w in sticks))
        else:
            h.rc(0, 0, 0, 0, 0)  # width 0: the harness sends no pulses
        # Like a ground station after the DTR reset, send nothing until the firmware runs its
        # loop: bytes arriving during start-up (interrupts still off) would be lost.
        if self._out.data and h.fc_uint("ticks") > 0:
            h.uart_rx(bytes(self._out.data))
            self._out.data.clear()
        h.run(TICK_CYCLES)
        self._tx += h.uart_tx()  # kept for uart_tx(); dropped if nobody reads it
        if len(self._tx) > 65536:
            del self._tx[:-4096]
        w, _ = h.esc()
        return (round(w[0]), round(w[1]), round(w[2]), round(w[3]))

    def sample(self) -> FcSample:
        h = self._hil()
        blk = h.peek(self._blk, self._blk_len)
        roll, pitch, yaw = struct.unpack_from("<3f", blk, self._o_att)
        sp_roll, sp_pitch, sp_yaw_rate = struct.unpack("<3f", h.peek(self._sp, 12))
        armed = blk[self._o_arm] == 2  # ARM_ARMED
        (volts,) = struct.unpack_from("<f", blk, self._o_volts)
        mode = h.peek(self._mode, 1)[0]
        health = int.from_bytes(h.peek(self._health, 4), "little")
        return _new_tuple(FcSample, (roll, pitch, yaw, sp_roll, sp_pitch, sp_yaw_rate, armed,
                                     volts, blk[self._o_fs], mode, health))

    # ---- fault injection ----
    def rc_signal(self, on: bool) -> None:
        self._rc_on = on

    def imu_fault(self, kind: str) -> None:
        if kind not in self.imu_faults:
            raise FaultUnsupported(f"IMU fault {kind!r} is not injected in HIL")
        self._hil().i2c_dev(MPU_ADDR, kind == "present")

    def uart_rx(self, data: bytes) -> int:
        """Bytes to the firmware's UART, sent with the next tick (the harness paces them at the
        line's byte time)."""
        self._out.data += data
        return len(data)

    def uart_tx(self, max_bytes: int) -> bytes:
        """What the firmware's UART sent (the emulated line itself paces it)."""
        out = bytes(self._tx[:max_bytes])
        del self._tx[:max_bytes]
        return out

    def loop_overruns(self) -> int:
        return self._hil().fc_uint("overruns")

    def close(self) -> None:
        if self.h is not None:
            self.h.close()
            self.h = None


def _param_defaults() -> dict[str, float]:
    """Names and defaults from the firmware's own table (the native build compiles the same
    param_list.h the AVR image does)."""
    from megafc._fc import lib
    from megafc.sil.native import Firmware

    names = Firmware.param_names_static()
    return {n: float(lib.param_default(i)) for i, n in enumerate(names)}
