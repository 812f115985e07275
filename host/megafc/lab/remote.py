"""A lab vehicle over a real MAVLink link: `megafc sil --serve`, `megafc hil --serve` (`--connect`).

The flight script is the runner's; only the vehicle differs. Time is the vehicle's: the
`time_boot_ms` of its messages, run forward between them at the rate the server is measured to
run (real time, or its --speedup). The position feedback is the server's simulator truth
(LOCAL_POSITION_NED and ATTITUDE from its simulator component, at the rate it sends them, 10
Hz for megafc's server), fed into the lab's Kalman filter as it arrives (feedback.Remote); the
errors in the report are measured against the same frames, run forward by their velocity to
the moment they are logged. Against a board (a serial port) there is no such truth: the lab
says so and stops.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil

from megafc.lab.link import MASK_ATTITUDE
from megafc.lab.vehicle import TICK_S, RawSensors

SIM_COMPID = 25  # MAV_COMP_ID_USER1: megafc's server sends simulator truth from it
FC_COMPID = 1
TRUTH_WAIT_S = 10.0


class RemoteLink:
    def __init__(self, conn: Any, target: int) -> None:
        self.conn = conn
        self.target = target
        self.received: list[Any] = []

    def setpoint(self, time_boot_ms: int, q: tuple[float, float, float, float],
                 thrust: float) -> None:
        self.conn.mav.set_attitude_target_send(time_boot_ms, self.target, FC_COMPID,
                                               MASK_ATTITUDE, list(q), 0.0, 0.0, 0.0, thrust)

    def heartbeat(self) -> None:
        m = mavutil.mavlink
        self.conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0,
                                     m.MAV_STATE_ACTIVE)

    def command(self, cmd: int, *params: float) -> None:
        p = [*params, 0, 0, 0, 0, 0, 0, 0][:7]
        self.conn.mav.command_long_send(self.target, FC_COMPID, cmd, 0, *p)

    def ack(self, cmd: int) -> Any | None:
        for m in reversed(self.received):
            if m.get_type() == "COMMAND_ACK" and m.command == cmd:
                return m
        return None

    def texts(self) -> list[str]:
        return [m.text for m in self.received if m.get_type() == "STATUSTEXT"]


class RemoteVehicle:
    backend_name = "remote"

    def __init__(self, url: str, timeout: float = TRUTH_WAIT_S) -> None:
        self.conn = mavutil.mavlink_connection(url, source_system=255, source_component=190,
                                               autoreconnect=False)
        self._t = 0.0
        self._sync: tuple[float, float] | None = None  # (vehicle time, wall) of the newest
        self._first: tuple[float, float] | None = None
        self._speed = 1.0
        self._pos: tuple[float, float, float, float, float, float] | None = None
        self._t_pos = 0.0
        self._att = (0.0, 0.0, 0.0)
        self._fresh = False
        self._armed = False
        self._ever_up = False
        self._contact: float | None = None
        self._params: dict[str, float] = {}
        self.target = 1
        end = time.monotonic() + timeout
        hb = None
        while hb is None and time.monotonic() < end:
            hb = self.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if hb is not None and hb.get_srcComponent() != FC_COMPID:
                hb = None
        if hb is None:
            self.conn.close()
            raise ConnectionError(f"no HEARTBEAT from a vehicle on {url}")
        self.target = hb.get_srcSystem()
        self.link = RemoteLink(self.conn, self.target)
        self.link.heartbeat()
        while self._pos is None and time.monotonic() < end:
            self._pump(block=0.1)
        if self._pos is None:
            self.conn.close()
            raise ConnectionError(f"{url} sends no simulator truth (LOCAL_POSITION_NED from "
                                  f"component {SIM_COMPID}): the lab cannot score a flight "
                                  "without it")
        self._t = self._now()

    # ---- time ----
    def _now(self) -> float:
        if self._sync is None:
            return self._t
        return self._sync[0] + (time.monotonic() - self._sync[1]) * self._speed

    def _stamp(self, t_vehicle: float) -> None:
        wall = time.monotonic()
        if self._first is None:
            self._first = (t_vehicle, wall)
        elif wall - self._first[1] > 1.0:
            self._speed = max(0.05, (t_vehicle - self._first[0]) / (wall - self._first[1]))
        self._sync = (t_vehicle, wall)

    @property
    def t(self) -> float:
        return self._t

    def step(self) -> float:
        target = self._t + TICK_S
        while True:
            self._pump()
            now = self._now()
            if now >= target:
                break
            time.sleep(min(0.002, (target - now) / self._speed))
        self._t = max(now, target)
        return self._t

    def run_until(self, t_end: float) -> None:
        while self._t < t_end - 1e-9:
            self.step()

    # ---- messages ----
    def _pump(self, block: float = 0.0) -> None:
        while True:
            m = self.conn.recv_match(blocking=block > 0, timeout=block or None)
            block = 0.0
            if m is None:
                return
            kind = m.get_type()
            comp = m.get_srcComponent()
            if kind in ("COMMAND_ACK", "STATUSTEXT"):
                self.link.received.append(m)
            elif kind == "HEARTBEAT" and comp == FC_COMPID:
                self._armed = bool(m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            elif kind == "PARAM_VALUE":
                self._params[m.param_id] = float(m.param_value)
            elif kind == "LOCAL_POSITION_NED" and comp == SIM_COMPID:
                t = m.time_boot_ms * 1e-3
                self._stamp(t)
                self._pos = (m.x, m.y, m.z, m.vx, m.vy, m.vz)
                self._t_pos = t
                self._fresh = True
                self._ground_check(t)
            elif kind == "SIMSTATE" and comp == SIM_COMPID:
                self._att = (m.roll, m.pitch, m.yaw)

    def _ground_check(self, t: float) -> None:
        assert self._pos is not None
        alt = -self._pos[2]
        if alt > 0.3:
            self._ever_up = True
        elif self._ever_up and alt < 0.02 and self._contact is None:
            self._contact = t

    # ---- what the runner reads ----
    @property
    def raw(self) -> RawSensors | None:
        return None

    def truth(self) -> Sequence[float]:
        assert self._pos is not None
        x, y, z, vx, vy, vz = self._pos
        dt = max(0.0, self._t - self._t_pos)
        z_now = min(0.0, z + vz * dt)
        return (x + vx * dt, y + vy * dt, z_now, vx, vy, vz, *self._att, 0.0, 0.0, 0.0)

    def truth_frame(self) -> tuple[float, Any, Any] | None:
        if not self._fresh or self._pos is None:
            return None
        self._fresh = False
        return self._t_pos, list(self._pos[0:3]), list(self._att)

    def firmware(self) -> Any:
        return None

    def armed(self) -> bool:
        return self._armed

    @property
    def on_ground(self) -> bool:
        return self._pos is not None and -self._pos[2] < 0.02

    @property
    def contact_time(self) -> float | None:
        return self._contact

    @property
    def crashed(self) -> bool:
        return self._pos is not None and math.cos(self._att[0]) * math.cos(self._att[1]) < 0.17

    def param(self, name: str) -> float:
        for _ in range(5):
            self.conn.mav.param_request_read_send(self.target, FC_COMPID, name.encode(), -1)
            end = time.monotonic() + 1.0
            while time.monotonic() < end:
                self._pump(block=0.1)
                if name in self._params:
                    return self._params[name]
        raise ConnectionError(f"the vehicle does not answer for parameter {name}")

    def close(self) -> None:
        self.conn.close()
