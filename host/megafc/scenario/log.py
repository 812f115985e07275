"""The flight log: one row per firmware tick, columns as numpy arrays once the run ends."""

from __future__ import annotations

import numpy as np

COLUMNS = (
    "t", "phase", "roll", "pitch", "yaw", "p", "q", "r", "alt", "alt_target", "climb",
    "est_roll", "est_pitch", "est_yaw", "sp_roll", "sp_pitch", "sp_yaw_rate",
    "esc1", "esc2", "esc3", "esc4", "vbat", "fc_vbat", "armed", "on_ground",
    "fs_phase", "mode", "health",
)


class FlightLog:
    """Append rows during the run (plain lists: cheap), then `freeze` into arrays."""

    def __init__(self) -> None:
        self.rows: list[tuple[float, ...]] = []
        self.phases: list[str] = []  # phase names; the "phase" column indexes this list
        self._phase_idx: dict[str, int] = {}
        self.cols: dict[str, np.ndarray] = {}

    def phase_id(self, label: str) -> int:
        idx = self._phase_idx.get(label)
        if idx is None:
            idx = self._phase_idx[label] = len(self.phases)
            self.phases.append(label)
        return idx

    def freeze(self) -> None:
        data = np.array(self.rows, dtype=float).reshape(-1, len(COLUMNS))
        self.cols = {name: data[:, i] for i, name in enumerate(COLUMNS)}

    def __getitem__(self, name: str) -> np.ndarray:
        return self.cols[name]

    def mask(self, *labels: str) -> np.ndarray:
        ids = [self._phase_idx[lb] for lb in labels if lb in self._phase_idx]
        return np.isin(self.cols["phase"], ids)

    def phase_starting(self, prefix: str) -> list[str]:
        return [p for p in self.phases if p.startswith(prefix)]
