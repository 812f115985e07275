"""HIL backend: the real AVR image in simavr (sim_hil) behind the runner's backend interface.

Each runner tick is one binary exchange with the harness: the plant's sensor registers for the
virtual MPU (and AK8963), the battery voltage, the receiver widths and any serial bytes go in,
exactly 64,000 AVR cycles (one 4 ms frame) run, and the ESC pulses as measured on the pins, the
firmware fields the runner samples and the firmware's serial output come back. Parameters and
the level calibration go in the way a ground station sends them: MAVLink frames on the serial
port; a parameter set waits for the firmware's PARAM_VALUE and raises when it was refused, as
the SIL does. Field offsets, types and enum values come from the image's own layout export
(build/sim_hil/fc_layout.txt), never from numbers typed here.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from megafc.hil import harness
from megafc.scenario.backend import FaultUnsupported, FcSample
from megafc.sil.chips import AK8963_ADDR, AK_ST1, MPU_ADDR, REG_ACCEL_XOUT_H, ST1_DRDY, imu_chips
from megafc.sil.native import ParamError

ADC_REF_MV = 5000.0
REG_TEMP_OUT_L = 0x42  # MPU6050/9250 TEMP_OUT_L
TICK_CYCLES = harness.FRAME_CYCLES
BOOT_LIMIT_TICKS = 500  # 2 s: the image reaches its loop after ~0.12 s (IMU reset waits)
PARAM_REPLY_TICKS = 100  # 0.4 s for a PARAM_VALUE (the link carries one in ~1 ms)
_new_tuple = tuple.__new__

# What sample() reads each tick, in this order (fields of fc_t, decoded by their C type).
SAMPLE_FIELDS = ("att.roll", "att.pitch", "att.yaw", "sp.roll", "sp.pitch", "sp.yaw_rate",
                 "arm.state", "bat.volts", "fs.phase", "mode", "sensors_health", "ticks",
                 "overruns")
_TICKS, _OVERRUNS = SAMPLE_FIELDS.index("ticks"), SAMPLE_FIELDS.index("overruns")
TX_KEEP = 65536  # serial output kept for uart_tx() when nobody reads it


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

    def __init__(self, twi_fast: bool = False, flash_image: Path | None = None) -> None:
        missing = harness.toolchain_missing()
        if missing:
            raise RuntimeError(f"HIL needs the AVR toolchain and simavr: {missing}")
        harness.build()
        self.twi_fast = twi_fast
        self.flash_image = flash_image  # the code a bootloader programmed (megafc_board)
        self.h: harness.Hil | None = None
        self._out = _Bytes()
        self._gcs = mavlink2.MAVLink(self._out, srcSystem=255,
                                      srcComponent=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        self._rx = mavlink2.MAVLink(None)
        self._rx.robust_parsing = True
        self._params: dict[str, float] = {}
        self._defaults = _param_defaults()
        self._cal_due = False
        self._tx = bytearray()  # firmware serial output not yet taken by uart_tx
        self._rc_on = True
        self._writes: list[tuple[int, int, bytes]] = []
        self._adc_mv: int | None = None
        self._rc: tuple[int, ...] = ()
        self._vals: tuple[Any, ...] = ()
        self.last: harness.TickReply | None = None
        self._flying = False
        self._wall0 = 0.0
        self._cycle0 = 0

    def _hil(self) -> harness.Hil:
        if self.h is None:
            raise RuntimeError("backend not booted")
        return self.h

    def boot(self, imu: str, asa: Sequence[int]) -> None:
        """Starts the image and runs it until its loop ticks (the sensors read level and still
        meanwhile), so parameter sets can be answered before the flight starts."""
        chips = imu_chips(imu, asa)
        self.close()
        self.h = h = harness.Hil(twi_fast=self.twi_fast, flash_image=self.flash_image)
        for chip in chips:
            h.i2c_dev(chip.addr)
            for reg, value in chip.regs.items():
                h.i2c_set(chip.addr, reg, bytes([value]))
            if chip.gate or chip.clear:
                h.i2c_wire(chip.addr, chip.gate, chip.clear)
        self._has_mag = any(c.addr == AK8963_ADDR for c in chips)
        # Until the flight's first tick the registers hold one still sample (boot, parameter
        # sets: ~100 ticks); bit-identical reads are what a frozen chip gives, and the firmware
        # faulted and re-initialised the IMU at 0.4 s of every HIL run. A real still board has
        # noise: the temperature's last bit flips until the plant's samples arrive.
        h.i2c_noise(MPU_ADDR, REG_TEMP_OUT_L)
        self._params.clear()
        self._armed = h.enums["ARM_ARMED"]
        for f in SAMPLE_FIELDS:
            h.watch_field(f)
        self._tx.clear()
        self._rc_on = True
        self._flying = False
        for _ in range(BOOT_LIMIT_TICKS):
            self._step()
            if self._vals[_TICKS] > 0:
                break
        else:
            raise RuntimeError("the AVR image did not reach its loop in 2 s")

    def _step(self) -> harness.TickReply:
        h = self._hil()
        r = h.tick(TICK_CYCLES, self._adc_mv, self._rc, tuple(self._writes),
                   bytes(self._out.data))
        self._out.data.clear()
        self._writes.clear()
        self._vals = h.watched_values(r)
        if r.uart:
            self._tx += r.uart
            if len(self._tx) > TX_KEEP:  # nobody reads it: keep the newest
                del self._tx[:-4096]
        self.last = r
        return r

    def _send(self, msg: Any) -> None:  # a pymavlink message (the package has no types)
        self._out.data += msg.pack(self._gcs)

    def level_calibrate(self) -> None:
        """Sent with the first flight tick: the calibration averages the plant's sensors."""
        self._cal_due = True

    def set_param(self, name: str, value: float) -> None:
        """PARAM_SET, then the firmware's PARAM_VALUE: a refused set raises ParamError (the
        firmware answers a refusal with the value it kept)."""
        if name not in self._defaults:
            raise ParamError(f"{name}: unknown parameter")
        from megafc._fc import lib

        idx = list(self._defaults).index(name)  # table order: the same table as the image
        ptype = (mavlink2.MAV_PARAM_TYPE_INT32 if lib.param_type(idx) == lib.PARAM_T_INT
                 else mavlink2.MAV_PARAM_TYPE_REAL32)
        want = struct.unpack("<f", struct.pack("<f", float(value)))[0]
        self._send(self._gcs.param_set_encode(1, 1, name.encode(), want, ptype))
        why = ""
        for _ in range(PARAM_REPLY_TICKS):
            r = self._step()
            for m in self._rx.parse_buffer(r.uart) or []:
                t = m.get_type()
                if t == "STATUSTEXT":
                    why = m.text
                elif t == "PARAM_VALUE" and m.param_id == name:
                    if m.param_value != want:
                        raise ParamError(f"{name}={value:g} refused by the firmware "
                                         f"({why or 'no reason given'}); it keeps "
                                         f"{m.param_value:g}")
                    self._params[name] = want
                    return
        raise ParamError(f"{name}: no PARAM_VALUE from the firmware in "
                         f"{PARAM_REPLY_TICKS * 4} ms")

    def param(self, name: str) -> float:
        """The value the firmware flies with: set here, else the table default (the harness
        starts with an erased EEPROM)."""
        if name in self._params:
            return self._params[name]
        return self._defaults[name]

    def tick(self, now_us: int, mpu: bytes, mag: bytes | None, adc: int,
             sticks: Sequence[float]) -> tuple[int, int, int, int]:
        del now_us  # the harness keeps its own clock
        if not self._flying:
            self._flying = True
            self._hil().i2c_noise(MPU_ADDR, 0)  # the plant's samples from here on
            self.stats_reset()  # the board figures cover the flight, not the boot
            self._tx.clear()  # the parameter replies of the set-up are not the flight's
        w = self._writes
        w.append((MPU_ADDR, REG_ACCEL_XOUT_H, mpu))
        if mag is not None and self._has_mag:
            w.append((AK8963_ADDR, AK_ST1, bytes([ST1_DRDY]) + mag))  # new sample: DRDY
        self._adc_mv = round(adc * ADC_REF_MV / 1024.0)
        # width 0: the harness sends no pulses (a dead receiver, rc_signal(False))
        self._rc = tuple(round(s) for s in sticks) if self._rc_on else (0, 0, 0, 0, 0)
        if self._cal_due:
            self._cal_due = False
            self._send(self._gcs.command_long_encode(
                1, 1, mavlink2.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 0, 2, 0, 0))
        e = self._step().esc_us
        return (round(e[0]), round(e[1]), round(e[2]), round(e[3]))

    def sample(self) -> FcSample:
        v = self._vals
        return _new_tuple(FcSample, (v[0], v[1], v[2], v[3], v[4], v[5], v[6] == self._armed,
                                     v[7], v[8], v[9], v[10]))

    def loop_overruns(self) -> int:
        return int(self._vals[_OVERRUNS]) if self._vals else 0

    # ---- fault injection (scenario/faults.py) ----
    def rc_signal(self, on: bool) -> None:
        self._rc_on = on

    def imu_fault(self, kind: str) -> None:
        if kind not in self.imu_faults:
            raise FaultUnsupported(f"IMU fault {kind!r} is not injected in HIL")
        self._hil().i2c_dev(MPU_ADDR, kind == "present")

    # ---- the serial link (megafc hil --serve) ----
    def uart_rx(self, data: bytes) -> int:
        """Bytes to the firmware's UART, sent with the next tick (the harness also paces them at
        the line's byte time); all are taken."""
        self._out.data += data
        return len(data)

    def uart_tx(self, max_bytes: int) -> bytes:
        """The whole MAVLink frames the firmware's UART has sent. The emulated UART already
        sends at its real 117.6 kbaud, so max_bytes (the caller's 115200-baud pacing) is not
        applied: cutting frames to it would fall behind the firmware. Whole frames mean a client
        that connects between two calls starts at a frame, as on the SIL server."""
        del max_bytes
        n = _whole_frames(self._tx)
        out = bytes(self._tx[:n])
        del self._tx[:n]
        return out

    # ---- board figures for the report ----
    def stats_reset(self) -> None:
        h = self._hil()
        h.stats_reset()
        self._wall0 = time.perf_counter()
        self._cycle0 = self.last.cycle if self.last else 0

    def board_figures(self) -> dict[str, Any]:
        """Loop cycles, CPU load, free stack, ESC frame jitter and the emulated clock since the
        last stats_reset (boot otherwise), as the harness measured them."""
        h = self._hil()
        st = h.stats()
        ticks = int(st["ticks"])
        mean, worst = float(st["tick_mean"]), int(st["tick_max"])
        awake_mean, awake_max = float(st["awake_mean"]), int(st["awake_max"])
        # between the end of static data and the lowest SP ever seen (RAMEND - stack_sp)
        free_stack = (harness.RAMEND - int(st["stack_sp"])) - h.sym("__heap_start")[0]
        wall = time.perf_counter() - self._wall0
        cycles = int(st["cycle"]) - self._cycle0
        return {
            "loop_cycles": {"mean": round(mean, 1), "max": worst, "ticks": ticks,
                            "budget": harness.FRAME_CYCLES, "overruns": int(st["overruns"])},
            "cpu_load_pct": {"mean": round(100.0 * awake_mean / harness.FRAME_CYCLES, 2),
                             "max": round(100.0 * awake_max / harness.FRAME_CYCLES, 2)},
            "stack_free_min_bytes": free_stack,
            # largest deviation of an ESC frame from 4 ms, rising edge to rising edge
            "esc_period_jitter_us": int(st["esc_dev_max"]) / harness.CYCLES_PER_US,
            # the emulator's speed: AVR cycles per wall-clock second (the board runs 16 MHz)
            "emulated_mhz": round(cycles / wall / 1e6, 2) if wall > 0 else None,
        }

    def close(self) -> None:
        if self.h is not None:
            self.h.close()
            self.h = None


def _whole_frames(buf: bytearray) -> int:
    """Length of the leading run of complete MAVLink frames (v2 0xFD, v1 0xFE; a stray byte
    counts as complete on its own, so garbage never blocks the stream)."""
    i, n = 0, len(buf)
    while i < n:
        stx = buf[i]
        if stx == 0xFD:
            if i + 3 > n:
                break
            size = 12 + buf[i + 1] + (13 if buf[i + 2] & 0x01 else 0)
        elif stx == 0xFE:
            if i + 2 > n:
                break
            size = 8 + buf[i + 1]
        else:
            size = 1
        if i + size > n:
            break
        i += size
    return i


def _param_defaults() -> dict[str, float]:
    """Names and defaults from the firmware's own table (the native build compiles the same
    param_list.h the AVR image does)."""
    from megafc._fc import lib
    from megafc.sil.native import Firmware

    names = Firmware.param_names_static()
    return {n: float(lib.param_default(i)) for i, n in enumerate(names)}
