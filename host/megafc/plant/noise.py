"""Batched Gaussian draws: numpy is fast per batch, Python lists are fast per element."""

from __future__ import annotations

import numpy as np


class NormalPool:
    """Standard normal samples drawn ``batch`` at a time from one generator."""

    def __init__(self, rng: np.random.Generator, batch: int = 1000) -> None:
        self._rng = rng
        self._batch = batch
        self._buf: list[float] = []
        self._i = 0

    def take(self, n: int) -> list[float]:
        """The next ``n`` samples, in the order the generator produced them."""
        if self._i + n > len(self._buf):
            rest = self._buf[self._i:]
            fresh: list[float] = self._rng.standard_normal(max(self._batch, n)).tolist()
            self._buf = rest + fresh
            self._i = 0
        out = self._buf[self._i:self._i + n]
        self._i += n
        return out


def child_generators(rng: np.random.Generator, n: int) -> list[np.random.Generator]:
    """Independent generators seeded from ``rng``: each noise source gets its own stream, so
    e.g. reading the sensors more often does not change the gusts (same seed, same flight)."""
    seeds = rng.integers(0, 2**63 - 1, size=n, dtype=np.int64)
    return [np.random.default_rng(int(s)) for s in seeds]
