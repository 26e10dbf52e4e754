"""Where a session stands, for an operator who comes back to it: ``robot-app status SESSION``.

Read from the session's files alone (nothing connects): what it is, how far it got (poses
recorded, segmented online, refined against the still background, of those planned), what to run
next and the last warning or error its log holds, so that a session left by a stop or a fault is picked up
without reading its files.
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path

from robot_app.logs import LOG_FILE
from robot_app.planning.motion_plan import MotionPlan
from robot_app.session.masks import capture_poses, refined_keys, segmented_poses
from robot_app.session.runs import read_runs
from robot_app.session.store import Session

PROBLEM_LINE = re.compile(r"^\S+ \S+ (WARNING|ERROR|CRITICAL) ")


@dataclass(frozen=True)
class SessionStatus:
    directory: Path
    kind: str  # "object" or "robot_only"
    object_name: str | None
    backend: str
    planned: int  # capture poses the plan holds
    recorded: int
    segmented: int
    refined: int
    last_stop: str | None  # why the last run ended early; None: it ran to its end (or no run was recorded)
    last_problem: str | None  # the last warning or error of session.log

    @property
    def complete(self) -> bool:
        return self.recorded >= self.planned

    def next_step(self) -> str:
        """What to run next, as a command where there is one."""
        where = shlex.quote(str(self.directory))
        if self.kind != "object":
            if self.complete:
                return f"complete: robot-app learn-robot --session {where} learns the robot from it"
            return "incomplete: a robot-only session is not resumed; record it again (robot-app learn-robot)"
        if not self.complete:
            return f"resumable: robot-app capture --resume {where}"
        if self.segmented < self.recorded:
            return f"recorded, not all segmented: robot-app segment {where}"
        return f"complete: robot-app export {where}"


def session_status(directory: Path) -> SessionStatus:
    session = Session(directory)
    m = session.manifest
    plan = MotionPlan.load(session.directory / "plan.json")
    runs = read_runs(session.directory)
    return SessionStatus(
        directory=session.directory,
        kind=str(m["kind"]),
        object_name=m.get("object"),
        backend=str(m["backend"]),
        planned=sum(len(p.views) for p in plan.passes),
        recorded=len(capture_poses(session)),
        segmented=len(segmented_poses(session)),
        refined=len(refined_keys(session)),
        last_stop=runs[-1].stopped if runs else None,
        last_problem=_last_problem(session.directory / LOG_FILE),
    )


def status_lines(status: SessionStatus) -> list[str]:
    what = f"capture of {status.object_name!r}" if status.kind == "object" else "robot-only session"
    lines = [
        f"{status.directory}: {what}, backend {status.backend}",
        f"poses: {status.recorded} of {status.planned} recorded, {status.segmented} segmented, "
        f"{status.refined} refined against the still background",
        status.next_step(),
    ]
    if status.last_stop is not None:
        lines.append(f"last run ended early: {status.last_stop}")
    if status.last_problem is not None:
        lines.append(f"last warning or error in {LOG_FILE}: {status.last_problem}")
    return lines


def _last_problem(path: Path) -> str | None:
    if not path.is_file():
        return None
    problems = [line for line in path.read_text(errors="replace").splitlines() if PROBLEM_LINE.match(line)]
    return problems[-1] if problems else None
