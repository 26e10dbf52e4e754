"""The last check before a position command leaves for a drive: limits and per-cycle step.

Enforced in every driver (real and simulated), not only in the planner: a bad command is refused
with ``LimitViolation`` and never sent, and the drive keeps its last valid command.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drivers.errors import LimitViolation

STEP_TOLERANCE = 1.05  # the velocity limit may be met, with 5 % for timing and rounding


@dataclass(frozen=True)
class JointLimits:
    names: tuple[str, ...]
    lower: np.ndarray  # rad (m)
    upper: np.ndarray
    velocity: np.ndarray  # rad/s (m/s)

    def subset(self, names: tuple[str, ...]) -> JointLimits:
        """The limits of ``names`` only, in that order."""
        index = [self.names.index(n) for n in names]
        return JointLimits(tuple(names), self.lower[index], self.upper[index], self.velocity[index])

    def check(self, device: str, target: np.ndarray, previous: np.ndarray | None, period_s: float) -> None:
        """Raise ``LimitViolation`` naming the joint if ``target`` is out of range or too far a step."""
        target = np.asarray(target, dtype=float)
        if target.shape != self.lower.shape or not np.all(np.isfinite(target)):
            raise LimitViolation(device, f"command {target.tolist()} is not {len(self.names)} finite positions")
        outside = np.flatnonzero((target < self.lower) | (target > self.upper))
        if outside.size:
            j = int(outside[0])
            raise LimitViolation(
                device,
                f"{self.names[j]} commanded to {target[j]:.4f}, outside [{self.lower[j]:.4f}, {self.upper[j]:.4f}]",
            )
        if previous is None:
            return
        allowed = self.velocity * period_s * STEP_TOLERANCE
        step = np.abs(target - previous)
        too_fast = np.flatnonzero(step > allowed)
        if too_fast.size:
            j = int(too_fast[0])
            raise LimitViolation(
                device,
                f"{self.names[j]} step {step[j]:.5f} in {period_s * 1000:.1f} ms exceeds the velocity limit "
                f"{self.velocity[j]:.3f}/s (at most {allowed[j]:.5f} per cycle)",
            )
