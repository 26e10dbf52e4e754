"""Where the views are held for a camera direction: the configured placement turned toward it.

The configured ellipse and the rest posture describe a camera straight ahead of the robot
(``REFERENCE_DIRECTION``, the base's x axis). A camera placed elsewhere around the robot is only
known by its rough direction, and that is enough to turn the whole placement toward it, since
none of what is turned needs a calibration: the ellipse's centre swings about the shoulder's
vertical axis and its plane turns to face the camera, and the rest posture turns its first joint
by the same azimuth. That azimuth turn is a symmetry of the arm (joint 1), so the views keep the
reach they have in front of the robot.

Elevation is not a symmetry (the table is below), so the centre is treated by what the views
need: a camera above or below sends a quarter of the views' tool axes past the vertical, back
toward the robot, with the wrist beyond the object. The centre therefore comes closer to the
shoulder by as much as a rotation of the elevation about it would bring it, and rises as well
when the camera is above (those views hold the wrist below the object, toward the table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from calibration_free.trajectory import unit
from robot_app.config import Config
from robot_app.planning.robot_model import RobotModel

REFERENCE_DIRECTION = np.array([1.0, 0.0, 0.0])  # the camera direction the configured placement is for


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


def turned_placement(config: Config, robot: RobotModel) -> Placement:
    """The configured placement turned toward ``trajectory.camera_direction`` (unchanged for +x)."""
    e = config.trajectory.ellipse
    azimuth, elevation = azimuth_elevation(np.array(config.trajectory.camera_direction))
    turn = _about_z(azimuth) @ _about_y(elevation)
    shoulder = _shoulder(robot, config.trajectory.axis_home)
    offset = np.array(e.center) - shoulder
    approached = _about_y(abs(elevation)) @ offset
    if elevation < 0.0:
        approached[2] = offset[2]  # a camera below: the centre comes closer but keeps clear of the table
    center = np.array(e.center) + (_about_z(azimuth) @ approached - offset)
    rest = robot.rest.copy()
    rest[robot.joint_names.index(robot.spec.arm_joints[0])] += azimuth
    return Placement(center, turn @ np.array(e.axis_u), turn @ np.array(e.axis_v), rest)


def _shoulder(robot: RobotModel, axis_home: float) -> np.ndarray:
    """The second arm joint's origin at the rest posture with the axis at home: the pivot of the turns."""
    q = robot.rest.copy()
    if robot.axis_index is not None:
        q[robot.axis_index] = axis_home
    pin.forwardKinematics(robot.model, robot.data, q)
    return robot.data.oMi[robot.model.getJointId(robot.spec.arm_joints[1])].translation.copy()


def _about_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _about_y(elevation: float) -> np.ndarray:
    """The rotation that lifts the x axis by ``elevation`` toward z."""
    c, s = np.cos(elevation), np.sin(elevation)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
