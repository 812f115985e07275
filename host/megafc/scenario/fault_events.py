"""What the firmware did, as events in time: from the per-tick log (failsafe phase, arming,
mode, health bits) and the frames it sent (STATUSTEXT, COMMAND_ACK, PARAM_VALUE)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from megafc.scenario.faults import SEVERITY_WARNING, Action
from megafc.scenario.gcs import MSG_COMMAND_ACK, MSG_STATUSTEXT, Message


def fs_phase_name(phase: int) -> str:
    """The firmware's own name of a failsafe phase (both builds compile the same table)."""
    from megafc._fc import ffi, lib

    return ffi.string(lib.fs_phase_str(phase)).decode()


@dataclass(frozen=True)
class FwEvent:
    t: float
    kind: str  # failsafe | disarmed | pilot-disarmed | armed | mode | health | text | ack | param
    what: str
    severity: int = 8  # STATUSTEXT severity (8: not a text)


@dataclass
class EventColumns:
    """The log columns the events come from."""

    t: np.ndarray
    fs: np.ndarray
    armed: np.ndarray
    mode: np.ndarray
    health: np.ndarray
    pilot_disarm: np.ndarray  # True where a disarm is the pilot's doing (gesture, landed)


IMU_BITS = 0x03  # gyro | accel
BATTERY_BIT = 0x2000000


def firmware_events(cols: EventColumns, messages: Sequence[Message]) -> list[FwEvent]:
    """The firmware's reactions in time order: changes of failsafe phase, arming state, mode
    and the IMU / battery health bits (from the per-tick log), and the frames it sent."""
    out: list[FwEvent] = []
    t = cols.t
    for name, col in (("fs", cols.fs), ("armed", cols.armed), ("mode", cols.mode),
                      ("health", cols.health)):
        idx = np.nonzero(np.diff(col))[0] + 1
        for i in idx:
            v, prev = int(col[i]), int(col[i - 1])
            if name == "fs":
                out.append(FwEvent(float(t[i]), "failsafe" if v else "failsafe-end",
                                   f"failsafe {fs_phase_name(v)}"))
            elif name == "armed":
                if v:
                    out.append(FwEvent(float(t[i]), "armed", "armed"))
                elif cols.pilot_disarm[i]:
                    out.append(FwEvent(float(t[i]), "pilot-disarmed", "disarmed by the pilot"))
                else:
                    out.append(FwEvent(float(t[i]), "disarmed", "disarmed"))
            elif name == "mode":
                out.append(FwEvent(float(t[i]), "mode", "mode offboard" if v == 1 else
                                   "mode stabilize" if v == 0 else f"mode {v}"))
            else:
                lost = prev & ~v
                back = v & ~prev
                for bits, label in ((IMU_BITS, "IMU"), (BATTERY_BIT, "battery")):
                    if lost & bits:
                        out.append(FwEvent(float(t[i]), "health", f"{label} unhealthy"))
                    elif back & bits:
                        out.append(FwEvent(float(t[i]), "health-back", f"{label} healthy"))
    for m in messages:
        if m.msgid == MSG_STATUSTEXT:
            out.append(FwEvent(m.t, "text", m.describe(), int(m.fields["severity"])))
        elif m.msgid == MSG_COMMAND_ACK:
            out.append(FwEvent(m.t, "ack", m.describe()))
        else:
            out.append(FwEvent(m.t, "param", m.describe()))
    out.sort(key=lambda e: e.t)
    return out


def counts_as_detection(fault: Action, ev: FwEvent) -> bool:
    if ev.kind not in fault.detects:
        return False
    # A text counts when it warns (an informational "Armed" is no detection).
    return ev.kind != "text" or ev.severity <= SEVERITY_WARNING
