"""Robot masks from a robot-only recording: the training material of the robot network (section 3.2).

With no object in the gripper, everything that moves is robot. A view's flow triple says where
its frame moved (the union of the two directions' motion masks, which keeps the links that move
in one interval only); the robot is then what differs from the session's still background
(``calibration_free.masks.still_background``), taken over every view from those frames where they
were still. Against the background the label is sharper than a motion mask, which drops
one-interval links and bleeds at the edges. The still arm with the jaws moved gives the view's
gripper spot; where the jaws are seen end-on and show no motion, the view keeps its label without
a spot (the robot prior uses it, training does not). No human label anywhere.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from calibration_free.flow.base import OpticalFlow
from calibration_free.image_checks import check_image
from calibration_free.masks.gripper_spots import GripperSpot, JawSettings, NoGripperMotionError, jaw_spot
from calibration_free.masks.motion import MotionMaskSettings, motion_mask
from calibration_free.masks.still_background import StillBackgroundSettings, changed, still_background

ANCHOR_SHARE = 0.5  # a pixel that changed in this share of the views is the robot's (its base): nothing else stays so


class UnusableViewError(ValueError):
    """A view without enough motion for a robot mask."""


@dataclass(frozen=True)
class RobotSample:
    key: str  # the pose it came from
    image: np.ndarray  # HxWx3 uint8, the frame t of the triple
    robot: np.ndarray  # HxW bool, where the frame moved; the robot label once ``background_labels`` took it
    spot: GripperSpot | None  # None: the jaws showed no motion at this view (no training, no spot table)
    closed_image: np.ndarray | None = None  # HxWx3 uint8, the same view still with the jaws closed
    closed_robot: np.ndarray | None = None  # HxW bool, its label (from the still background: a still frame has no flow)

    def with_closed_jaws(self) -> RobotSample:
        """The view as its closed-jaw frame shows it: jaws nearly shut, as on a small object."""
        if self.closed_image is None or self.closed_robot is None:
            raise ValueError(f"{self.key}: no labelled closed-jaw frame")
        return replace(self, image=self.closed_image, robot=self.closed_robot, closed_image=None, closed_robot=None)


def robot_sample(
    key: str,
    flows: tuple[OpticalFlow, OpticalFlow],
    triple: tuple[np.ndarray, np.ndarray, np.ndarray],
    jaws: tuple[np.ndarray, np.ndarray],
    settings: MotionMaskSettings,
    jaw: JawSettings,
    rng: np.random.Generator,
) -> RobotSample:
    """Where ``triple``'s middle frame moved (its robot until ``background_labels``), the spot from
    the open/closed ``jaws`` frames (None when the jaws did not move visibly), and the closed frame.

    ``flows`` are the moving frames' flow and the jaw frames' (the jaws move a few px only, which
    may need a finer flow). The spot is found on the motion mask of ``settings``, as every other
    motion mask of the method, whose spots the evaluation checked; where it moved is the union of
    the same flow's two directions.
    """
    flow, jaw_flow = flows
    previous, current, following = (
        check_image(f, name) for f, name in zip(triple, ("prev", "pose", "next"), strict=True)
    )
    pair = flow.pair(previous, current, following)
    moving = motion_mask(current, pair, settings)
    if moving.flagged:
        raise UnusableViewError(f"{key}: only {100 * moving.moving_fraction:.2f}% of the pixels moved")
    union = settings.mode == "union"
    moved = moving.mask if union else motion_mask(current, pair, settings.model_copy(update={"mode": "union"})).mask
    try:
        spot: GripperSpot | None = jaw_spot(jaw_flow, *jaws, moving.mask, settings, jaw, rng)
    except NoGripperMotionError:
        spot = None  # the label still tells the robot prior where the robot is at this view
    return RobotSample(key, current, moved, spot, closed_image=check_image(jaws[1], "jaws_closed"))


def background_labels(samples: list[RobotSample], settings: StillBackgroundSettings) -> list[RobotSample]:
    """Each sample's robot becomes what changed against the still background of all samples (their
    motion masks say where each frame moved), and so does its closed-jaw frame's; of that change,
    only what hangs together with the robot's base, changed in most views, and with the view's
    jaws (``attached``): a person walking past changes the view too. A spot found on something
    apart from the robot (that person moving between the jaw frames) is no spot."""
    background = still_background([s.image for s in samples], [s.robot for s in samples])
    changes = [changed(s.image, background, settings.threshold) for s in samples]
    base = np.mean(changes, axis=0) >= ANCHOR_SHARE
    labelled = []
    for s, change in zip(samples, changes, strict=True):
        spot = s.spot if s.spot is not None and (attached(change, base) & s.spot.mask).any() else None
        anchor = base | spot.mask if spot is not None else base
        closed = None
        if s.closed_image is not None:
            closed = attached(changed(s.closed_image, background, settings.threshold), anchor)
        labelled.append(replace(s, robot=attached(change, anchor), spot=spot, closed_robot=closed))
    return labelled


def attached(change: np.ndarray, anchor: np.ndarray) -> np.ndarray:
    """The parts of ``change`` that touch ``anchor`` (the robot's base, where nearly every view
    changed, and the view's jaws): the arm is one body hanging from its base and holding the jaws;
    what moves apart from it (a person, a door) is not robot. ``change`` as it is when nothing touches."""
    _, parts = cv2.connectedComponents(change.astype(np.uint8), connectivity=8)
    touching = np.unique(parts[anchor & change])
    touching = touching[touching > 0]
    return np.isin(parts, touching) if touching.size else change
