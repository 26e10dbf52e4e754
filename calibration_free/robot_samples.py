"""Robot masks from a robot-only recording: the training material of the robot network (section 3.2).

With no object in the gripper, everything that moves is robot: the motion mask of a view's flow
triple is its robot mask (the linear-axis offset makes every part move). The still arm with the
jaws moved gives the view's gripper spot. No human label anywhere.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from calibration_free.gripper_spots import GripperSpot, gripper_mask, gripper_spot
from calibration_free.image_checks import check_image
from calibration_free.motion_mask import MotionMaskSettings, motion_mask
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
    min_part_area: float,
    rng: np.random.Generator,
) -> RobotSample:
    """The robot mask of ``triple``'s middle frame and the spot from the open/closed ``jaws`` frames."""
    previous, current, following = (
        check_image(f, name) for f, name in zip(triple, ("prev", "pose", "next"), strict=True)
    )
    moving = motion_mask(current, flow.pair(previous, current, following), settings)
    if moving.flagged:
        raise UnusableViewError(f"{key}: only {100 * moving.moving_fraction:.2f}% of the pixels moved")
    # the jaws cover a few hundred pixels, far below a moving frame's fraction: no fraction test
    # here; gripper_spot drops the parts smaller than min_part_area instead
    jaw_motion = gripper_mask(flow, jaws[0], jaws[1], replace(settings, min_moving_fraction=0.0))
    return RobotSample(key, current, moving.mask, gripper_spot(jaw_motion.mask, rng, min_part_area))
