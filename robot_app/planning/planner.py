"""From the configuration to a motion plan: view trajectory -> IK per view -> Ruckig timing.

Every view that cannot be used is reported with its index and the reason (no IK solution, a
collision at the pose or on the way to it) and is skipped or refuses the whole plan, as
``planner.on_unreachable`` says; nothing is dropped silently. The ellipse and the rest posture
are the configured ones turned toward ``trajectory.camera_direction`` (``placement.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from calibration_free.trajectory import ViewTrajectory, ellipse_points, view_trajectory
from robot_app.config import Config, ConfigError
from robot_app.planning.ik import IkSolver
from robot_app.planning.joint_trajectory import JointTrajectory, Limits, time_parameterize
from robot_app.planning.motion_plan import MotionPlan, PlannedPass, PlannedView, PlanningError, RejectedView
from robot_app.planning.placement import Placement, turned_placement
from robot_app.planning.robot_model import RobotModel, Table, robot_spec
from robot_app.stage_timer import StageTimer

COLLISION_SAMPLE_STEP = 0.05  # rad (or m) of the fastest joint between collision checks on a segment
LEAD_FRACTION = 0.5  # lead-in/out length, as a fraction of the first/last step, so the end views see motion


def robot_model(config: Config) -> RobotModel:
    table = config.scene.table
    return RobotModel(robot_spec(config.robot.name), Table(table.center, table.size))


def motion_limits(config: Config, robot: RobotModel) -> Limits:
    """The configured limits for the robot's planning joints, each scaled by the speed factor."""
    m = config.motion
    n = robot.nq
    for key in ("max_velocity", "max_acceleration", "max_jerk"):
        values = getattr(m, key)
        if values is not None and len(values) != n:
            raise ConfigError(
                f"motion.{key} has {len(values)} values but robot {robot.spec.name!r} has {n} planning joints "
                f"({', '.join(robot.joint_names)})"
            )
    velocity = robot.velocity_limit if m.max_velocity is None else np.minimum(m.max_velocity, robot.velocity_limit)
    return Limits(
        lower=robot.lower,
        upper=robot.upper,
        velocity=np.asarray(velocity, dtype=float) * m.speed_factor,
        acceleration=np.asarray(m.max_acceleration, dtype=float) * m.speed_factor,
        jerk=np.asarray(m.max_jerk, dtype=float) * m.speed_factor,
    )


def views_from_config(config: Config, placement: Placement | None = None) -> ViewTrajectory:
    """The view trajectory, its ellipse where ``placement`` (by default the one turned toward the camera) puts it."""
    t = config.trajectory
    e = t.ellipse
    placement = turned_placement(config, robot_model(config)) if placement is None else placement
    ellipse = ellipse_points(placement.center, e.semi_axes, placement.axis_u, placement.axis_v, e.n_points)
    return view_trajectory(
        t.n_points, np.array(t.camera_direction), np.array(t.up), ellipse, t.axis_home, t.axis_offset, t.second_pass
    )


@dataclass
class _Solved:
    index: int
    view_index: int
    q: np.ndarray


class Planner:
    """Plans the configured view trajectory for the configured robot."""

    def __init__(self, config: Config) -> None:
        self.config = config
        self.robot = robot_model(config)
        self.limits = motion_limits(config, self.robot)
        self.ik = IkSolver(self.robot, config.ik)
        self.placement = turned_placement(config, self.robot)
        self.views = views_from_config(config, self.placement)
        self.timer = StageTimer(("ik", "ruckig", "path_collisions"))

    def plan(self, views_per_pass: int | None = None) -> MotionPlan:
        """Plan every pass, or only its first ``views_per_pass`` views (quick runs).

        ``timer.seconds`` then holds the time spent in IK, Ruckig and path checks.
        """
        self.timer.reset()
        passes: list[PlannedPass] = []
        rejected: list[RejectedView] = []
        for pass_index in np.unique(self.views.passes):
            indices = np.flatnonzero(self.views.passes == pass_index)[:views_per_pass]
            with self.timer("ik"):
                solved, missed = self._solve_pass(indices)
            trajectory, solved, collided = self._time_pass(solved)
            rejected += [RejectedView(i, int(pass_index), int(self.views.view_indices[i]), r) for i, r in missed]
            rejected += [RejectedView(i, int(pass_index), int(self.views.view_indices[i]), r) for i, r in collided]
            passes.append(PlannedPass(trajectory, [self._planned(s, trajectory, k + 1) for k, s in enumerate(solved)]))
        rejected.sort(key=lambda r: r.index)
        if rejected and self.config.planner.on_unreachable == "refuse":
            listing = "; ".join(f"view {r.index}: {r.reason}" for r in rejected)
            raise PlanningError(f"{len(rejected)} views cannot be planned (planner.on_unreachable=refuse): {listing}")
        return MotionPlan(self.robot.spec.name, self.robot.joint_names, passes, rejected)

    def move(self, start: np.ndarray, goal: np.ndarray) -> JointTrajectory:
        """A rest-to-rest move between two configurations, refused when its path collides."""
        trajectory = time_parameterize(np.vstack([start, goal]), self.limits, 0.0)
        hit = self._first_collision(trajectory) if self.config.planner.check_collisions else None
        if hit is not None:
            raise PlanningError(f"the move to {np.round(goal, 3).tolist()} collides ({hit[1]}); move the robot by hand")
        return trajectory

    def replan_pass(self, planned: PlannedPass, done: set[int]) -> PlannedPass | None:
        """The part of a pass whose views are not in ``done`` (view indices), timed anew and checked.

        It starts at the view before the first one left (so that one is passed in motion) and ends
        at the pass's own lead-out; None when nothing is left.
        """
        left = [k for k, v in enumerate(planned.views) if v.view_index not in done]
        if not left:
            return None
        if len(left) == len(planned.views):
            return planned
        lead_in = np.array(planned.views[left[0] - 1].q) if left[0] > 0 else planned.trajectory.positions[0]
        views = [planned.views[k] for k in left]
        positions = np.vstack([lead_in, *[np.array(v.q) for v in views], planned.trajectory.positions[-1]])
        trajectory = time_parameterize(positions, self.limits, self.config.motion.waypoint_velocity_fraction)
        hit = self._first_collision(trajectory) if self.config.planner.check_collisions else None
        if hit is not None:
            raise PlanningError(
                f"the rest of the pass collides ({hit[1]}) near view {views[min(hit[0], len(views) - 1)].index}"
            )
        timed = [replace(v, time=float(trajectory.times[k + 1])) for k, v in enumerate(views)]
        return PlannedPass(trajectory, timed)

    def home(self) -> np.ndarray:
        """The rest posture, where a session starts from and returns to."""
        return self.placement.rest.copy()

    def _solve_pass(self, indices: np.ndarray) -> tuple[list[_Solved], list[tuple[int, str]]]:
        """IK for each view of one pass, seeded by the previous solution."""
        rest = self._rest_for_pass(indices[0])
        seed = rest
        solved: list[_Solved] = []
        missed: list[tuple[int, str]] = []
        reject = self.robot.collision if self.config.planner.check_collisions else None
        for i in indices:
            rest_i, bounds = self._axis_target(rest, i)
            result = self.ik.solve(self._target(i), seed, rest_i, bounds, reject)
            if result.converged:
                solved.append(_Solved(int(i), int(self.views.view_indices[i]), result.q))
                seed = result.q
            elif result.rejected is not None:
                missed.append((int(i), f"in collision: {result.rejected}"))
            else:
                missed.append(
                    (
                        int(i),
                        f"unreachable: no IK solution (left {1000 * result.position_error:.1f} mm, "
                        f"{np.degrees(result.rotation_error):.2f} deg off)",
                    )
                )
        return solved, missed

    def _rest_for_pass(self, first: int) -> np.ndarray:
        """The rest posture, with the tool-axis joint at the value the pass's first view needs.

        The second pass turns the tool by 180 degrees: pulling the last joint toward the same
        rest value in both passes would drag it to its limit.
        """
        rest, bounds = self._axis_target(self.placement.rest, first)
        first_solution = self.ik.solve(self._target(first), rest, rest, bounds)
        rest = rest.copy()
        rest[-1] = first_solution.q[-1]
        return rest

    def _axis_target(self, rest: np.ndarray, i: int) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
        """Rest posture and bounds for view ``i``: the linear axis held near its offset position."""
        axis = self.robot.axis_index
        if axis is None:
            return rest, None
        rest = rest.copy()
        rest[axis] = self.views.axis_positions[i]
        lower, upper = self.ik.lower.copy(), self.ik.upper.copy()
        slack = self.config.planner.axis_slack
        lower[axis] = max(lower[axis], rest[axis] - slack)
        upper[axis] = min(upper[axis], rest[axis] + slack)
        return rest, (lower, upper)

    def _target(self, i: int) -> pin.SE3:
        return pin.SE3(self.views.rotations[i], self.views.positions[i])

    def _time_pass(self, solved: list[_Solved]) -> tuple[JointTrajectory, list[_Solved], list[tuple[int, str]]]:
        """Ruckig timing through the pass; a view whose approach collides is dropped and retimed."""
        collided: list[tuple[int, str]] = []
        while True:
            if len(solved) < 2:
                raise PlanningError(f"fewer than two views of a pass can be reached ({len(solved)}): nothing to plan")
            with self.timer("ruckig"):
                trajectory = time_parameterize(
                    self._with_leads(solved), self.limits, self.config.motion.waypoint_velocity_fraction
                )
            with self.timer("path_collisions"):
                hit = self._first_collision(trajectory) if self.config.planner.check_collisions else None
            if hit is None:
                return trajectory, solved, collided
            segment, pair = hit
            victim = min(segment, len(solved) - 1)  # segment k ends at solved[k]: waypoint 0 is the lead-in
            collided.append((solved[victim].index, f"in collision on the way to it: {pair}"))
            del solved[victim]

    def _with_leads(self, solved: list[_Solved]) -> np.ndarray:
        """The views' joint positions between a lead-in and a lead-out, so the end views see motion.

        The leads continue the motion over two views (one view would repeat a position that the
        linear axis's four-pose swing revisits, leaving the first view at rest).
        """
        q = np.array([s.q for s in solved])
        span = min(2, len(q) - 1)
        lead_in = q[0] - LEAD_FRACTION * (q[span] - q[0]) / span
        lead_out = q[-1] + LEAD_FRACTION * (q[-1] - q[-1 - span]) / span
        return np.vstack(
            [np.clip(lead_in, self.ik.lower, self.ik.upper), q, np.clip(lead_out, self.ik.lower, self.ik.upper)]
        )

    def _first_collision(self, trajectory: JointTrajectory) -> tuple[int, str] | None:
        """(segment, pair) of the first collision found by sampling each segment densely."""
        for k in range(len(trajectory.times) - 1):
            travel = np.max(np.abs(trajectory.positions[k + 1] - trajectory.positions[k]))
            count = max(2, int(np.ceil(travel / COLLISION_SAMPLE_STEP)))
            for t in np.linspace(trajectory.times[k], trajectory.times[k + 1], count + 1)[1:-1]:
                pair = self.robot.collision(trajectory.sample(float(t))[0])
                if pair is not None:
                    return k, pair
        return None

    def _planned(self, solved: _Solved, trajectory: JointTrajectory, waypoint: int) -> PlannedView:
        i = solved.index
        return PlannedView(
            index=i,
            view_index=solved.view_index,
            time=float(trajectory.times[waypoint]),
            position=tuple(float(x) for x in self.views.positions[i]),
            rotation=tuple(tuple(float(x) for x in row) for row in self.views.rotations[i]),
            q=tuple(float(x) for x in solved.q),
        )
