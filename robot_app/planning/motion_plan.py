"""A time-stamped motion plan: per pass, the joint trajectory and when it passes each view.

Written to and read from JSON so a session can record the exact plan it ran and a resumed
session can refuse a different one.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robot_app.planning.joint_trajectory import JointTrajectory


class PlanningError(RuntimeError):
    """The plan cannot be made or must not be executed; the message lists the reasons."""


class PlanRefused(PlanningError):
    """A plan that misses more views than tolerated, so that nothing moves along it.

    It carries how many views per pass were planned, so that a camera direction that would pass
    can be looked for at the same size.
    """

    def __init__(self, message: str, views_per_pass: int) -> None:
        super().__init__(message)
        self.views_per_pass = views_per_pass


@dataclass(frozen=True)
class PlannedView:
    """One view pose the trajectory passes: its place in the trajectory and its target."""

    index: int  # position in the whole view trajectory (both passes)
    view_index: int  # index within its pass
    time: float  # s from the start of its pass
    position: tuple[float, float, float]  # m, TCP target in the base frame
    rotation: tuple[tuple[float, float, float], ...]  # 3x3, columns are the tool axes
    q: tuple[float, ...]  # joint positions at the view


@dataclass(frozen=True)
class RejectedView:
    index: int
    pass_index: int
    view_index: int
    reason: str


@dataclass
class PlannedPass:
    trajectory: JointTrajectory
    views: list[PlannedView]


@dataclass
class MotionPlan:
    robot: str
    joint_names: list[str]
    passes: list[PlannedPass]
    rejected: list[RejectedView]

    @property
    def n_views(self) -> int:
        return sum(len(p.views) for p in self.passes) + len(self.rejected)

    @property
    def duration(self) -> float:
        return sum(p.trajectory.duration for p in self.passes)

    def rejected_fraction(self) -> float:
        return len(self.rejected) / max(self.n_views, 1)

    def check_executable(self, max_rejected_fraction: float) -> None:
        """Refuse to move a robot along a plan that misses more views than tolerated."""
        if self.rejected_fraction() > max_rejected_fraction:
            first = "; ".join(f"view {r.index}: {r.reason}" for r in self.rejected[:5])
            raise PlanRefused(
                f"{len(self.rejected)} of {self.n_views} views cannot be reached "
                f"({100 * self.rejected_fraction():.1f}% > planner.max_unreachable_fraction "
                f"{100 * max_rejected_fraction:.1f}%): {first}",
                self.n_views // max(len(self.passes), 1),
            )

    def view_joints(self) -> dict[tuple[int, int], tuple[float, ...]]:
        """(pass, view index within it) -> joint positions at the view: what another session's
        per-view tables (gripper spots, robot labels) must match."""
        return {(number, v.view_index): v.q for number, p in enumerate(self.passes) for v in p.views}

    def peak_speeds(self, dt: float = 0.01) -> np.ndarray:
        """Largest |joint velocity| over the whole plan, sampled every ``dt`` s."""
        peaks = np.zeros(len(self.joint_names))
        for p in self.passes:
            peaks = np.maximum(peaks, np.abs(p.trajectory.sampled(dt)[2]).max(axis=0, initial=0.0))
        return peaks

    def to_dict(self) -> dict[str, Any]:
        return {
            "robot": self.robot,
            "joint_names": self.joint_names,
            "passes": [
                {"trajectory": p.trajectory.to_dict(), "views": [asdict(v) for v in p.views]} for p in self.passes
            ],
            "rejected": [asdict(r) for r in self.rejected],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> MotionPlan:
        passes = [
            PlannedPass(
                trajectory=JointTrajectory.from_dict(p["trajectory"]),
                views=[_view(v) for v in p["views"]],
            )
            for p in data["passes"]
        ]
        return cls(data["robot"], list(data["joint_names"]), passes, [RejectedView(**r) for r in data["rejected"]])

    def save(self, path: Path) -> None:
        path.write_text(json.dumps(self.to_dict(), indent=1))

    @classmethod
    def load(cls, path: Path) -> MotionPlan:
        return cls.from_dict(json.loads(path.read_text()))


def _view(data: dict[str, Any]) -> PlannedView:
    return PlannedView(
        index=data["index"],
        view_index=data["view_index"],
        time=data["time"],
        position=tuple(data["position"]),
        rotation=tuple(tuple(r) for r in data["rotation"]),
        q=tuple(data["q"]),
    )
