"""A ground station's side of the setup commands: heartbeats while waiting, commands with their
ACK and the STATUSTEXTs around it, one-line results and exit codes.

Motor test and ESC calibration run only while the vehicle hears a ground-station HEARTBEAT
(the firmware stops them 3 s after the last one), so every wait here keeps sending them.
Exit codes of the setup tools: 0 done, 1 the vehicle refused or the procedure failed, 2 a usage
error or no vehicle.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from typing import Any

from pymavlink import mavutil

from megafc.link.connection import Connection, result_name
from megafc.tools.common import open_link

HEARTBEAT_PERIOD_S = 0.5
EXIT_OK, EXIT_REFUSED, EXIT_USAGE = 0, 1, 2
mav = mavutil.mavlink


class Gcs:
    """Wraps a Connection: every receive also keeps the ground-station heartbeat going."""

    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self.texts: list[str] = []
        self.on_text: Callable[[str], None] | None = None
        self._next_hb = 0.0
        self._types: dict[str, int] = {}  # parameter name -> MAV_PARAM_TYPE, as the vehicle says
        self.heartbeat()

    def heartbeat(self) -> None:
        self.conn.send(self.conn.mav.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID,
                                                      0, 0, mav.MAV_STATE_ACTIVE))
        self._next_hb = time.monotonic() + HEARTBEAT_PERIOD_S

    def recv(self, timeout: float = 0.1) -> Any:
        if time.monotonic() >= self._next_hb:
            self.heartbeat()
        m = self.conn.recv(timeout=min(timeout, HEARTBEAT_PERIOD_S))
        if m is not None and m.get_type() == "STATUSTEXT":
            self.texts.append(m.text)
            if self.on_text is not None:
                self.on_text(m.text)
        return m

    def pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.recv(max(0.01, end - time.monotonic()))

    def wait(self, pred: Callable[[Any], bool], timeout: float) -> Any:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.recv(max(0.01, end - time.monotonic()))
            if m is not None and pred(m):
                return m
        return None

    def wait_text(self, starts: tuple[str, ...], timeout: float) -> str | None:
        """The first STATUSTEXT (heard from now on) that starts with one of `starts`."""
        m = self.wait(lambda m: m.get_type() == "STATUSTEXT" and m.text.startswith(starts),
                      timeout)
        return None if m is None else str(m.text)

    def command(self, command: int, *params: float, timeout: float = 2.0,
                retries: int = 2) -> tuple[Any, list[str]]:
        """COMMAND_LONG and its COMMAND_ACK; (ack or None, texts heard meanwhile)."""
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        start = len(self.texts)
        c = self.conn
        for attempt in range(retries + 1):
            c.send(c.mav.command_long_encode(c.target_system, c.target_component, command,
                                             attempt, *p[:7]))
            ack = self.wait(lambda m: m.get_type() == "COMMAND_ACK" and m.command == command,
                            timeout)
            if ack is not None:
                self.pump(0.3)  # the reason (STATUSTEXT) follows the ACK within a tick or two
                return ack, self.texts[start:]
        return None, self.texts[start:]

    def param(self, name: str, timeout: float = 2.0) -> float | None:
        c = self.conn
        for _ in range(3):
            c.send(c.mav.param_request_read_encode(c.target_system, c.target_component,
                                                   name.encode(), -1))
            m = self.wait(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == name,
                          timeout)
            if m is not None:
                self._types[name] = int(m.param_type)
                return float(m.param_value)
        return None

    def set_param(self, name: str, value: float, timeout: float = 2.0) -> float | None:
        """PARAM_SET, returns the value the vehicle holds afterwards (its PARAM_VALUE). The set
        carries the parameter's own type (the firmware refuses a mismatched one), learnt from
        the vehicle by a read first."""
        c = self.conn
        if name not in self._types and self.param(name, timeout) is None:
            return None
        ptype = self._types.get(name, mav.MAV_PARAM_TYPE_REAL32)
        for _ in range(3):
            c.send(c.mav.param_set_encode(c.target_system, c.target_component, name.encode(),
                                          float(value), ptype))
            m = self.wait(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == name,
                          timeout)
            if m is not None:
                return float(m.param_value)
        return None

    def servo_outputs(self, timeout: float = 2.0) -> tuple[int, ...] | None:
        m = self.wait(lambda m: m.get_type() == "SERVO_OUTPUT_RAW", timeout)
        if m is None:
            return None
        return (m.servo1_raw, m.servo2_raw, m.servo3_raw, m.servo4_raw)

    def close(self) -> None:
        self.conn.close()


def open_gcs(args: argparse.Namespace) -> Gcs | None:
    conn = open_link(args)
    return None if conn is None else Gcs(conn)


def refusal(word: str, ack: Any, texts: list[str], as_json: bool,
            extra: dict[str, Any] | None = None) -> int:
    """One line (or JSON) for a refused or unanswered command; exit 1."""
    result = "NO_ACK" if ack is None else result_name(ack.result)
    reason = next((t for t in texts if "refused" in t.lower() or "failed" in t.lower()), None)
    if as_json:
        print(json.dumps({"command": word, "result": result, "reason": reason, **(extra or {})}))
    else:
        line = f"{word}: {result}"
        if reason:
            line += f" ({reason})"
        elif ack is None:
            line += " (no COMMAND_ACK from the vehicle)"
        print(line, file=sys.stderr)
    return EXIT_REFUSED


def usage_error(word: str, msg: str) -> int:
    print(f"{word}: {msg}", file=sys.stderr)
    return EXIT_USAGE


def accepted(ack: Any) -> bool:
    return ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
