"""A scripted pilot: moves the sticks as a person flying by sight would.

The script is a list of segments. In each, the pilot holds the sticks for an attitude or yaw-rate
command and closes the altitude loop by eye (a slow PID on the true altitude, as a person watches
the vehicle), or holds raw stick positions for the arming and disarming gestures.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Segment:
    label: str  # phase name in the log; "hover" and "step_*" phases are scored
    duration: float  # s; for until_ground segments the upper bound
    alt: tuple[float, float] | None = None  # altitude ramp start -> end [m]; None: sticks raw
    roll_deg: float = 0.0  # attitude command (stick deflection as the firmware will read it)
    pitch_deg: float = 0.0
    yaw_dps: float = 0.0
    throttle_us: float = 1000.0  # raw throttle when alt is None
    yaw_us: float = 1500.0  # raw yaw when alt is None (arming gestures)
    until_ground: bool = False  # ends early once the vehicle has rested on the ground 0.5 s
    trim: bool = True  # the pilot keeps re-trimming the throttle (integral action); False:
    # a steady hand that holds the trim found so far and only corrects what it sees


@dataclass(frozen=True)
class StickMap:
    """How the firmware reads the sticks (its parameters), so commands become widths."""

    angle_max_deg: float
    yaw_rate_max_dps: float
    deadband_us: float

    def width(self, fraction: float) -> float:
        f = max(-1.0, min(1.0, fraction))
        if f == 0.0:
            return 1500.0
        span = 500.0 - self.deadband_us
        sign = 1.0 if f > 0 else -1.0
        return 1500.0 + sign * (self.deadband_us + abs(f) * span)


class Pilot:
    """Runs a script; call `sticks` once per firmware tick."""

    # Altitude-by-eye loop: us of throttle per m of error, per m/s of climb, per m*s.
    KP, KD, KI = 60.0, 70.0, 20.0

    def __init__(self, script: list[Segment], sticks: StickMap, hover_guess_us: float) -> None:
        if not script:
            raise ValueError("empty pilot script")
        self.script = script
        self.map = sticks
        self.hover_guess = hover_guess_us
        self._i = 0
        self._seg_start = 0.0
        self._integ = 0.0
        self._ground_time = 0.0
        self.done = False
        self.target = 0.0  # altitude the pilot aims at now [m]
        self._attitude_widths: tuple[float, float, float] | None = None  # of this segment

    @property
    def label(self) -> str:
        return self.script[min(self._i, len(self.script) - 1)].label

    def _advance(self, t: float) -> Segment:
        while self._i < len(self.script):
            seg = self.script[self._i]
            elapsed = t - self._seg_start
            ground_done = seg.until_ground and self._ground_time >= 0.5
            if elapsed < seg.duration and not ground_done:
                return seg
            self._i += 1
            self._seg_start = t
            self._ground_time = 0.0
            self._attitude_widths = None
        self.done = True
        return self.script[-1]

    def sticks(self, t: float, altitude: float, climb_rate: float, on_ground: bool,
               dt: float) -> tuple[float, float, float, float, float]:
        """(roll, pitch, throttle, yaw, aux) widths in us at time t [s]."""
        seg = self._advance(t)
        self._ground_time = self._ground_time + dt if on_ground else 0.0
        m = self.map
        if seg.alt is None:
            self._integ = 0.0
            return (1500.0, 1500.0, seg.throttle_us, seg.yaw_us, 1000.0)
        frac = min(1.0, (t - self._seg_start) / seg.duration) if seg.duration > 0 else 1.0
        target = seg.alt[0] + (seg.alt[1] - seg.alt[0]) * frac
        self.target = target
        err = target - altitude
        if not on_ground and seg.trim:
            self._integ = max(-300.0, min(300.0, self._integ + self.KI * err * dt))
        thr = self.hover_guess + self.KP * err - self.KD * climb_rate + self._integ
        if on_ground and seg.until_ground:
            thr = 1000.0  # touched down: throttle off, as a pilot does
        thr = max(1000.0, min(1900.0, thr))
        if self._attitude_widths is None:  # constant through a segment: computed once
            # Pitch stick forward (wider pulse) commands nose down: a positive pitch (nose up)
            # command needs the stick pulled back.
            self._attitude_widths = (m.width(seg.roll_deg / m.angle_max_deg),
                                     m.width(-seg.pitch_deg / m.angle_max_deg),
                                     m.width(seg.yaw_dps / m.yaw_rate_max_dps))
        roll, pitch, yaw = self._attitude_widths
        return (roll, pitch, thr, yaw, 1000.0)
