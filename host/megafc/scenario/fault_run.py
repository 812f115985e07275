"""Drives a scenario's faults and actions from the runner, tick by tick: triggers, injection,
the filters between plant, pilot and firmware, the serial line, and when the run is over."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from megafc.scenario.backend import FaultUnsupported
from megafc.scenario.faults import END_HOLD_S, POST_CRASH_S, Action, Ctx, Esc, Link, Sticks
from megafc.scenario.gcs import Message

if TYPE_CHECKING:
    from megafc.plant import Quadrotor
    from megafc.scenario.backend import FcSample, FirmwareBackend


class FaultRun:
    """The scenario's actions, driven by the runner once per tick."""

    def __init__(self, actions: Sequence[Action], backend: FirmwareBackend, plant: Quadrotor
                 ) -> None:
        for a in actions:
            if a.imu_fault is not None and a.imu_fault not in backend.imu_faults:
                raise FaultUnsupported(f"{a.name}: IMU fault {a.imu_fault!r} is not injected "
                                       f"by the {backend.name} backend")
        self.actions = list(actions)
        self.pending = list(actions)
        self.active: list[Action] = []
        self.ctx = Ctx(backend, plant, Link(backend))
        self._phase = ""
        self._phase_start = 0.0
        self._ground_since: float | None = None
        self.crash_t: float | None = None
        self.first_inject_s: float | None = None
        self.touchdown: tuple[float, float] | None = None  # (time, speed) after the fault
        self._td_seen: float | None = None

    @property
    def faults(self) -> list[Action]:
        return [a for a in self.actions if a.recorded]

    def sticks(self, sticks: Sticks) -> Sticks:
        for a in self.active:
            sticks = a.sticks(sticks)
        return sticks

    def sensors(self, mpu: bytes, adc: int) -> tuple[bytes, int]:
        for a in self.active:
            mpu, adc = a.sensors(mpu, adc)
        return mpu, adc

    def esc(self, esc: Esc) -> Esc:
        for a in self.active:
            esc = a.esc(esc)
        return esc

    def after_tick(self, t: float, phase: str, alt: float, sample: FcSample) -> None:
        ctx = self.ctx
        ctx.t, ctx.alt, ctx.sample = t, alt, sample
        ctx.link.tick(t)
        if phase != self._phase:
            self._phase, self._phase_start = phase, t
        for a in self.active:
            a.tick(ctx)
        for a in list(self.pending):
            if a.trigger.due(t, phase, t - self._phase_start, alt):
                self.pending.remove(a)
                a.injected_s, a.inject_alt = t, alt
                a.inject(ctx)
                self.active.append(a)
                if a.recorded and self.first_inject_s is None:
                    self.first_inject_s = t
                    self._td_seen = ctx.plant.touchdown_time
        plant = ctx.plant
        if self.first_inject_s is not None and self.touchdown is None and \
                plant.touchdown_time is not None and plant.touchdown_time != self._td_seen:
            self.touchdown = (plant.touchdown_time, float(plant.touchdown_speed or 0.0))
        if plant.crashed and self.crash_t is None:
            self.crash_t = t
        resting = (plant.on_ground or plant.crashed) and not sample.armed
        if resting and self.first_inject_s is not None and not self.pending:
            if self._ground_since is None:
                self._ground_since = t
        else:
            self._ground_since = None

    def finished(self, t: float) -> bool:
        """Every fault happened and the vehicle has rested disarmed for END_HOLD_S, or the
        plant crashed POST_CRASH_S ago."""
        if self._ground_since is not None and t - self._ground_since >= END_HOLD_S:
            return True
        return self.crash_t is not None and t - self.crash_t >= POST_CRASH_S

    @property
    def messages(self) -> list[Message]:
        return self.ctx.link.reader.messages
