"""A nearby camera direction that plans, for a refusal to name: found by planning candidates.

An operator told only which views failed cannot tell where the camera could stand instead. The
candidates lie on rings of growing angle around the configured direction (eight per ring), each
ring tried nearest the robot's straight-ahead direction first, where the arm reaches best. Each
is screened by planning a coarse trajectory, and the first that keeps enough views there is
planned at the refused plan's size: only a direction that passes at that size is named.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot_app.config import Config, updated
from robot_app.planning.motion_plan import PlanningError
from robot_app.planning.placement import azimuth_elevation, direction_at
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


def refusal_advice(config: Config, views_per_pass: int | None = None) -> str:
    """The line a refused plan ends with: the passing alternative, or that none was found nearby."""
    found = passing_alternative(config, views_per_pass)
    if found is not None:
        return found.advice()
    return (
        f"no camera direction within {RING_DEGREES[-1]:g} degrees of {list(config.trajectory.camera_direction)} "
        f"keeps {100 * (1.0 - config.planner.max_unreachable_fraction):.1f}% of the views: move "
        "trajectory.ellipse.center or the table"
    )


def passing_alternative(config: Config, views_per_pass: int | None = None) -> Alternative | None:
    """The nearest candidate direction whose plan (its first ``views_per_pass`` views of each pass, by
    default all) keeps at least 1 - max_unreachable_fraction of the views."""
    wanted = 1.0 - config.planner.max_unreachable_fraction
    size = config.trajectory.n_points if views_per_pass is None else min(views_per_pass, config.trajectory.n_points)
    for direction in candidate_directions(np.array(config.trajectory.camera_direction)):
        if size > SCREEN_POINTS and _kept(_planner(config, direction, SCREEN_POINTS), None) < wanted:
            continue
        planner = _planner(config, direction, config.trajectory.n_points)
        kept = _kept(planner, views_per_pass)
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
                rounded = tuple(float(x) + 0.0 for x in np.round(direction_at(a, e), 2))  # + 0.0: no "-0"
                ring_found.append((float(np.hypot(a, e)), rounded))
        found += [d for _, d in sorted(ring_found) if d not in found]
    return found


def _planner(config: Config, direction: tuple[float, float, float], n_points: int) -> Planner:
    changes = {"camera_direction": list(direction), "n_points": n_points}
    return Planner(updated(config, {"trajectory": changes, "planner": {"on_unreachable": "skip"}}))


def _kept(planner: Planner, views_per_pass: int | None) -> float:
    """The fraction of the views the plan keeps; none where a pass cannot be planned at all."""
    try:
        return 1.0 - planner.plan(views_per_pass).rejected_fraction()
    except PlanningError:
        return 0.0
