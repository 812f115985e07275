"""A serial line's byte rate, for bridging a simulated UART without making it infinitely fast.

At 115200 baud 8N1 a byte takes 10 bit times: 11,520 bytes/s, 46.08 bytes per 4 ms firmware
tick. The SIL server and the tests move bytes between the firmware's UART rings and the outside
through one `BaudPacer` per direction, so timing figures (parameter download time, stream rates)
are those of the real link.
"""

from __future__ import annotations

from megafc._fc import lib

TICK_S = lib.HAL_TICK_US * 1e-6  # the firmware's loop period, from its own build


class BaudPacer:
    """Bytes a serial line can carry, accumulated per simulated time step."""

    def __init__(self, baud: int = 115200, bits_per_byte: int = 10) -> None:
        if baud <= 0:
            raise ValueError("baud must be positive")
        self.bytes_per_s = baud / bits_per_byte
        self._credit = 0.0

    def allow(self, dt_s: float = TICK_S) -> int:
        """Advance time by dt_s; return how many bytes may cross in it. Only the fraction of a
        byte carries over: an idle line saves up nothing."""
        self._credit += self.bytes_per_s * dt_s
        n = int(self._credit)
        self._credit -= n
        return n
