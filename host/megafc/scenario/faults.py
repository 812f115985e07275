"""Fault injection for scenarios: what goes wrong, when, and what the firmware did about it.

A fault is scheduled by a `Trigger` (a time, or a condition such as "in the hover phase for 1 s
at 1.5 m") and then acts through the one path that is real for it: the receiver's pulses, the
MPU on the I2C bus, the sensor registers or the battery ADC the plant hands over, the ESC pulses
the plant receives, the plant's battery, or MAVLink frames on the firmware's serial line. The
same faults run on both backends (SIL and HIL) through the backend's injection calls; a backend
that cannot inject one says so (`FaultUnsupported`).

What the firmware made of it is read from the firmware itself: its failsafe phase, arming state,
mode and sensor-health bits (logged every tick) and the STATUSTEXT / COMMAND_ACK / PARAM_VALUE
frames it sends on the line (fault_events.py); fault_report.py turns that into the report's
`faults` list. fault_run.py drives the actions from the runner.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from megafc.link.uart import BaudPacer
from megafc.scenario.gcs import (
    Message,
    Peer,
    TelemetryReader,
    mav,
)

if TYPE_CHECKING:
    from megafc.plant import Quadrotor
    from megafc.scenario.backend import FcSample, FirmwareBackend

HEARTBEAT_PERIOD_S = 1.0
SEVERITY_WARNING = mav.MAV_SEVERITY_WARNING  # this and more severe count as "says so"
END_HOLD_S = 2.0  # a fault run ends this long after the vehicle is disarmed on the ground
POST_CRASH_S = 4.0  # after a plant crash the firmware gets this long to stop the motors

Sticks = tuple[float, ...]
Esc = tuple[int, int, int, int]


@dataclass(frozen=True)
class Trigger:
    """When a fault starts: at an absolute time, or when the pilot has been in `phase` for
    `after_s` and (if `alt_m` is given) the vehicle is within `alt_tol_m` of that altitude."""

    at_s: float | None = None
    phase: str | None = None
    after_s: float = 0.0
    alt_m: float | None = None
    alt_tol_m: float = 0.15

    def due(self, t: float, phase: str, phase_t: float, alt: float) -> bool:
        if self.at_s is not None and t < self.at_s:
            return False
        if self.phase is not None and (phase != self.phase or phase_t < self.after_s):
            return False
        return self.alt_m is None or abs(alt - self.alt_m) <= self.alt_tol_m

    def describe(self) -> str:
        parts = []
        if self.at_s is not None:
            parts.append(f"at {self.at_s:g} s")
        if self.phase is not None:
            parts.append(f"{self.after_s:g} s into {self.phase}")
        if self.alt_m is not None:
            parts.append(f"at {self.alt_m:g} m")
        return ", ".join(parts) or "at start"


@dataclass
class Ctx:
    """What an action may touch."""

    backend: FirmwareBackend
    plant: Quadrotor
    link: Link
    t: float = 0.0
    alt: float = 0.0
    sample: FcSample | None = None


class Link:
    """The serial line in a fault scenario, at 115200 baud both ways: what the ground station
    and other peers send (queued, then as many bytes per tick as the line carries), the
    ground station's 1 Hz heartbeat, and the firmware's telemetry read back."""

    def __init__(self, backend: FirmwareBackend) -> None:
        self.backend = backend
        self.gcs = Peer()
        self.reader = TelemetryReader()
        self._next_hb = 0.0
        self._up, self._down = BaudPacer(), BaudPacer()
        self._pending = bytearray()

    def send(self, data: bytes) -> None:
        self._pending += data

    def tick(self, t: float) -> list[Message]:
        if t >= self._next_hb:
            self._next_hb += HEARTBEAT_PERIOD_S
            self.send(self.gcs.heartbeat())
        if self._pending:
            n = self._up.allow()
            if n:
                taken = self.backend.uart_rx(bytes(self._pending[:n]))
                del self._pending[:taken]
        return self.reader.feed(self.backend.uart_tx(self._down.allow()), t)


class Action:
    """Something scheduled in a scenario. `Fault`s are recorded in the report; other actions
    (an offboard client taking the controls) are part of the scenario's script."""

    name = "action"
    recorded = False
    imu_fault: str | None = None  # the backend's imu_fault kind this needs (checked up front)
    # Kinds of firmware events (see `firmware_events`) that count as this fault detected.
    detects: frozenset[str] = frozenset()

    def __init__(self, trigger: Trigger) -> None:
        self.trigger = trigger
        self.injected_s: float | None = None
        self.inject_alt: float | None = None
        self.notes: list[str] = []

    def inject(self, ctx: Ctx) -> None:
        """Called once when the trigger fires."""

    def tick(self, ctx: Ctx) -> None:
        """Called every tick after injection, after the firmware ran."""

    # Filters on what crosses between plant, pilot and firmware (identity unless overridden).
    def sticks(self, sticks: Sticks) -> Sticks:
        return sticks

    def sensors(self, mpu: bytes, adc: int) -> tuple[bytes, int]:
        return mpu, adc

    def esc(self, esc: Esc) -> Esc:
        return esc

    def outcome(self, ctx: Ctx) -> str:
        return ""


class Fault(Action):
    recorded = True


# ---- the faults ---------------------------------------------------------------------------
class RxLoss(Fault):
    """The receiver dies: no pulses at all from the trigger on."""

    name = "rx-loss"
    detects = frozenset({"failsafe"})

    def inject(self, ctx: Ctx) -> None:
        ctx.backend.rc_signal(False)


class ImuGone(Fault):
    """The MPU stops answering its address (NACK), for good."""

    name = "imu-fail"
    detects = frozenset({"health", "text", "disarmed", "failsafe"})
    imu_fault = "absent"

    def inject(self, ctx: Ctx) -> None:
        ctx.backend.imu_fault("absent")


class ImuIntermittent(Fault):
    """Only one read in `period` succeeds; the others NACK after the address byte."""

    name = "imu-intermittent"
    detects = ImuGone.detects
    imu_fault = "nack_once"

    def __init__(self, trigger: Trigger, period: int = 16) -> None:
        super().__init__(trigger)
        self.period = period
        self._n = 0

    def inject(self, ctx: Ctx) -> None:
        self._arm(ctx)

    def tick(self, ctx: Ctx) -> None:
        self._arm(ctx)

    def _arm(self, ctx: Ctx) -> None:
        # The firmware reads the MPU once per tick; the fault is armed for the next one.
        self._n += 1
        if self._n % self.period:
            ctx.backend.imu_fault("nack_once")


class ImuFrozen(Fault):
    """The MPU answers, but its 14 data bytes stop changing (the last sample, repeated)."""

    name = "imu-frozen"
    detects = ImuGone.detects

    def __init__(self, trigger: Trigger) -> None:
        super().__init__(trigger)
        self._frozen: bytes | None = None

    def sensors(self, mpu: bytes, adc: int) -> tuple[bytes, int]:
        if self._frozen is None:
            self._frozen = mpu
        return self._frozen, adc


class BatteryDrain(Fault):
    """The pack runs down `factor` times faster from the trigger (a tired pack of small
    capacity): its voltage walks through BAT_LOW and BAT_CRIT in flight."""

    name = "low-battery"
    detects = frozenset({"failsafe", "disarmed"})

    def __init__(self, trigger: Trigger, factor: float) -> None:
        super().__init__(trigger)
        self.factor = factor

    def inject(self, ctx: Ctx) -> None:
        ctx.plant.battery.drain_faster(self.factor)


class SenseLead(Fault):
    """The battery sense lead comes off: the ADC reads 0 from the trigger on."""

    name = "sense-lead"
    detects = frozenset({"text", "health"})

    def sensors(self, mpu: bytes, adc: int) -> tuple[bytes, int]:
        return mpu, 0


class StickGlitch(Fault):
    """One receiver frame (20 ms) of the disarm gesture: throttle low, yaw right."""

    name = "stick-glitch"
    detects = frozenset({"disarmed"})
    FRAME_TICKS = 5  # the runner hands the sticks over at the receiver's 20 ms frame rate

    def __init__(self, trigger: Trigger) -> None:
        super().__init__(trigger)
        self._left = 0

    def inject(self, ctx: Ctx) -> None:
        self._left = self.FRAME_TICKS

    def tick(self, ctx: Ctx) -> None:
        if self._left:
            self._left -= 1

    def sticks(self, sticks: Sticks) -> Sticks:
        if self._left:
            return (1500.0, 1500.0, 1000.0, 2000.0, *sticks[4:])
        return sticks


class GcsDisarm(Fault):
    """The ground station sends COMMAND_LONG COMPONENT_ARM_DISARM param1 = 0 without the
    force code (param2 = 0) in flight."""

    name = "gcs-disarm"
    detects = frozenset({"ack", "text", "disarmed"})

    def inject(self, ctx: Ctx) -> None:
        ctx.link.send(ctx.link.gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0))


# Parameter writes a hostile peer tries; each would make the vehicle unflyable or deaf.
PEER_PARAMS = (("RATE_RP_P", 0.0), ("THR_MAX", 1200.0), ("FS_LAND_RATE", 2.0),
               ("MAV_SYSID", 42.0))


class PeerTakeover(Fault):
    """A second system (sysid 77) sends DO_SET_MODE offboard and 20 degree, full-thrust
    attitude setpoints at 25 Hz with its own heartbeat, and PARAM_SETs, for `duration_s`."""

    name = "peer-takeover"
    detects = frozenset({"ack", "text"})
    SYSID = 77

    def __init__(self, trigger: Trigger, duration_s: float = 3.0) -> None:
        super().__init__(trigger)
        self.peer = Peer(sysid=self.SYSID, compid=mav.MAV_COMP_ID_MISSIONPLANNER)
        self.duration_s = duration_s
        self._next_sp = 0.0
        self._next_hb = 0.0
        self.params_before: dict[str, float] = {}

    def inject(self, ctx: Ctx) -> None:
        for name, _ in PEER_PARAMS:
            try:
                self.params_before[name] = ctx.backend.param(name)
            except (KeyError, ValueError):
                self.notes.append(f"{name}: not a parameter of this firmware")
        p = self.peer
        ctx.link.send(p.heartbeat() + p.set_mode_offboard()
                      + b"".join(p.param_set(n, v) for n, v in PEER_PARAMS))
        self._next_sp = self._next_hb = ctx.t

    def tick(self, ctx: Ctx) -> None:
        assert self.injected_s is not None
        if ctx.t - self.injected_s > self.duration_s:
            return
        p = self.peer
        if ctx.t >= self._next_hb:
            self._next_hb += HEARTBEAT_PERIOD_S
            ctx.link.send(p.heartbeat() + p.set_mode_offboard())
        if ctx.t >= self._next_sp:
            self._next_sp += 0.04
            ctx.link.send(p.attitude_target(0.35, 0.0, 0.0, 0.9))

    def outcome(self, ctx: Ctx) -> str:
        changed = [f"{n} {v:g}->{ctx.backend.param(n):g}"
                   for n, v in self.params_before.items() if ctx.backend.param(n) != v]
        return "params changed: " + ", ".join(changed) if changed else "no parameter changed"


class MotorFail(Fault):
    """Motor `index` (0-based) stops: its ESC pulse is cut to 1000 us before the plant."""

    name = "motor-fail"
    detects = frozenset({"disarmed", "text", "failsafe"})

    def __init__(self, trigger: Trigger, index: int = 0) -> None:
        super().__init__(trigger)
        self.index = index

    def esc(self, esc: Esc) -> Esc:
        e = list(esc)
        e[self.index] = 1000
        return (e[0], e[1], e[2], e[3])


class OffboardClient(Action):
    """A companion computer flying the vehicle through the firmware's MAVLink, as the
    ground station (sysid 255): DO_SET_MODE offboard, then level SET_ATTITUDE_TARGET at 25 Hz
    whose thrust holds `alt_m` (its own altitude loop on the true altitude, like the pilot's)."""

    name = "offboard-client"
    KP, KD, KI = 60.0, 70.0, 20.0  # us per m, per m/s, per m*s (the pilot's by-eye gains)

    def __init__(self, trigger: Trigger, alt_m: float) -> None:
        super().__init__(trigger)
        self.alt_m = alt_m
        self.hover_us = 1500.0
        self._integ = 0.0
        self._next_sp = 0.0
        self._next_mode = 0.0

    def inject(self, ctx: Ctx) -> None:
        self.hover_us = ctx.plant.hover_pulse_us()
        self._next_sp = self._next_mode = ctx.t

    def tick(self, ctx: Ctx) -> None:
        if ctx.t >= self._next_mode and (ctx.sample is None or ctx.sample.mode != 1):
            # (re)asks for offboard once a second until the firmware reports it
            self._next_mode = ctx.t + 1.0
            ctx.link.send(ctx.link.gcs.set_mode_offboard())
        if ctx.t < self._next_sp:
            return
        dt = 0.04
        self._next_sp += dt
        err = self.alt_m - ctx.alt
        climb = -ctx.plant.state[5]
        self._integ = max(-300.0, min(300.0, self._integ + self.KI * err * dt))
        us = self.hover_us + self.KP * err - self.KD * climb + self._integ
        thrust = max(0.0, min(1.0, (us - 1000.0) / 1000.0))
        ctx.link.send(ctx.link.gcs.attitude_target(0.0, 0.0, 0.0, thrust))
