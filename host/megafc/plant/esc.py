"""ESC pulse -> commanded rotor speed, and first-order rotor dynamics.

The ESC map is linear in throttle fraction and in battery voltage,
``Omega_cmd = u * esc_speed_per_volt * V`` with ``u = (pulse - 1000) / 1000``: a fixed duty
cycle gives a speed proportional to the supply voltage, which is why the firmware scales
its outputs with the measured battery voltage. Below ``esc_stop_us`` the motor is not driven
(the firmware sends 1000 us disarmed and 1100 us idle when armed).
"""

from __future__ import annotations

import math

from .vehicle import Vehicle


def esc_throttle(pulse_us: float, vehicle: Vehicle) -> float:
    """Throttle fraction 0..1 the ESC applies for a pulse width; 0 below the stop threshold."""
    if not pulse_us >= vehicle.esc_stop_us:  # also catches NaN
        return 0.0
    span = vehicle.esc_max_us - vehicle.esc_min_us
    u = (pulse_us - vehicle.esc_min_us) / span
    return 1.0 if u > 1.0 else u


def esc_gain(pulse_us: float, vehicle: Vehicle) -> float:
    """Commanded rotor speed per volt of supply [rad/s/V] for a pulse width: the plant holds
    it for a whole firmware tick and multiplies by the voltage of each step."""
    return esc_throttle(pulse_us, vehicle) * vehicle.esc_speed_per_volt


def esc_speed_command(pulse_us: float, voltage: float, vehicle: Vehicle) -> float:
    """Commanded rotor speed [rad/s] for a pulse width at a battery terminal voltage."""
    return esc_gain(pulse_us, vehicle) * voltage


def hover_pulse_for(omega: float, voltage: float, vehicle: Vehicle) -> float:
    """Pulse width [us] whose steady rotor speed is ``omega`` at ``voltage`` (inverse map)."""
    u = omega / (vehicle.esc_speed_per_volt * voltage)
    return vehicle.esc_min_us + u * (vehicle.esc_max_us - vehicle.esc_min_us)


def rotor_step_factors(tau: float, dt: float) -> tuple[float, float]:
    """Exact zero-order-hold factors of ``tau dOmega/dt = Omega_cmd - Omega`` over ``dt``.

    Returns (a, m): Omega(dt) = c + (Omega0 - c) a and the mean over the step
    c + (Omega0 - c) m, so forces can use the step-average speed instead of an endpoint.
    """
    a = math.exp(-dt / tau)
    return a, tau / dt * (1.0 - a)
