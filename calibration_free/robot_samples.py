"""Robot masks from a robot-only recording: the training material of the robot network (section 3.2).

With no object in the gripper, everything that moves is robot: the motion mask of a view's flow
triple is its robot mask (the linear-axis offset makes every part move). Some links move in only one
of the triple's two intervals, so a robot label wants the union of the two directions, which also
takes in the flow's stray patches on the wall: parts much smaller than the largest are dropped.
The still arm with the jaws moved gives the view's gripper spot. No human label anywhere.
The flow mask's border bleeds a few pixels into the background; ``eroded`` takes them off before
the robot is pasted elsewhere, so the recording's wall is not taught as robot.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from calibration_free.components import drop_minor_components
from calibration_free.gripper_spots import GripperSpot, JawSettings, jaw_spot
from calibration_free.image_checks import check_image
from calibration_free.motion_mask import MotionMaskSettings, motion_mask, shrunk
from calibration_free.optical_flow import OpticalFlow


class UnusableViewError(ValueError):
    """A view without enough motion for a robot mask."""


@dataclass(frozen=True)
class RobotSample:
    key: str  # the pose it came from
    image: np.ndarray  # HxWx3 uint8, the frame t of the triple
    robot: np.ndarray  # HxW bool, what moved
    spot: GripperSpot


def robot_sample(
    key: str,
    flow: OpticalFlow,
    triple: tuple[np.ndarray, np.ndarray, np.ndarray],
    jaws: tuple[np.ndarray, np.ndarray],
    settings: MotionMaskSettings,
    jaw: JawSettings,
    rng: np.random.Generator,
    min_part: float = 0.0,
) -> RobotSample:
    """The robot mask of ``triple``'s middle frame and the spot from the open/closed ``jaws`` frames.

    Components of the mask under ``min_part`` times the largest one's area are dropped.
    """
    previous, current, following = (
        check_image(f, name) for f, name in zip(triple, ("prev", "pose", "next"), strict=True)
    )
    moving = motion_mask(current, flow.pair(previous, current, following), settings)
    if moving.flagged:
        raise UnusableViewError(f"{key}: only {100 * moving.moving_fraction:.2f}% of the pixels moved")
    robot = drop_minor_components(moving.mask, min_part)
    return RobotSample(key, current, robot, jaw_spot(flow, *jaws, robot, settings, jaw, rng))


def eroded(sample: RobotSample, erosion: float) -> RobotSample:
    """``sample`` with its robot mask shrunk by ``erosion`` px (at 736x414, scaled to its size)."""
    return replace(sample, robot=shrunk(sample.robot, erosion))
