"""Time for control loops: the wall clock on hardware, simulated time in PyBullet.

Control code asks the clock for the time and sleeps until a deadline; in simulation the same call
advances the physics, so simulated time moves in lockstep with the control cycle.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod


class Clock(ABC):
    @abstractmethod
    def now_ns(self) -> int:
        """Monotonic time in nanoseconds."""

    @abstractmethod
    def sleep_until(self, deadline_ns: int) -> None:
        """Return at (or just after) ``deadline_ns``."""


class WallClock(Clock):
    def now_ns(self) -> int:
        return time.monotonic_ns()

    def sleep_until(self, deadline_ns: int) -> None:
        remaining = (deadline_ns - time.monotonic_ns()) / 1e9
        if remaining > 0:
            time.sleep(remaining)
