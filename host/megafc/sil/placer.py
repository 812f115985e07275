"""`megafc sil --serve ... --pilot accelcal`: a person who puts the vehicle where the board asks.

The six-position accelerometer calibration asks the ground station for each position with a
COMMAND_LONG ACCELCAL_VEHICLE_POS (param1 1 level ... 6 on its back). This pilot reads those
requests in the firmware's outgoing bytes, and after a moment (a person reaching for the
vehicle) rests the disarmed vehicle in that attitude (`Quadrotor.rest_at`): kinematic, not
flown. The ground station -- `megafc calibrate accel` or MAVProxy's `accelcal` -- still has to
say "in place", as it would with a real board. The sticks stay idle (throttle low).
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from megafc.sil.rc import CENTRE

ACCELCAL_VEHICLE_POS = mavlink2.MAV_CMD_ACCELCAL_VEHICLE_POS
PLACE_DELAY_S = 0.5
_R = math.pi / 2
# ZYX Euler (roll, pitch, yaw) of each position; left side down is a roll to the left.
ATTITUDES: dict[int, tuple[float, float, float]] = {
    1: (0.0, 0.0, 0.0),    # level
    2: (-_R, 0.0, 0.0),    # on its left side
    3: (_R, 0.0, 0.0),     # on its right side
    4: (0.0, -_R, 0.0),    # nose down
    5: (0.0, _R, 0.0),     # nose up
    6: (math.pi, 0.0, 0.0),  # on its back
}


class AccelCalPlacer:
    """A pilot for SimVehicle: idle sticks, and the vehicle placed as the firmware asks."""

    done = False  # never finishes: the server keeps asking it for sticks

    def __init__(self, delay_s: float = PLACE_DELAY_S) -> None:
        self.delay_s = delay_s
        self.position = 1
        self._pending: tuple[int, float] | None = None  # (position, time to place)
        self._parser = mavlink2.MAVLink(None)
        self._parser.robust_parsing = True

    def watch(self, data: bytes, t: float) -> None:
        """Bytes the firmware sent at simulated time t."""
        for m in self._parser.parse_buffer(data) or []:
            if m.get_type() == "COMMAND_LONG" and m.command == ACCELCAL_VEHICLE_POS:
                pos = int(m.param1)
                if pos in ATTITUDES and pos != self.position and (
                        self._pending is None or self._pending[0] != pos):
                    self._pending = (pos, t + self.delay_s)

    def place(self, plant: Any, t: float) -> None:
        if self._pending is not None and t >= self._pending[1]:
            self.position = self._pending[0]
            self._pending = None
            plant.rest_at(ATTITUDES[self.position])

    def sticks(self, t: float, alt: float, climb: float, on_ground: bool,
               dt: float) -> tuple[float, ...]:
        return CENTRE
