"""A ground station wired to the native firmware's UART, at 115200 baud, in lockstep ticks."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from megafc._fc import lib
from megafc.link.uart import BaudPacer
from megafc.sil.native import TICK_US, Firmware
from megafc.sil.rc import RcEncoder

mav = mavlink2


def boot(erase: bool = True, imu: str = "mpu9250") -> Firmware:
    f = Firmware(imu=imu, erase_eeprom=erase)
    f.boot(0)
    return f


class Gcs:
    """Sends MAVLink to the firmware and collects what it answers, tick by tick."""

    def __init__(self, fw: Firmware, baud: int = 115200, sysid: int = 255, compid: int = 190,
                 rc: bool = True):
        self.fw = fw
        self.link = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.link.robust_parsing = True
        self.up = BaudPacer(baud)
        self.down = BaudPacer(baud)
        self.pending = bytearray()
        self.msgs: list[Any] = []
        self.bytes_down = 0
        self.download_s = 0.0  # set by the parameter download tests
        self.tamper: Callable[[bytes], bytes] | None = None
        # A receiver on the pins (sticks centred, throttle low), as on a bench: ground-station
        # arming needs a receiver signal like the stick gesture does. None: no receiver.
        self.rc: RcEncoder | None = RcEncoder() if rc else None

    @property
    def t(self) -> float:
        return self.fw.now_us * 1e-6

    def send(self, msg: Any) -> None:
        self.pending += msg.pack(self.link)

    def send_raw(self, data: bytes) -> None:
        self.pending += data

    def tick(self, n: int = 1) -> None:
        for _ in range(n):
            k = self.up.allow()
            if self.pending and k:
                chunk = bytes(self.pending[:k])
                del self.pending[:k]
                self.fw.uart_rx(chunk)
            if self.rc is not None:
                self.fw.rc_edges(self.rc.edges_until(self.fw.now_us + TICK_US))
            self.fw.tick()
            out = self.fw.uart_tx(self.down.allow())
            if out:
                self.bytes_down += len(out)
                if self.tamper is not None:
                    out = self.tamper(out)
                for m in self.link.parse_buffer(out) or []:
                    m._t = self.t
                    self.msgs.append(m)

    def run(self, seconds: float) -> None:
        self.tick(round(seconds * 1e6 / TICK_US))

    def wait(self, pred: Callable[[Any], bool], timeout: float = 2.0) -> Any:
        """Ticks until a message matching pred arrives (searching only new ones)."""
        start = len(self.msgs)
        end = self.fw.now_us + timeout * 1e6
        while self.fw.now_us < end:
            self.tick()
            for m in self.msgs[start:]:
                if pred(m):
                    return m
            start = len(self.msgs)
        raise TimeoutError("no matching message")

    def wait_type(self, name: str, timeout: float = 2.0, **fields: Any) -> Any:
        def match(m: Any) -> bool:
            return m.get_type() == name and all(getattr(m, k) == v for k, v in fields.items())

        return self.wait(match, timeout)

    def of_type(self, name: str) -> list[Any]:
        return [m for m in self.msgs if m.get_type() == name]

    def command(self, cmd: int, *params: float, timeout: float = 1.0) -> Any:
        p = [*params, 0, 0, 0, 0, 0, 0, 0][:7]
        self.send(self.link.command_long_encode(1, 1, cmd, 0, *p))
        return self.wait_type("COMMAND_ACK", timeout, command=cmd)

    def texts(self) -> list[str]:
        return [m.text for m in self.of_type("STATUSTEXT")]

    def param_set(self, name: str, value: float, ptype: int | None = None) -> None:
        """PARAM_SET with the parameter's own type (INT32 / REAL32) unless ptype is given."""
        if ptype is None:
            ptype = param_mav_type(name)
        self.send(self.link.param_set_encode(1, 1, name.encode(), value, ptype))


def param_mav_type(name: str) -> int:
    """The MAV_PARAM_TYPE the firmware announces for a name (REAL32 for unknown names)."""
    idx = lib.param_find(name.encode())
    if idx >= 0 and lib.param_type(idx) == lib.PARAM_T_INT:
        return mav.MAV_PARAM_TYPE_INT32
    return mav.MAV_PARAM_TYPE_REAL32


def stats() -> Any:
    return lib.mav_stats()
