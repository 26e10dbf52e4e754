"""Where on the view sphere the robot is: the planned views, those visited and those segmented.

Each view is drawn at its tool axis on the unit sphere, as ``robot-app plan --plot`` draws it;
the second pass shares the first pass's axes, so it sits a little further out to show both.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from robot_app.live_view.layout import (
    CAMERA_DIRECTION,
    CURRENT,
    PLANNED,
    PLANNED_COLOUR,
    SEGMENTED,
    SEGMENTED_COLOUR,
    VISITED,
    VISITED_COLOUR,
)
from robot_app.planning.motion_plan import MotionPlan

PASS_SHIFT = 0.04  # radius added per pass
RADIUS = 0.015  # of a view's point
View = tuple[int, int]  # (pass, view index within it)


class ViewSphere:
    def __init__(self, recording: rr.RecordingStream, plan: MotionPlan, camera_direction: np.ndarray | None) -> None:
        """``camera_direction``: the configured rough direction of the camera, drawn as an arrow when known."""
        self._recording = recording
        self._points: dict[View, np.ndarray] = {
            (k, v.view_index): np.array(v.rotation)[:, 2] * (1.0 + PASS_SHIFT * k)
            for k, p in enumerate(plan.passes)
            for v in p.views
        }
        self._visited: list[View] = []
        self._segmented: list[View] = []
        planned = np.array(list(self._points.values())).reshape(-1, 3)
        recording.log(PLANNED, rr.Points3D(planned, radii=RADIUS, colors=PLANNED_COLOUR), static=True)
        if camera_direction is not None:
            arrow = 1.4 * camera_direction / np.linalg.norm(camera_direction)
            recording.log(CAMERA_DIRECTION, rr.Arrows3D(vectors=[arrow], labels=["camera"]), static=True)

    def visited(self, view: View) -> None:
        """The robot is at ``view`` now (at the recording's current time)."""
        if view not in self._points:
            return
        if view not in self._visited:
            self._visited.append(view)
        self._log(VISITED, self._visited, VISITED_COLOUR)
        self._recording.log(CURRENT, rr.Points3D([self._points[view]], radii=3 * RADIUS, colors=VISITED_COLOUR))

    def segmented(self, view: View) -> None:
        if view in self._points and view not in self._segmented:
            self._segmented.append(view)
            self._log(SEGMENTED, self._segmented, SEGMENTED_COLOUR)

    def _log(self, path: str, views: list[View], colour: tuple[int, int, int]) -> None:
        points = np.array([self._points[v] for v in views]).reshape(-1, 3)
        self._recording.log(path, rr.Points3D(points, radii=1.5 * RADIUS, colors=colour))
