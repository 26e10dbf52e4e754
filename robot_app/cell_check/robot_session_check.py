"""The robot-only session's line: ``capture.robot_session`` is there and can serve a capture planned now
(``robot_app.capture.robot_session``: robot-only, planned as the current plan, the same camera settings).

The current plan is planned as a capture plans it, which takes a few seconds for the full trajectory.
"""

from __future__ import annotations

from pathlib import Path

from robot_app.capture.robot_session import check_robot_session
from robot_app.cell_check.check_line import CheckLine, fail, ok
from robot_app.config import Config
from robot_app.planning.motion_plan import PlanningError
from robot_app.planning.planner import Planner
from robot_app.session.errors import SessionError


def check_session(config: Config) -> CheckLine:
    path = Path(config.capture.robot_session)
    subject = f"robot-only session ({path})"
    try:
        plan = Planner(config).plan(views_per_pass=config.recording.poses)
        session = check_robot_session(path, plan, config)
    except PlanningError as error:
        return CheckLine(subject, (fail(f"the current plan fails: {error}", "robot-app plan shows why"),))
    except SessionError as error:
        todo = f"record it: robot-app learn-robot --backend {config.backend} (docs/hardware.md)"
        return CheckLine(subject, (fail(str(error), todo),))
    camera = session.manifest["camera"]
    found = (
        f"{len(session.poses)} poses, planned as the current plan, camera {camera['width']}x{camera['height']} "
        f"at {camera['fps']:g} frames/s as configured"
    )
    return CheckLine(subject, (ok(found),))
