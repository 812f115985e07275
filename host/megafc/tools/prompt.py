"""The setup tools' one way to ask the person at the terminal (calibrate, esc-calibrate, radio):
whether there is a terminal to ask, and Enter awaited while the link keeps running."""

from __future__ import annotations

import select
import sys
import time
from collections.abc import Callable

from megafc.tools.gcs import Gcs, usage_error

POLL_S = 0.05  # how long the link and the keyboard each get per round


def no_terminal(word: str, need: str) -> int | None:
    """The exit status of a usage error ("WORD: NEED") when standard input is no terminal, else
    None: check it before anything is sent."""
    return None if sys.stdin.isatty() else usage_error(word, need)


def enter_pressed(timeout: float) -> bool:
    """True when a line arrives on a terminal within `timeout` s (the line is read); False at once
    without a terminal."""
    if not sys.stdin.isatty():
        return False
    if select.select([sys.stdin], [], [], timeout)[0]:
        sys.stdin.readline()
        return True
    return False


def wait_enter(gcs: Gcs, limit: float | None = None,
               stop: Callable[[], bool] | None = None) -> bool:
    """Keeps the link running until Enter (True), or until `limit` s passed or `stop()` holds
    (False)."""
    end = None if limit is None else time.monotonic() + limit
    while end is None or time.monotonic() < end:
        gcs.pump(POLL_S)
        if stop is not None and stop():
            return False
        if enter_pressed(POLL_S):
            return True
    return False
