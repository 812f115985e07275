"""LiPo pack: open-circuit voltage vs state of charge, internal resistance, coulomb counting.

Terminal voltage V = cells * OCV(soc) - I * R. The load is given as a power drawn by the
motors (P = I_motor * V, what an ESC regulates) plus a constant avionics current, so the
current rises as the voltage sags, solved in closed form (see ``terminal_voltage``).
"""

from __future__ import annotations

import bisect
import math

# Per-cell resting voltage vs state of charge of a typical LiPo (own approximation of common
# discharge curves): steep at both ends, a flat plateau around 3.8 V.
_SOC = (0.0, 0.05, 0.10, 0.20, 0.30, 0.40, 0.50, 0.60, 0.70, 0.80, 0.90, 1.00)
_OCV = (3.30, 3.60, 3.68, 3.73, 3.77, 3.80, 3.84, 3.88, 3.93, 3.99, 4.08, 4.20)


def cell_ocv(soc: float) -> float:
    """Open-circuit voltage of one cell [V] at state of charge ``soc`` (clamped to 0..1)."""
    if soc <= 0.0:
        return _OCV[0]
    if soc >= 1.0:
        return _OCV[-1]
    i = bisect.bisect_right(_SOC, soc)
    s0, s1 = _SOC[i - 1], _SOC[i]
    v0, v1 = _OCV[i - 1], _OCV[i]
    return v0 + (v1 - v0) * (soc - s0) / (s1 - s0)


def terminal_voltage(emf: float, r_internal: float, power_w: float, base_current: float
                     ) -> tuple[float, float]:
    """Terminal voltage and current for an emf feeding ``power_w`` plus ``base_current``.

    V = E - R (I0 + P/V)  =>  V^2 - (E - R I0) V + R P = 0, take the upper (stable) root.
    If the pack cannot deliver that power the voltage collapses to the maximum-power point.
    """
    e_eff = emf - r_internal * base_current
    disc = e_eff * e_eff - 4.0 * r_internal * power_w
    volt = 0.5 * (e_eff + math.sqrt(disc)) if disc > 0.0 else 0.5 * e_eff
    current = (emf - volt) / r_internal if r_internal > 0.0 else base_current + power_w / volt
    return volt, current


class Battery:
    """State of one pack. ``update`` is called by the plant once per step (it is cheap)."""

    def __init__(self, cells: int, capacity_mah: float, r_internal: float,
                 base_current: float, charge_used_mah: float = 0.0) -> None:
        self.cells = cells
        self.capacity_mah = capacity_mah
        self.r_internal = r_internal
        self.base_current = base_current
        self.charge_used_mah = charge_used_mah
        self.emf = cells * cell_ocv(self.soc)
        self.voltage, self.current = terminal_voltage(self.emf, r_internal, 0.0, base_current)

    @property
    def soc(self) -> float:
        """State of charge 0..1 (it can go below 0 if the pack is over-discharged)."""
        return 1.0 - self.charge_used_mah / self.capacity_mah

    def refresh_emf(self) -> None:
        self.emf = self.cells * cell_ocv(self.soc)

    def set_charge_used(self, mah: float) -> None:
        """Start from a partly used pack (e.g. a low-battery scenario); resting voltage."""
        self.charge_used_mah = mah
        self.refresh_emf()
        self.voltage, self.current = terminal_voltage(
            self.emf, self.r_internal, 0.0, self.base_current)

    def drain_faster(self, factor: float) -> None:
        """Fault hook: from now on the charge runs out ``factor`` times faster (a pack with
        that much less capacity, or a damaged cell), at the present state of charge."""
        if factor <= 0.0:
            raise ValueError("factor must be positive")
        soc = self.soc
        self.capacity_mah /= factor
        self.charge_used_mah = self.capacity_mah * (1.0 - soc)

    def update(self, power_w: float, dt: float) -> None:
        """Draw ``power_w`` of motor power for ``dt`` seconds."""
        self.voltage, self.current = terminal_voltage(
            self.emf, self.r_internal, power_w, self.base_current)
        self.charge_used_mah += self.current * dt / 3.6  # A s -> mAh
