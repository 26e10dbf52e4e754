"""Whether a robot-only session can serve a capture: the checks ``Capture`` runs before anything
moves, and ``robot-app check`` runs to tell the operator beforehand.

A capture takes the gripper spots and the robot labels of each (pass, view) from the robot-only
session, in the pixels of that session's frames. So the session must exist and be robot-only,
must have stood where the capture's plan stands at every view the two share, and must have been
recorded with the same camera settings.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from robot_app.capture.recorder import camera_settings
from robot_app.config import Config
from robot_app.planning.motion_plan import MotionPlan
from robot_app.session.errors import SessionError
from robot_app.session.origin import Difference, config_differences, listed_differences, matching_flags, stored_config
from robot_app.session.store import Session

RECORD_AGAIN = "record it again with these settings (robot-app learn-robot)"
PLAN_SECTIONS = frozenset({"robot", "scene", "trajectory", "ik", "planner", "motion"})  # what the plan is made of


def check_robot_session(robot_session: Path, plan: MotionPlan, config: Config) -> Session:
    """The robot-only session at ``robot_session``; ``SessionError`` saying why it cannot serve ``plan``."""
    session = Session(robot_session)  # a clear error where there is none
    kind = session.manifest["kind"]
    if kind != "robot_only":
        raise SessionError(f"{robot_session}: a {kind} session, not a robot-only one; {RECORD_AGAIN}")
    _check_same_views(session, plan, config)
    difference = camera_difference(session.manifest["camera"], config)
    if difference is not None:
        raise SessionError(
            f"{robot_session}: the robot-only session was recorded with other camera settings ({difference}), "
            f"so its gripper spots and robot labels are pixels of other frames; {RECORD_AGAIN}"
        )
    return session


def camera_difference(recorded: dict[str, float], config: Config) -> str | None:
    """How a session's camera settings differ from the configuration's; None where they are equal."""
    current = camera_settings(config)
    return None if recorded == current else f"session {recorded}, configuration {current}"


def _check_same_views(session: Session, plan: MotionPlan, config: Config) -> None:
    """The robot-only session must have stood where ``plan`` stands at every view the two share."""
    theirs, ours = MotionPlan.load(session.directory / "plan.json").view_joints(), plan.view_joints()
    shared = sorted(theirs.keys() & ours.keys())
    moved = [key for key in shared if not np.allclose(theirs[key], ours[key], atol=1e-6)]
    if moved or not shared:
        what = f"{len(moved)} of the {len(shared)} views they share differ" if shared else "they share no view"
        differing = _planning_differences(session, config)
        why, advice = "trajectory, robot or planner settings changed", RECORD_AGAIN
        if differing:
            why = listed_differences(differing)
            advice = f"give {matching_flags(differing)} to plan as it did, or {RECORD_AGAIN}"
        raise SessionError(
            f"{session.directory}: the robot-only session was planned otherwise than this capture ({what}: {why}), "
            f"so its gripper spots and robot labels would be of other poses; {advice}"
        )


def _planning_differences(session: Session, config: Config) -> list[Difference]:
    """The planning settings that differ from those the session stored (none where it stored none)."""
    theirs = stored_config(session)
    differing = [] if theirs is None else config_differences(config, theirs)
    return [d for d in differing if d[0].split(".")[0] in PLAN_SECTIONS]
