"""Quadrotor plant for the SIL/HIL: rigid body, rotors, ESC, battery, gusts, sensors."""

from .battery import Battery, cell_ocv, terminal_voltage
from .disturbance import DisturbanceConfig
from .esc import esc_speed_command, esc_throttle
from .quadrotor import Plant, Quadrotor, hover_pulse
from .sensors import AdcConfig, ImuConfig, MagConfig, SensorConfig
from .vehicle import PRESETS, Vehicle, get_preset, hover_rotor_speed, motor_layout

__all__ = [
    "PRESETS", "AdcConfig", "Battery", "DisturbanceConfig", "ImuConfig", "MagConfig", "Plant",
    "Quadrotor", "SensorConfig", "Vehicle", "cell_ocv", "esc_speed_command", "esc_throttle",
    "get_preset", "hover_pulse", "hover_rotor_speed", "motor_layout", "terminal_voltage",
]
