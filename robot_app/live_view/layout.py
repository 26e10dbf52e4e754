"""Where each thing goes in the view: the entity paths, the two timelines and the viewer's layout.

Live and replayed sessions use the same paths, so one layout (the blueprint) shows both. The
capture's own timeline is ``capture_time``, the frames' timestamps (monotonic, or simulated
time); ``pose`` steps through the views of the trajectory, one value per pose.
"""

from __future__ import annotations

import rerun as rr
import rerun.blueprint as rrb

from calibration_free.robot_net.synthesis import BACKGROUND, OBJECT, ROBOT
from robot_app.export.contact_sheet import COLOURS

APPLICATION_ID = "robot-app"
CAPTURE_TIME = "capture_time"  # the frames' timestamps
POSE = "pose"  # the view's position in the whole trajectory (PoseRecord.index)

CAMERA = "camera"
IMAGE = "camera/image"  # the pose's frame (the still arm's jaws-closed frame for a robot-only session's spots)
MASKS = "camera/masks"  # robot and object mask of the pose, as the class ids below
SPOT = "camera/spot"  # the gripper spot of the view, from the robot-only session
SPHERE = "view_sphere"  # tool axes of the views on the unit sphere, per pass a little further out
PLANNED = "view_sphere/planned"
VISITED = "view_sphere/visited"
SEGMENTED = "view_sphere/segmented"
CURRENT = "view_sphere/current"
CAMERA_DIRECTION = "view_sphere/camera"
JOINTS = "robot/joints"  # the arm's joints, one series each, rad
AXIS = "robot/axis"  # the linear axis, m
GRIPPER_OPENING = "gripper/opening"  # m between the pads
GRIPPER_STATUS = "gripper/object_status"  # gOBJ: 0 moving, 1 contact opening, 2 holding, 3 at target
LINK = "link"  # the FRI link: quality, answer rate, missed cycles, latency
LATENCY = "link/latency_ms"
WARNINGS = "warnings"

SPOT_COLOUR = (255, 220, 0)
PLANNED_COLOUR = (150, 150, 150)
VISITED_COLOUR = (60, 120, 230)
SEGMENTED_COLOUR = COLOURS[OBJECT]


def annotation_context() -> rr.AnnotationContext:
    """The mask's class ids as the report colours them: object green, robot red."""
    return rr.AnnotationContext(
        [
            rr.AnnotationInfo(BACKGROUND, "background", (0, 0, 0, 0)),
            rr.AnnotationInfo(ROBOT, "robot", (*COLOURS[ROBOT], 120)),
            rr.AnnotationInfo(OBJECT, "object", (*COLOURS[OBJECT], 120)),
        ]
    )


def blueprint() -> rrb.Blueprint:
    """The camera with its masks and the warnings on the left; the view sphere and the signals on the right."""
    signals = rrb.Grid(
        rrb.TimeSeriesView(name="joints (rad)", origin=JOINTS),
        rrb.TimeSeriesView(name="linear axis (m)", origin=AXIS),
        rrb.TimeSeriesView(name="gripper opening (m)", origin=GRIPPER_OPENING),
        rrb.TimeSeriesView(name="object status (gOBJ)", origin=GRIPPER_STATUS),
        rrb.TimeSeriesView(name="FRI link", origin=LINK, contents=["$origin/**", f"- {LATENCY}/**"]),
        rrb.TimeSeriesView(name="FRI latency (ms)", origin=LATENCY),
        grid_columns=2,
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(name="camera", origin=CAMERA),
                rrb.TextLogView(name="warnings", origin=WARNINGS),
                row_shares=[3, 1],
            ),
            rrb.Vertical(rrb.Spatial3DView(name="view sphere", origin=SPHERE), signals, row_shares=[1, 1]),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=CAPTURE_TIME),
    )
