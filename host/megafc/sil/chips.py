"""The virtual sensor chips on the I2C bus, described once for the SIL and the HIL.

Both backends serve the firmware from the same register-file bus model (firmware/src/sim/
vbus.c): the SIL through cffi, the HIL through the simavr harness's TWI slave. This module
says which devices exist and how they are wired; each backend applies it with its own calls.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

MPU_ADDR = 0x68
AK8963_ADDR = 0x0C
WHOAMI = {"mpu6050": 0x68, "mpu9250": 0x71}
IMUS = (*WHOAMI, "none")
REG_ACCEL_XOUT_H = 0x3B
REG_INT_PIN_CFG = 0x37
REG_WHO_AM_I = 0x75
BYPASS_EN = 0x02
AK_WIA, AK_ST1, AK_HXL, AK_ST2, AK_ASAX = 0x00, 0x02, 0x03, 0x09, 0x10
AK_WIA_VALUE = 0x48
ST1_DRDY = 0x01


@dataclass(frozen=True)
class Chip:
    addr: int
    regs: dict[int, int]  # power-on register values
    # visible only while register gate[1] of device gate[0] has bits gate[2] set
    gate: tuple[int, int, int] | None = None
    # reading register clear[0] clears bits clear[2] of register clear[1]
    clear: tuple[int, int, int] | None = None
    notes: list[str] = field(default_factory=list)


def imu_chips(imu: str, asa: Sequence[int] = (128, 128, 128)) -> list[Chip]:
    """The devices of an MPU6050 or an MPU9250 (whose AK8963 sits behind its bypass switch)."""
    if imu not in IMUS:
        raise ValueError(f"imu must be one of {list(IMUS)}, not {imu!r}")
    if imu == "none":
        return []
    # +1 g on Z (0x1000 at +-8 g) until a plant writes, so a bare board reads level.
    chips = [Chip(MPU_ADDR, {REG_WHO_AM_I: WHOAMI[imu], REG_ACCEL_XOUT_H + 4: 0x10})]
    if imu == "mpu9250":
        regs = {AK_WIA: AK_WIA_VALUE} | {AK_ASAX + i: v for i, v in enumerate(asa)}
        chips.append(Chip(AK8963_ADDR, regs, gate=(MPU_ADDR, REG_INT_PIN_CFG, BYPASS_EN),
                          clear=(AK_ST2, AK_ST1, ST1_DRDY)))
    return chips
