"""A nearby camera direction that plans, for a refusal to name: found by planning candidates.

An operator told only which views failed cannot tell where the camera could stand instead. The
candidates lie on rings of growing angle around the configured direction (eight per ring), each
ring tried nearest the robot's straight-ahead direction first, where the arm reaches best. Each
is screened by planning a coarse trajectory, and the first that keeps enough views there is
planned at the configured size: only a direction that passes at that size is named.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot_app.config import Config, updated
from robot_app.planning.placement import azimuth_elevation
from robot_app.planning.planner import Planner

RING_DEGREES = (10.0, 20.0, 30.0, 45.0)  # how far from the configured direction the candidates lie
SCREEN_POINTS = 20  # views per pass of the coarse plan that screens a candidate
MAX_ELEVATION = np.radians(80.0)  # a camera straight above or below is no direction to suggest


@dataclass(frozen=True)
class Alternative:
    """A camera direction whose plan keeps enough views, and where that plan holds the ellipse."""

    direction: tuple[float, float, float]
    kept_fraction: float
    center: tuple[float, float, float]  # m, the ellipse centre for that direction

    def advice(self) -> str:
        """What the operator reads: where the camera would pass, and the override that plans it."""
        setting = "[" + ",".join(f"{x:g}" for x in self.direction) + "]"
        center = ", ".join(f"{x:.2f}" for x in self.center)
        return (
            f"a camera toward {setting} would pass ({100 * self.kept_fraction:.1f}% of the views kept, the ellipse "
            f"centred at ({center}) m): --set trajectory.camera_direction={setting}"
        )


def passing_alternative(config: Config) -> Alternative | None:
    """The nearest candidate direction whose full plan keeps at least 1 - max_unreachable_fraction of the views."""
    wanted = 1.0 - config.planner.max_unreachable_fraction
    screen_points = min(SCREEN_POINTS, config.trajectory.n_points)
    for direction in candidate_directions(np.array(config.trajectory.camera_direction)):
        skip = {"on_unreachable": "skip"}
        coarse = {"camera_direction": direction, "n_points": screen_points}
        if 1.0 - Planner(updated(config, {"trajectory": coarse, "planner": skip})).plan().rejected_fraction() < wanted:
            continue
        planner = Planner(updated(config, {"trajectory": {"camera_direction": direction}, "planner": skip}))
        kept = 1.0 - planner.plan().rejected_fraction()
        if kept >= wanted:
            return Alternative(direction, kept, tuple(float(x) for x in planner.placement.center))
    return None


def candidate_directions(direction: np.ndarray) -> list[tuple[float, float, float]]:
    """Directions on rings around ``direction``, each ring nearest the base's x axis first, rounded
    to two decimals (what an operator types is what was planned)."""
    azimuth, elevation = azimuth_elevation(direction)
    found: list[tuple[float, float, float]] = []
    for ring in np.radians(RING_DEGREES):
        ring_found = []
        for angle in np.radians(np.arange(0.0, 360.0, 45.0)):
            a = azimuth + ring * np.cos(angle)
            e = elevation + ring * np.sin(angle)
            if abs(e) <= MAX_ELEVATION:
                ring_found.append((float(np.hypot(a, e)), _rounded(a, e)))
        found += [d for _, d in sorted(ring_found) if d not in found]
    return found


def _rounded(azimuth: float, elevation: float) -> tuple[float, float, float]:
    x = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
    return tuple(float(v) for v in np.round(x, 2))
