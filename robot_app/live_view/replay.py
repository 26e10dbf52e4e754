"""``robot-app view SESSION``: a recorded session replayed from its files into the live view's layout.

Every pose's frame, joints and gripper, every segmented pose's masks, the last run's FRI link
statistics and the warnings and errors of ``session.log``: what the live view showed while the
session was recorded, less what only the live arm could tell (the link's quality over time).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import rerun as rr

from robot_app.live_view.drawing import SessionDrawing, shown_role
from robot_app.live_view.layout import APPLICATION_ID, blueprint
from robot_app.live_view.target import ViewSink
from robot_app.logs import LOG_FILE
from robot_app.planning.motion_plan import MotionPlan
from robot_app.session.masks import segmented_poses
from robot_app.session.runs import describe, read_runs
from robot_app.session.status import PROBLEM_LINE
from robot_app.session.store import Session


@dataclass(frozen=True)
class Replayed:
    poses: int
    segmented: int
    where: str  # what the operator opens to see it


def replay_session(directory: Path, sink: ViewSink) -> Replayed:
    session = Session(directory)
    plan = MotionPlan.load(directory / "plan.json")
    recording = rr.RecordingStream(APPLICATION_ID)
    where = sink.connect(recording, directory.name, blueprint())
    recording.send_recording_name(directory.name)
    drawing = SessionDrawing(recording, session, plan)
    for pose in session.poses:
        drawing.pose(pose, session.image(pose.key, shown_role(pose)))
    segmented = segmented_poses(session)
    for item in segmented:
        drawing.masks(item)
    runs = read_runs(directory)
    if runs and runs[-1].fri is not None:
        drawing.link(runs[-1].fri, None)
    for run in runs:
        for line in describe(run):
            drawing.warning(logging.INFO, f"run of {run.started}: {line}")
    for level, line in _problems(directory / LOG_FILE):
        drawing.warning(level, line)
    recording.disconnect()
    return Replayed(len(session.poses), len(segmented), where)


def _problems(path: Path) -> list[tuple[int, str]]:
    """The warnings and errors of a session log, with their levels."""
    if not path.is_file():
        return []
    lines = path.read_text(errors="replace").splitlines()
    return [(logging.getLevelName(m.group(1)), line) for line in lines if (m := PROBLEM_LINE.match(line))]
