"""The named scenarios: scripts plus the disturbance and battery set-up they fly in."""

from __future__ import annotations

from dataclasses import dataclass, field

from megafc.plant.disturbance import DisturbanceConfig
from megafc.scenario.faults import Action
from megafc.scenario.pilot import Segment

STEP_DEG = 10.0
STEP_YAW_DPS = 90.0
STEP_HOLD_S = 1.5


def _arm(hold: float = 1.3) -> list[Segment]:
    # The LED stops its fast calibration blink after ~2 s; a pilot waits, then does the
    # chapter-4 gesture: throttle low + yaw left, then yaw back to centre. The firmware wants
    # each gesture held for ARM_HOLD (1 s by default).
    return [
        Segment("wait", 3.0),
        Segment("arm", hold, throttle_us=1000.0, yaw_us=1000.0),
        Segment("arm", 0.6, throttle_us=1000.0, yaw_us=1500.0),
    ]


def _takeoff(alt: float) -> list[Segment]:
    return [Segment("climb", alt / 0.5, alt=(0.0, alt)), Segment("settle", 2.0, alt=(alt, alt))]


def _land(alt: float, hold: float = 1.5) -> list[Segment]:
    return [
        Segment("land", alt / 0.4 + 4.0, alt=(alt, -0.6 - 0.4 * 4.0), until_ground=True),
        Segment("disarm", hold, throttle_us=1000.0, yaw_us=2000.0),
        Segment("disarm", 0.5, throttle_us=1000.0, yaw_us=1500.0),
    ]


def _steps(alt: float) -> list[Segment]:
    segs: list[Segment] = []
    for axis in ("roll", "pitch"):
        for amp in (STEP_DEG, -STEP_DEG):
            roll, pitch = (amp, 0.0) if axis == "roll" else (0.0, amp)
            segs.append(Segment(f"step_{axis}", STEP_HOLD_S, alt=(alt, alt), roll_deg=roll,
                                pitch_deg=pitch))
            segs.append(Segment(f"step_{axis}", STEP_HOLD_S, alt=(alt, alt)))
    for amp in (STEP_YAW_DPS, -STEP_YAW_DPS):
        segs.append(Segment("step_yaw", STEP_HOLD_S, alt=(alt, alt), yaw_dps=amp))
        segs.append(Segment("step_yaw", STEP_HOLD_S, alt=(alt, alt)))
    return segs


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    script: list[Segment]
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    initial_soc: float = 1.0
    actions: list[Action] = field(default_factory=list)  # faults and scripted MAVLink peers
    params_if_known: dict[str, float] = field(default_factory=dict)  # set where they exist
    initial_yaw_deg: float = 0.0  # where the vehicle faces on the ground (true heading)


def build(name: str, duration: float | None = None) -> Scenario:
    """The scenario by name; `duration` stretches its main phase (hover) in seconds."""
    from megafc.scenario import fault_scenarios

    if name in fault_scenarios.NAMES:
        return fault_scenarios.build(name, duration)
    alt = 1.5
    if name == "hover":
        hold = 20.0 if duration is None else duration
        script = [*_arm(), *_takeoff(alt), Segment("hover", hold, alt=(alt, alt)), *_land(alt)]
        return Scenario(name, f"arm, climb to {alt} m, {hold:g} s hover in gusts, land, disarm",
                        script)
    if name == "steps":
        script = [*_arm(), *_takeoff(2.0), *_steps(2.0), *_land(2.0)]
        return Scenario(name, "10 deg roll and pitch steps, 90 deg/s yaw-rate steps", script,
                        disturbance=DisturbanceConfig.none())
    if name == "gusts":
        hold = 30.0 if duration is None else duration
        base = DisturbanceConfig()
        strong = DisturbanceConfig(gust_sigma_xy=4 * base.gust_sigma_xy,
                                   gust_sigma_z=4 * base.gust_sigma_z,
                                   gust_period=base.gust_period,
                                   actuator_noise=base.actuator_noise)
        script = [*_arm(), *_takeoff(alt), Segment("hover", hold, alt=(alt, alt)), *_land(alt)]
        return Scenario(name, f"{hold:g} s hover under gusts 4x the default", script,
                        disturbance=strong)
    if name == "battery":
        hold = 240.0 if duration is None else duration
        # The pilot trims the throttle during the climb and settle, then holds the stick with a
        # steady hand: what keeps the altitude as the pack sags is the firmware's compensation.
        script = [*_arm(), *_takeoff(alt), Segment("settle", 8.0, alt=(alt, alt)),
                  Segment("hover", hold, alt=(alt, alt), trim=False), *_land(alt)]
        return Scenario(name, f"{hold:g} s hover while the battery drains from 60 %, pilot "
                              "holding the trimmed stick", script, initial_soc=0.6)
    if name == "heading":
        # Placed facing 40 deg (gyro-only yaw would start at 0), it hovers, yaws through a full
        # turn at 30 deg/s and hovers again: the "yaw_turn" phase scores the heading.
        turn = 360.0 / HEADING_TURN_DPS
        script = [*_arm(), *_takeoff(alt), Segment("hover", 3.0, alt=(alt, alt)),
                  Segment("yaw_turn", turn, alt=(alt, alt), yaw_dps=HEADING_TURN_DPS),
                  Segment("hover", 3.0, alt=(alt, alt)), *_land(alt)]
        return Scenario(name, f"hover and yaw through a full turn at {HEADING_TURN_DPS:g} deg/s "
                              "from a 40 deg start heading", script,
                        disturbance=DisturbanceConfig.none(), initial_yaw_deg=40.0)
    if name == "magcal":
        # Served only (megafc sil --scenario magcal --serve URL): scenario.handheld turns it.
        return Scenario(name, "the disarmed vehicle turned by hand for a magnetometer "
                              "calibration", [Segment("wait", 1.0)])
    raise ValueError(f"unknown scenario {name!r}; choose from {', '.join(NAMES)}")


HEADING_TURN_DPS = 30.0
NOMINAL = ("hover", "steps", "gusts", "battery", "heading", "magcal")
FAULTS = ("rx-loss", "rx-loss-high", "rx-loss-offboard", "imu-intermittent", "imu-frozen",
          "imu-fail", "low-battery", "sense-lead", "stick-glitch", "gcs-disarm", "peer-takeover",
          "motor-fail")
NAMES = NOMINAL + FAULTS
