"""The parameter protocol client every host tool uses: download, read, set (read back, retried
on silence), EEPROM save.

The board answers every PARAM_SET with the value in force, refused or not, and a refused or
unknown request also with PARAM_ERROR (common.xml, MAV_PARAM_ERROR codes): the code decides
here, the board's STATUSTEXT is the reason shown to a human. A board without PARAM_ERROR is
still understood (the value read back decides, the vehicle's own table tells an unknown name).
"""

from __future__ import annotations

import math
import struct
import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from pymavlink import mavutil

from megafc.link.connection import Connection, result_name

_M = mavutil.mavlink
MAV_PARAM_TYPE_REAL32 = _M.MAV_PARAM_TYPE_REAL32


def param_error_name(code: int) -> str:
    """A MAV_PARAM_ERROR code by its pymavlink name, without the prefix."""
    e = _M.enums["MAV_PARAM_ERROR"].get(code)
    return e.name.removeprefix("MAV_PARAM_ERROR_") if e is not None else str(code)


class ParamError(RuntimeError):
    """A refused or failed parameter operation; `error` is the board's MAV_PARAM_ERROR code when
    it sent one."""

    def __init__(self, message: str, error: int | None = None) -> None:
        super().__init__(message)
        self.error = error


@dataclass
class Param:
    name: str
    value: float
    type: int
    index: int

    @property
    def is_int(self) -> bool:
        return self.type != MAV_PARAM_TYPE_REAL32

    def text(self) -> str:
        return format_value(self.value, self.is_int)


def f32(x: float) -> float:
    """The value as it travels: a 32-bit float."""
    return float(struct.unpack("<f", struct.pack("<f", x))[0])


def same_on_board(a_value: float, b_value: float) -> bool:
    """Equal as the board stores them: 32-bit floats within two units in the last place (a
    file written with 8 or 9 digits, 0.015000999 for 0.015001, lands on a neighbour)."""
    if math.isnan(a_value) or math.isnan(b_value):
        return math.isnan(a_value) and math.isnan(b_value)
    x, y = f32(a_value), f32(b_value)
    if x == y:
        return True
    ulp = float(np.spacing(np.float32(max(abs(x), abs(y)))))
    return abs(x - y) <= 2.0 * ulp


def format_value(v: float, is_int: bool = False) -> str:
    """The shortest text that reads back as the same 32-bit float."""
    if math.isfinite(v) and v == int(v) and (is_int or abs(v) < 1e7):
        return str(int(v))
    for digits in range(6, 10):
        text = f"{v:.{digits}g}"
        if f32(float(text)) == f32(v):
            return text
    return repr(v)


def _about(text: str, name: str) -> bool:
    """A firmware text naming this parameter: shown to the user as the reason of a refusal
    (whether a set was refused is decided by the value read back, never by the text)."""
    return text.startswith((name + "=", name + ":"))


class ParamClient:
    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self.params: dict[str, Param] = {}
        self.count = 0
        self.texts: list[str] = []
        self.errors: dict[str, int] = {}  # PARAM_ERROR codes by name since the last request

    def _take(self, m: Any) -> Param | None:
        t = m.get_type()
        if t == "STATUSTEXT":
            self.texts.append(m.text)
            return None
        if m.get_srcSystem() != self.conn.target_system:
            return None
        if t == "PARAM_ERROR":
            self.errors[m.param_id] = int(m.error)
            return None
        if t != "PARAM_VALUE":
            return None
        p = Param(m.param_id, float(m.param_value), int(m.param_type), int(m.param_index))
        self.params[p.name] = p
        self.count = int(m.param_count)
        return p

    def fetch_all(self, timeout: float = 20.0, progress: bool = False) -> dict[str, Param]:
        c = self.conn
        by_index: dict[int, Param] = {}
        c.send(c.mav.param_request_list_encode(c.target_system, c.target_component))
        t0 = time.monotonic()
        end = t0 + timeout
        last_new = t0
        while time.monotonic() < end:
            m = c.recv(timeout=0.1)
            p = self._take(m) if m is not None else None
            if p is not None and p.index not in by_index:
                by_index[p.index] = p
                last_new = time.monotonic()
                if progress and sys.stderr.isatty():
                    print(f"\rparams {len(by_index)}/{self.count}", end="", file=sys.stderr)
            if self.count and len(by_index) >= self.count:
                break
            if time.monotonic() - last_new > 0.5:
                # the rest went missing: ask for each by index (a few at a time)
                missing = [i for i in range(self.count or 1) if i not in by_index]
                if not self.count:
                    c.send(c.mav.param_request_list_encode(c.target_system, c.target_component))
                for i in missing[:8]:
                    c.send(c.mav.param_request_read_encode(c.target_system, c.target_component,
                                                           b"", i))
                last_new = time.monotonic()
        if progress and sys.stderr.isatty():
            print(file=sys.stderr)
        if not self.count or len(by_index) < self.count:
            raise ParamError(f"parameter download incomplete: {len(by_index)}/{self.count}")
        self.elapsed = time.monotonic() - t0
        return {p.name: p for p in sorted(by_index.values(), key=lambda q: q.index)}

    # An answer either arrives within a few tens of ms or was lost on the link (a damaged frame
    # makes the parser discard up to a whole frame length after it): many short tries beat a
    # few long ones.
    RETRIES, WAIT = 8, 0.4

    def get(self, name: str, retries: int = RETRIES, wait: float = WAIT) -> Param:
        c = self.conn
        name = name.upper()
        for attempt in range(retries):
            self.texts.clear()
            self.errors.clear()
            c.send(c.mav.param_request_read_encode(c.target_system, c.target_component,
                                                   name.encode(), -1))
            end = time.monotonic() + wait
            while time.monotonic() < end:
                m = c.recv(timeout=0.1)
                p = self._take(m) if m is not None else None
                if p is not None and p.name == name:
                    return p
                if self.errors.get(name) == _M.MAV_PARAM_ERROR_DOES_NOT_EXIST:
                    raise ParamError(f"{name}: no such parameter on the vehicle",
                                     _M.MAV_PARAM_ERROR_DOES_NOT_EXIST)
            if attempt == 1:  # a board without PARAM_ERROR: its table tells
                self._check_exists(name)
        raise ParamError(f"{name}: no answer after {retries} tries")

    def _check_exists(self, name: str) -> None:
        """No answer to a name: the vehicle's own table (count and names, from the parameter
        protocol) tells an unknown name from a lossy link."""
        try:
            table = self.fetch_all(timeout=5.0)
        except ParamError:
            return  # the link is the problem: keep trying
        if name not in table:
            raise ParamError(f"{name}: no such parameter on the vehicle",
                             _M.MAV_PARAM_ERROR_DOES_NOT_EXIST)

    def set(self, name: str, value: float, retries: int = RETRIES, wait: float = WAIT) -> Param:
        """Sets and reads back; a refusal raises ParamError with the board's PARAM_ERROR code
        and its reason in words (the STATUSTEXT about this parameter)."""
        c = self.conn
        name = name.upper()
        known = self.params.get(name)
        if known is None:
            # The board refuses a set that names another type than the parameter's own: learn
            # it first (one read; an unknown name raises here, found in the vehicle's table).
            known = self.get(name, retries=retries, wait=wait)
        ptype = known.type
        for _ in range(retries):
            self.texts.clear()
            self.errors.clear()
            c.send(c.mav.param_set_encode(c.target_system, c.target_component, name.encode(),
                                          float(value), ptype))
            end = time.monotonic() + wait
            got: Param | None = None
            while time.monotonic() < end:
                m = c.recv(timeout=0.1)
                p = self._take(m) if m is not None else None
                if p is not None and p.name == name:
                    got = p
                    end = min(end, time.monotonic() + 0.2)  # PARAM_ERROR and text follow closely
                elif got is None and name in self.errors:
                    break  # an unknown name: no PARAM_VALUE comes
            code = self.errors.get(name)
            if got is None and code is None:
                continue
            if got is not None and same_on_board(got.value, value):
                return got
            reason = [t for t in self.texts if _about(t, name)]
            kept = f": the vehicle kept {got.text()}" if got is not None else ""
            what = f" ({param_error_name(code)})" if code is not None else ""
            why = reason[0] if reason else f"{name} refused{what}{kept}"
            raise ParamError(why, code)
        raise ParamError(f"{name}: no answer after {retries} tries")

    def save_eeprom(self) -> tuple[bool, str]:
        ack, texts = self.conn.command_long(_M.MAV_CMD_PREFLIGHT_STORAGE, 1)
        if ack is not None and ack.result == _M.MAV_RESULT_TEMPORARILY_REJECTED:
            # The board writes its EEPROM at most once per 2 s (endurance): wait and ask again.
            time.sleep(2.2)
            ack, texts = self.conn.command_long(_M.MAV_CMD_PREFLIGHT_STORAGE, 1)
        if ack is None:
            return False, "no COMMAND_ACK for the EEPROM save"
        ok = ack.result == _M.MAV_RESULT_ACCEPTED
        note = "; ".join(texts) if texts else result_name(ack.result)
        return ok, note


