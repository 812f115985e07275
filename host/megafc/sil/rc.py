"""Receiver pulse trains as the pin-change ISR sees them: (pin levels, 0.5 us stamp) edges.

A PWM receiver sends one pulse per channel every frame (20 ms here); channels follow each other,
each rising when the previous one falls, as most PPM-derived receivers do. The encoder turns stick
widths into that edge stream so the firmware's real decoder does the decoding, in SIL and HIL.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

RC_CHANNELS = 5
FRAME_US = 20_000
CENTRE = (1500, 1500, 1000, 1500, 1000)  # roll, pitch, throttle, yaw, aux


class RcEncoder:
    """Builds the edge stream frame by frame from the widths set at each frame's start."""

    def __init__(self, frame_us: int = FRAME_US, first_frame_us: int = 0) -> None:
        self.frame_us = frame_us
        self.widths: list[int] = list(CENTRE)
        self.enabled = True  # False = transmitter off / signal lost: no edges at all
        self._next_frame_us = first_frame_us
        self._levels = 0
        self._pending: deque[tuple[int, int]] = deque()  # (time_us, levels)
        self._set: Sequence[float] | None = None  # widths set since the last frame started

    def set(self, widths: Sequence[float]) -> None:
        """Widths for the next frames (rounded to whole microseconds when a frame starts)."""
        self._set = widths

    def _schedule_frame(self, start_us: int) -> None:
        if self._set is not None:
            for i, w in enumerate(self._set[:RC_CHANNELS]):
                self.widths[i] = round(w)
            self._set = None
        t = start_us
        for ch in range(RC_CHANNELS):
            w = self.widths[ch]
            self._pending.append((t, 1 << ch))
            t += w
            self._pending.append((t, -(1 << ch)))

    def edges_until(self, now_us: int) -> list[tuple[int, int]]:
        """Edges with time <= now_us as (levels after the edge, 16-bit 0.5 us stamp)."""
        pending = self._pending
        if self._next_frame_us > now_us and (not pending or pending[0][0] > now_us):
            return []  # most ticks: nothing happened on the pins
        while self._next_frame_us <= now_us:
            if self.enabled:
                self._schedule_frame(self._next_frame_us)
            self._next_frame_us += self.frame_us
        out: list[tuple[int, int]] = []
        while pending and pending[0][0] <= now_us:
            t, change = pending.popleft()
            if change > 0:
                self._levels |= change
            else:
                self._levels &= ~(-change)
            out.append((self._levels, (t * 2) & 0xFFFF))
        return out
