"""The fault scenarios: a normal flight into which one thing goes wrong.

Each arms, climbs and hovers like `hover`; the fault comes from a trigger in the hover phase
at the hover altitude. The pilot then goes on as a person would: keeps hovering (the sticks still
count where the receiver works), lands and disarms with the gesture. Faults that leave the pilot
no link or no vehicle (receiver loss, a dead IMU, a motor) leave it to the firmware. The run ends
two seconds after the vehicle rests disarmed on the ground (or four seconds after a crash),
or when the script does.

The arm and disarm gestures are held 1.5 s and 2.5 s: long enough for a stick hold time and a
land detector, as a careful pilot holds them.
"""

from __future__ import annotations

from collections.abc import Callable

from megafc.plant.disturbance import DisturbanceConfig
from megafc.scenario.faults import (
    Action,
    BatteryDrain,
    GcsDisarm,
    ImuFrozen,
    ImuGone,
    ImuIntermittent,
    MotorFail,
    OffboardClient,
    PeerTakeover,
    RxLoss,
    SenseLead,
    StickGlitch,
    Trigger,
)
from megafc.scenario.gcs import GCS_SYSID
from megafc.scenario.pilot import Segment
from megafc.scenario.scenarios import Scenario, _arm, _land, _takeoff

ALT = 1.5
HIGH_ALT = 10.0
BEFORE_S = 1.0  # hover this long at the altitude before the fault
ARM_HOLD_S = 1.5
DISARM_HOLD_S = 2.5
# The ground station's set-up before flight, where the firmware has the parameter: it names
# itself the one ground station that may command the vehicle.
GCS_SETUP = {"MAV_GCS_SYSID": float(GCS_SYSID)}
# low-battery: the pack starts at 25 % (above BAT_LOW at rest, so arming is fine) and from the
# trigger drains this many times faster than the pack's capacity says.
LOW_BAT_SOC = 0.25
LOW_BAT_DRAIN = 10.0


def _flight(alt: float, after_s: float) -> list[Segment]:
    # Above the default 1.5 m the pilot climbs at 1 m/s (the 10 m run is 10 s shorter).
    climb = _takeoff(alt) if alt <= ALT else [Segment("climb", alt, alt=(0.0, alt)),
                                               Segment("settle", 3.0, alt=(alt, alt))]
    return [*_arm(ARM_HOLD_S), *climb, Segment("hover", BEFORE_S + after_s, alt=(alt, alt)),
            *_land(alt, DISARM_HOLD_S), Segment("wait", 3.0)]


def _in_hover(alt: float, after: float = BEFORE_S) -> Trigger:
    return Trigger(phase="hover", after_s=after, alt_m=alt)


Spec = tuple[str, float, float, Callable[[Trigger], list[Action]], dict[str, float]]


def _specs() -> dict[str, Spec]:
    """name -> (what is injected, altitude, hover after the fault [s], actions, params)."""
    def one(cls: type[Action]) -> Callable[[Trigger], list[Action]]:
        return lambda trig: [cls(trig)]

    def offboard(trig: Trigger) -> list[Action]:
        # The client takes over 1 s into the hover; the receiver dies 3 s later.
        return [OffboardClient(trig, ALT), RxLoss(_in_hover(ALT, BEFORE_S + 3.0))]

    return {
        "rx-loss": ("the receiver dies in a 1.5 m hover: no pulses", ALT, 30.0, one(RxLoss), {}),
        "rx-loss-high": ("the receiver dies in a 10 m hover", HIGH_ALT, 40.0, one(RxLoss), {}),
        "rx-loss-offboard": ("an offboard client (SET_ATTITUDE_TARGET over MAVLink) holds 1.5 m; "
                             "the receiver dies", ALT, 34.0, offboard, GCS_SETUP),
        "imu-intermittent": ("one good MPU read in 16, the others NACK", ALT, 6.0,
                             one(ImuIntermittent), {}),
        "imu-frozen": ("the MPU's 14 data bytes stop changing", ALT, 6.0, one(ImuFrozen), {}),
        "imu-fail": ("the MPU stops answering (NACK)", ALT, 6.0, one(ImuGone), {}),
        "low-battery": (f"a pack at {LOW_BAT_SOC:.0%} drains {LOW_BAT_DRAIN:g}x faster from the "
                        "hover, through BAT_LOW and BAT_CRIT", ALT, 40.0,
                        lambda trig: [BatteryDrain(trig, LOW_BAT_DRAIN)], {}),
        "sense-lead": ("the battery voltage reading drops to 0 V", ALT, 5.0, one(SenseLead), {}),
        "stick-glitch": ("one 20 ms receiver frame of throttle low + yaw right", ALT, 5.0,
                         one(StickGlitch), {}),
        "gcs-disarm": ("COMMAND_LONG DISARM without the force code from the ground station",
                       ALT, 5.0, one(GcsDisarm), GCS_SETUP),
        "peer-takeover": ("sysid 77 sends DO_SET_MODE offboard, 20 deg full-thrust setpoints and "
                          "PARAM_SETs (RATE_RP_P=0, THR_MAX=1200, FS_LAND_RATE=2, MAV_SYSID=42) "
                          "for 3 s", ALT, 6.0, one(PeerTakeover), GCS_SETUP),
        "motor-fail": ("motor 1 stops (its ESC pulse cut to 1000 us)", ALT, 6.0,
                       one(MotorFail), {}),
    }


NAMES = tuple(_specs())


def build(name: str, duration: float | None = None) -> Scenario:
    """A fault scenario; `duration` replaces the hover time after the fault."""
    what, alt, after_s, actions, params = _specs()[name]
    if duration is not None:
        after_s = duration
    soc = LOW_BAT_SOC if name == "low-battery" else 1.0
    return Scenario(name, f"hover at {alt:g} m, then: {what}", _flight(alt, after_s),
                    disturbance=DisturbanceConfig(), initial_soc=soc,
                    actions=actions(_in_hover(alt)), params_if_known=params)
