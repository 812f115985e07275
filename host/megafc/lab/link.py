"""The lab's ground-station side of the firmware's serial link, in simulated time.

The lab controller's setpoints travel as real MAVLink 2 bytes (SET_ATTITUDE_TARGET) into the
firmware's UART at the 115200-baud rate, together with the ground station's HEARTBEAT and its
arm/mode commands; whatever the firmware answers is parsed back. Nothing here touches the
firmware's memory: the flight is what a board on a USB cable would do.
"""

from __future__ import annotations

import os
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import common as mavlink2

from megafc._fc import lib
from megafc.link.uart import BaudPacer

mav = mavlink2
# SET_ATTITUDE_TARGET: body roll/pitch rates ignored, attitude, yaw from the quaternion, throttle.
MASK_ATTITUDE = 0x07
OFFBOARD_MODE: int = lib.FC_MODE_OFFBOARD  # the firmware's custom mode (GUIDED_NOGPS, 20)


class LabLink:
    def __init__(self, backend: Any, sysid: int = 255, compid: int = 190) -> None:
        self.backend = backend
        self.mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.up = BaudPacer()
        self.down = BaudPacer()
        self.pending = bytearray()
        self._received: list[Any] = []
        self._rx = bytearray()  # downlink bytes not parsed yet
        self.dropped_setpoints = 0

    def send(self, msg: Any) -> None:
        self.pending += msg.pack(self.mav)

    def setpoint(self, time_boot_ms: int, q: tuple[float, float, float, float],
                 thrust: float) -> None:
        # Only the newest setpoint matters: one still waiting for the line is replaced, as a
        # controller that outpaces its link should do.
        if len(self.pending) > 120:
            self.dropped_setpoints += 1
            return
        self.send(self.mav.set_attitude_target_encode(time_boot_ms, 1, 1, MASK_ATTITUDE,
                                                      list(q), 0.0, 0.0, 0.0, thrust))

    def heartbeat(self) -> None:
        self.send(self.mav.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0,
                                            mav.MAV_STATE_ACTIVE))

    def command(self, cmd: int, *params: float) -> None:
        p = [*params, 0, 0, 0, 0, 0, 0, 0][:7]
        self.send(self.mav.command_long_encode(1, 1, cmd, 0, *p))

    def before_tick(self) -> None:
        k = self.up.allow()
        if self.pending and k:
            n = self.backend.uart_rx(bytes(self.pending[:k]))
            del self.pending[:n]

    def after_tick(self) -> None:
        # The firmware's telemetry fills most of the line and the flight reads none of it: the
        # bytes are kept and parsed only when an answer is asked for (parsing every tick cost 8 %
        # of a helix flight's time).
        out = self.backend.uart_tx(self.down.allow())
        if out:
            self._rx += out

    @property
    def received(self) -> list[Any]:
        """The COMMAND_ACK and STATUSTEXT messages the firmware has sent so far."""
        if self._rx:
            msgs = self.mav.parse_buffer(bytes(self._rx)) or []
            self._rx.clear()
            self._received.extend(m for m in msgs
                                  if m.get_type() in ("COMMAND_ACK", "STATUSTEXT"))
        return self._received

    def texts(self) -> list[str]:
        return [m.text for m in self.received if m.get_type() == "STATUSTEXT"]

    def ack(self, cmd: int) -> Any | None:
        for m in reversed(self.received):
            if m.get_type() == "COMMAND_ACK" and m.command == cmd:
                return m
        return None
