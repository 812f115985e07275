"""Vehicle coefficients and the two presets (``thesis`` and ``q450``).

Units are SI throughout: kg, m, s, rad/s, N, V, A. Rotor speed Omega is in rad/s, so
thrust per rotor is ``thrust_coeff * Omega**2`` [N] and drag torque is ``drag_coeff * Omega**2``
[N m]. Frame geometry and spin directions follow docs/conventions.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

GRAVITY = 9.80665  # m/s^2, conventions.md
RPM_TO_RAD_S = 2.0 * math.pi / 60.0

FRAMES = ("x", "plus")


@dataclass(frozen=True)
class Vehicle:
    """Every physical coefficient the plant needs; immutable so presets can be shared."""

    name: str
    mass: float  # kg, all-up
    arm_length: float  # m, centre to motor axis
    ixx: float  # kg m^2, body FRD
    iyy: float
    izz: float
    thrust_coeff: float  # b, N/(rad/s)^2
    drag_coeff: float  # d, N m/(rad/s)^2
    rotor_inertia: float  # J_TP, kg m^2 of one motor bell + propeller
    tau_up: float  # s, rotor first-order time constant when speeding up
    tau_down: float  # s, ... when slowing down
    motor_kv: float  # rpm per volt (no load)
    esc_load_factor: float  # loaded / no-load speed at full throttle (effective linear ESC map)
    cells: int  # LiPo cells in series
    capacity_mah: float
    r_internal: float  # ohm, whole pack plus leads and power distribution
    drive_efficiency: float  # shaft power / electrical power (motor x ESC)
    avionics_current: float  # A, Arduino + receiver + IMU + BEC losses, always drawn
    linear_drag: float  # N per (m/s), translational drag, world frame
    frame: str = "x"
    esc_min_us: float = 1000.0  # throttle fraction 0
    esc_max_us: float = 2000.0  # throttle fraction 1
    esc_stop_us: float = 1050.0  # below this the ESC does not drive the motor at all
    crash_speed: float = 2.0  # m/s, downward speed at ground contact that breaks the airframe
    crash_tilt_deg: float = 80.0  # beyond this tilt recoverable flight is deemed impossible
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        if self.frame not in FRAMES:
            raise ValueError(f"frame must be one of {FRAMES}, got {self.frame!r}")
        positive = ("mass", "arm_length", "ixx", "iyy", "izz", "thrust_coeff", "tau_up",
                    "tau_down", "motor_kv", "esc_load_factor", "capacity_mah",
                    "drive_efficiency")
        for field in positive:
            if not getattr(self, field) > 0.0:
                raise ValueError(f"{field} must be > 0, got {getattr(self, field)!r}")
        if self.cells < 1:
            raise ValueError("cells must be >= 1")

    @property
    def esc_speed_per_volt(self) -> float:
        """Full-throttle rotor speed per battery volt [rad/s/V] of the linear ESC map."""
        return self.motor_kv * RPM_TO_RAD_S * self.esc_load_factor

    @property
    def full_voltage(self) -> float:
        """Open-circuit voltage of a fully charged pack (4.2 V per cell)."""
        return 4.2 * self.cells

    def with_frame(self, frame: str) -> Vehicle:
        return replace(self, frame=frame)


# Motor layout per conventions.md: (x [m], y [m], spin) with spin +1 = CW seen from above,
# -1 = CCW. Unit-arm positions; multiply by arm_length.
_S = math.sqrt(0.5)
_LAYOUT: dict[str, tuple[tuple[float, float, int], ...]] = {
    "x": ((_S, _S, -1), (-_S, _S, 1), (-_S, -_S, -1), (_S, -_S, 1)),
    "plus": ((1.0, 0.0, 1), (0.0, 1.0, -1), (-1.0, 0.0, 1), (0.0, -1.0, -1)),
}


def motor_layout(vehicle: Vehicle) -> tuple[tuple[float, float, int], ...]:
    """Body-frame (x, y) of M1..M4 in metres and spin (+1 CW, -1 CCW seen from above)."""
    arm = vehicle.arm_length
    return tuple((x * arm, y * arm, s) for x, y, s in _LAYOUT[vehicle.frame])


def hover_rotor_speed(vehicle: Vehicle) -> float:
    """Rotor speed [rad/s] at which four equal rotors carry the weight."""
    return math.sqrt(vehicle.mass * vehicle.gravity / (4.0 * vehicle.thrust_coeff))


# --- Presets -------------------------------------------------------------------------------
# Propulsion shared by both presets is the thesis chapter-4 build: 1000 KV outrunners
# (2212 class), 8045 propellers, 3S LiPo, 30 A ESCs.
#
# b  - 8x4.5 propeller static thrust coefficient C_T ~ 0.12 (T = C_T rho n^2 D^4, D 0.2032 m,
#      rho 1.225) gives b = C_T rho D^4 / (4 pi^2) ~ 6.4e-6 N/(rad/s)^2.
# d  - d/b = (C_Q / C_T) D with C_P ~ 0.048, C_Q = C_P / 2pi: d/b ~ 0.013 m (PX4 x500: 0.016 m
#      for a 10" prop, the same ratio scaled by diameter). Table 5.3's d = 0.00002 has no unit
#      and would give d/b ~ 3 m with any plausible b, so it is not used.
# J_TP - tapered 9 g 8" blade ~1.9e-5 plus a 2212 bell ~0.4e-5 kg m^2.
# tau - electro-mechanical constant J R / k_t^2 with R 0.1 ohm, k_t 9.55e-3 N m/A: ~24 ms;
#      the ESC's voltage headroom spins up faster, spin-down without active braking rests on
#      air drag only, so up 18 ms / down 30 ms (PX4 x500: 12.5 / 25 ms).
# ESC map - linear in throttle and battery voltage (what the firmware's battery compensation
#      assumes); esc_load_factor 0.95 is the effective full-throttle speed fraction of the
#      no-load KV * V. A linear map overstates full-throttle speed of the real concave curve.
# Battery - ~10 mOhm per cell plus 15-20 mOhm of leads and distribution board; efficiency
#      motor ~0.75 x ESC ~0.92 ~ 0.68 near hover; 0.35 A for the electronics.
_D_OVER_B = 0.013  # m


def _chapter4_build(name: str, mass: float, arm_length: float, ixx: float, izz: float,
                    thrust_coeff: float, capacity_mah: float, r_internal: float,
                    linear_drag: float) -> Vehicle:
    """A vehicle on the chapter-4 propulsion (motors, props, ESCs, 3S pack) described above."""
    return Vehicle(
        name=name, mass=mass, arm_length=arm_length, ixx=ixx, iyy=ixx, izz=izz,
        thrust_coeff=thrust_coeff, drag_coeff=_D_OVER_B * thrust_coeff,
        rotor_inertia=2.3e-5, tau_up=0.018, tau_down=0.030,
        motor_kv=1000.0, esc_load_factor=0.95,
        cells=3, capacity_mah=capacity_mah, r_internal=r_internal,
        drive_efficiency=0.68, avionics_current=0.35, linear_drag=linear_drag,
    )


THESIS = _chapter4_build(
    "thesis",
    mass=1.0, arm_length=0.2, ixx=0.008, izz=0.015,  # Table 5.3
    # The bare 8045 estimate (6.4e-6) rounded up slightly: with 1 kg it hovers at mid throttle.
    thrust_coeff=6.6e-6,
    capacity_mah=2200.0,  # thesis ch.4: 2000-5000 mAh; the smallest common size suits 1 kg
    r_internal=0.050,
    linear_drag=0.20,  # ~2% of weight at 1 m/s: translational drag is "small" (thesis 2.5)
)

Q450 = _chapter4_build(
    "q450",
    mass=1.2,  # thesis ch.4: "approximately 1.2 kg"
    arm_length=0.225,  # Q450 frame: 450 mm motor-to-motor diagonal
    # Point-mass estimate: four 70 g motor+ESC+prop at 0.225 m, 30 g arms, 0.65 kg core
    # (battery, boards). Published F450 values span Ixx 0.0075-0.012, Izz 0.013-0.022.
    ixx=0.011, izz=0.020,
    # 25% above the bare-prop estimate so that 1.2 kg hovers at mid throttle, as the project
    # requires; a real 1.2 kg Q450 on 8045 / 1000 KV hovers nearer 1600 us.
    thrust_coeff=8.0e-6,
    capacity_mah=3000.0,
    r_internal=0.040,
    linear_drag=0.25,
)

PRESETS: dict[str, Vehicle] = {"thesis": THESIS, "q450": Q450}


def get_preset(name: str, frame: str | None = None) -> Vehicle:
    """Preset by name, optionally with another frame type ("x" or "plus")."""
    try:
        vehicle = PRESETS[name]
    except KeyError:
        known = ", ".join(sorted(PRESETS))
        raise ValueError(f"unknown vehicle preset {name!r}; known presets: {known}") from None
    return vehicle if frame is None else vehicle.with_frame(frame)
