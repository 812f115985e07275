"""The plant/firmware lockstep, one implementation for the scenario runner and the SIL server.

Every 4 ms tick: the plant advances four 1 ms RK4 steps under the pulses the firmware wrote at the
previous tick; then the sticks for this tick are asked for (the pilot sees the moved plant), the
sensor registers, the magnetometer (100 Hz) and the battery ADC are read, and the firmware runs
one tick. The server wraps this with its link and its pacing; the runner with its log.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from megafc._fc import lib
from megafc.plant import Quadrotor
from megafc.scenario.backend import FirmwareBackend

TICK_US: int = lib.HAL_TICK_US  # the firmware's loop period, from its own build
PLANT_STEPS_PER_TICK = 4  # 1 kHz plant under the 250 Hz firmware
MAG_PERIOD_US = 10_000  # AK8963 continuous mode 2: 100 Hz

SticksFn = Callable[[int], Sequence[float]]
SensorsFn = Callable[[bytes, int], tuple[bytes, int]]  # (MPU bytes, ADC) -> what the firmware reads


class Lockstep:
    """One plant and one firmware backend, stepped together; time starts at 0. ``sensors``
    may change what the firmware reads (fault injection); ``esc`` is what the plant flies next
    and may be replaced between steps (a failed motor)."""

    def __init__(self, plant: Quadrotor, backend: FirmwareBackend,
                 sensors: SensorsFn | None = None) -> None:
        self.plant = plant
        self.backend = backend
        self.sensors = sensors
        self.t_us = 0
        self.esc: tuple[int, int, int, int] = (1000, 1000, 1000, 1000)
        self._next_mag_us = 0
        # Instead of flying the plant: move it (plant, time [s]) as a hand turns a vehicle
        self.mover: Callable[[Quadrotor, float], None] | None = None

    def step(self, sticks: SticksFn) -> tuple[int, int, int, int]:
        """Advance one tick; ``sticks(t_us)`` gives the receiver's widths for it. Returns the
        firmware's new ESC pulses (the plant flies them from the next tick on)."""
        plant = self.plant
        if self.mover is not None:
            self.mover(plant, (self.t_us + TICK_US) * 1e-6)
        else:
            plant.advance(self.esc, PLANT_STEPS_PER_TICK)
        t_us = self.t_us = self.t_us + TICK_US
        widths = sticks(t_us)
        new_mag = t_us >= self._next_mag_us
        if new_mag:
            self._next_mag_us += MAG_PERIOD_US
        mpu, mag, adc = plant.sensor_bytes(mag=new_mag)
        if self.sensors is not None:
            mpu, adc = self.sensors(mpu, adc)
        esc = self.esc = self.backend.tick(t_us, mpu, mag, adc, widths)
        return esc
