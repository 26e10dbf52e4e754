"""Where the views are held for a camera direction: the configured placement turned toward it.

The configured ellipse and the rest posture describe a camera straight ahead of the robot
(``REFERENCE_DIRECTION``, the base's x axis). A camera placed elsewhere around the robot is only
known by its rough direction, and that is enough to turn the whole placement toward it, since
none of what is turned needs a calibration: the ellipse's centre swings about the shoulder with
the camera (about the vertical by its azimuth, then up or down by its elevation), the ellipse's
plane turns to face the camera, and the rest posture turns its first joint by the azimuth. Turned
together, the views keep the reach they have in front of the robot: the shoulder sees the same
geometry, only rotated.

Only the table breaks that symmetry. A camera below swings the centre down, and the views whose
tool axis points up hold the wrist below the object: the centre is lowered only as far as keeps
the wrist clear of the table. Held above the camera's line through the shoulder, the centre sends
the wrist of the views pointing back toward the robot further out; it therefore comes closer to
the shoulder, until that farthest wrist is as far from the shoulder as in the configured placement.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from calibration_free.trajectory import ellipse_points, unit
from robot_app.config import Config
from robot_app.planning.robot_model import RobotModel

REFERENCE_DIRECTION = np.array([1.0, 0.0, 0.0])  # the camera direction the configured placement is for
WRIST_CLEARANCE = 0.05  # m, lowest wrist centre above the table top: the wrist's radius
BISECTION_STEPS = 40  # halvings in the search for the centre's distance (well below a micrometre)


@dataclass(frozen=True)
class Placement:
    """The ellipse and the rest posture the planner uses for one camera direction."""

    center: np.ndarray  # m, base frame
    axis_u: np.ndarray
    axis_v: np.ndarray
    rest: np.ndarray  # planning joints


def azimuth_elevation(direction: np.ndarray) -> tuple[float, float]:
    """Angles (rad) of ``direction`` about the vertical from the base's x axis, and above the horizon."""
    x, y, z = unit(direction)
    return float(np.arctan2(y, x)), float(np.arctan2(z, np.hypot(x, y)))


def direction_at(azimuth: float, elevation: float) -> np.ndarray:
    """The unit direction at ``azimuth`` and ``elevation`` (rad): the inverse of ``azimuth_elevation``."""
    return np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])


def turned_placement(config: Config, robot: RobotModel) -> Placement:
    """The configured placement turned toward ``trajectory.camera_direction`` (unchanged for +x)."""
    e = config.trajectory.ellipse
    camera = unit(np.array(config.trajectory.camera_direction))
    azimuth, elevation = azimuth_elevation(camera)
    turn = _about_z(azimuth) @ _about_y(elevation)
    configured = Placement(np.array(e.center), np.array(e.axis_u), np.array(e.axis_v), robot.rest)
    shoulder = _shoulder(robot, config.trajectory.axis_home)
    offset = configured.center - shoulder
    center = configured.center + (turn @ offset - offset)
    turned = Placement(center, turn @ configured.axis_u, turn @ configured.axis_v, _turned_rest(robot, azimuth))
    wrist = _wrist_length(robot)
    floor = min(_table_top(config) + WRIST_CLEARANCE, _lowest_wrist(config, configured, REFERENCE_DIRECTION, wrist))
    lowest = _lowest_wrist(config, turned, camera, wrist)
    if lowest >= floor:
        return turned
    height = center[2] + floor - lowest - shoulder[2]
    far = _farthest_wrist(offset, REFERENCE_DIRECTION, wrist)
    return replace(turned, center=shoulder + _within_reach(height, azimuth, camera, wrist, far))


def _turned_rest(robot: RobotModel, azimuth: float) -> np.ndarray:
    """The rest posture with its first joint turned by ``azimuth``, within that joint's limits (a
    camera behind the robot)."""
    rest = robot.rest.copy()
    rest[robot.joint_names.index(robot.spec.arm_joints[0])] += azimuth
    return np.clip(rest, robot.lower, robot.upper)


def _lowest_wrist(config: Config, placement: Placement, camera: np.ndarray, wrist: float) -> float:
    """The lowest height (m) the wrist centre can take over the views: at the ellipse's lowest point,
    with the tool axis as steeply up as the camera-side hemisphere allows (straight up unless the
    camera is below; then perpendicular to the camera direction)."""
    e = config.trajectory.ellipse
    points = ellipse_points(placement.center, e.semi_axes, placement.axis_u, placement.axis_v, e.n_points)
    steepest = 1.0 if camera[2] >= 0.0 else float(np.sqrt(1.0 - camera[2] ** 2))
    return float(points[:, 2].min()) - wrist * steepest


def _farthest_wrist(offset: np.ndarray, camera: np.ndarray, wrist: float) -> float:
    """The largest distance (m) from the shoulder to the wrist centre over the camera-side tool axes.

    The wrist lies ``wrist`` behind the TCP along the tool axis; it is farthest for the tool axis
    that is perpendicular to the camera direction and points back across the centre's direction.
    """
    across = float(np.linalg.norm(np.cross(offset, camera)))
    return float(np.sqrt(offset @ offset + wrist**2 + 2.0 * wrist * across))


def _within_reach(height: float, azimuth: float, camera: np.ndarray, wrist: float, far: float) -> np.ndarray:
    """The offset from the shoulder at ``height`` above it, toward ``azimuth``, as far out as keeps the
    farthest wrist within ``far`` (which grows with the horizontal distance there)."""
    toward = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
    near, out = 0.0, far
    for _ in range(BISECTION_STEPS):
        middle = 0.5 * (near + out)
        if _farthest_wrist(middle * toward + [0.0, 0.0, height], camera, wrist) <= far:
            near = middle
        else:
            out = middle
    return near * toward + np.array([0.0, 0.0, height])


def _table_top(config: Config) -> float:
    table = config.scene.table
    return table.center[2] + 0.5 * table.size[2]


def _shoulder(robot: RobotModel, axis_home: float) -> np.ndarray:
    """The second arm joint's origin at the rest posture with the axis at home: the pivot of the turns."""
    return _joint_origins(robot, axis_home)[robot.spec.arm_joints[1]]


def _wrist_length(robot: RobotModel) -> float:
    """Distance (m) from the wrist centre (the origin of the arm's second-to-last joint) to the TCP."""
    origins = _joint_origins(robot, 0.0)
    return float(np.linalg.norm(robot.tcp_pose(_rest_at(robot, 0.0)).translation - origins[robot.spec.arm_joints[-2]]))


def _joint_origins(robot: RobotModel, axis_home: float) -> dict[str, np.ndarray]:
    pin.forwardKinematics(robot.model, robot.data, _rest_at(robot, axis_home))
    return {name: robot.data.oMi[robot.model.getJointId(name)].translation.copy() for name in robot.spec.arm_joints}


def _rest_at(robot: RobotModel, axis_home: float) -> np.ndarray:
    q = robot.rest.copy()
    if robot.axis_index is not None:
        q[robot.axis_index] = axis_home
    return q


def _about_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _about_y(elevation: float) -> np.ndarray:
    """The rotation that lifts the x axis by ``elevation`` toward z."""
    c, s = np.cos(elevation), np.sin(elevation)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
