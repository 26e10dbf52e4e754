"""A reading of joint positions and velocities with the monotonic time it was taken."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointState:
    positions: np.ndarray  # rad (m for a linear axis)
    velocities: np.ndarray  # rad/s (m/s)
    timestamp_ns: int  # monotonic clock of the process (simulated time in sim)
