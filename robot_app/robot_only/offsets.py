"""How far a capture's robot stands from where the robot-only session's robot stood, per view.

The robot prior takes the robot at a view from the robot-only session's frames of that view
(robot_app/robot_only/prior.py). A robot that passes its views in motion never stands exactly
where it stood then: its joints trail their set-points, the camera's latency varies, and in hil
runs (the emulated controller on shared cores) the arm stands up to about 10 mrad and the linear
axis 10 mm elsewhere. The prior shifts its references by up to ``robot_prior.reach`` px onto the
capture's robot; farther than that, or with a camera that moved, its labels no longer fit.
Per pose this measures the joints' offset at the frames' timestamps (frame t of both sessions)
and the pixels where the capture's robot mask and the robot-only label disagree, and warns about
every pose whose joints stand farther off than ``robot_prior.warn_joint_offset`` or
``warn_axis_offset``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robot_app.config import Config
from robot_app.planning.robot_model import robot_spec
from robot_app.robot_only.prior import Labels, robot_labels
from robot_app.session.errors import SessionError
from robot_app.session.masks import ROBOT_MASK, read_mask, segmented_poses
from robot_app.session.store import PoseRecord, Session

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PoseOffset:
    """One capture pose against the robot-only pose of the same (pass, view) key."""

    key: str
    joint_mrad: float  # the largest |dq| of the arm joints at frame t, mrad
    axis_mm: float  # |dq| of the linear axis at frame t, mm; 0 without an axis
    disagreement: float | None  # pixels robot in just one of the robot mask and the open-jaw label, per label pixel;
    # None at a view without a label
    joint_past: bool  # an arm joint farther off than ``robot_prior.warn_joint_offset``
    axis_past: bool  # the axis farther off than ``robot_prior.warn_axis_offset``

    @property
    def exceeded(self) -> bool:
        """Past either warning threshold."""
        return self.joint_past or self.axis_past


@dataclass(frozen=True)
class RobotOffsets:
    """A capture's offsets against the robot-only session it names, for the report; where that session
    is missing, no poses and ``missing`` saying so."""

    robot_session: Path
    poses: list[PoseOffset]  # in trajectory order
    warn_joint_offset: float  # rad, the thresholds the poses were measured against
    warn_axis_offset: float  # m
    missing: str | None = None


def session_offsets(capture: Session, robot_session: Path, config: Config) -> RobotOffsets:
    """``pose_offsets`` against the robot-only session at ``robot_session``, or, where there is none, a
    ``RobotOffsets`` that says so: a report made where that session was not copied still gets made."""
    prior = config.robot_prior
    thresholds = prior.warn_joint_offset, prior.warn_axis_offset
    if not (robot_session / "manifest.json").is_file():
        missing = f"the robot-only session {robot_session} (capture.robot_session) is missing"
        return RobotOffsets(robot_session, [], *thresholds, missing)
    return RobotOffsets(robot_session, pose_offsets(capture, Session(robot_session), config), *thresholds)


def pose_offsets(capture: Session, robot_session: Session, config: Config) -> list[PoseOffset]:
    """The offset of every segmented capture pose that the robot-only session also has, in trajectory
    order, against the session's open-jaw robot labels (kept with its derived data); each pose past
    ``robot_prior.warn_joint_offset`` or ``warn_axis_offset`` is logged as a warning."""
    return measure_offsets(capture, robot_session, robot_labels(robot_session, config)["open"], config)


def measure_offsets(capture: Session, robot_session: Session, labels: Labels, config: Config) -> list[PoseOffset]:
    """``pose_offsets`` against the robot ``labels`` of the robot-only session's views."""
    names = capture.manifest["joint_names"]
    if robot_session.manifest["joint_names"] != names:
        raise SessionError(
            f"{capture.directory}: joints {names} differ from the robot-only session {robot_session.directory}'s "
            f"{robot_session.manifest['joint_names']}"
        )
    axis_joint = robot_spec(config.robot.name).axis_joint
    axis = names.index(axis_joint) if axis_joint in names else None
    references = {pose.key: pose for pose in robot_session.poses}
    offsets = [
        _offset(capture, item.pose, references[item.pose.key], labels, axis, config)
        for item in segmented_poses(capture)
        if item.pose.key in references
    ]
    for offset in (o for o in offsets if o.exceeded):
        _warn(capture, robot_session, offset)
    return offsets


def _warn(capture: Session, robot_session: Session, offset: PoseOffset) -> None:
    disagreement = "no robot label" if offset.disagreement is None else f"{100 * offset.disagreement:.0f} %"
    log.warning(
        "%s: %s stands %.1f mrad (arm) and %.1f mm (axis) from where the robot-only session %s stood (robot mask "
        "against its label: %s disagrees); the robot prior may take the robot for the object here (record the "
        "robot-only session again, at the capture's speed)",
        capture.directory,
        offset.key,
        offset.joint_mrad,
        offset.axis_mm,
        robot_session.directory,
        disagreement,
    )


def _offset(
    capture: Session,
    pose: PoseRecord,
    reference: PoseRecord,
    labels: Labels,
    axis: int | None,
    config: Config,
) -> PoseOffset:
    difference = np.abs(np.subtract(pose.frame("pose").joints, reference.frame("pose").joints))
    axis_offset = float(difference[axis]) if axis is not None else 0.0
    arm = np.delete(difference, axis) if axis is not None else difference
    label = labels.get((pose.pass_index, pose.view_index))
    disagreement = None
    if label is not None:
        mask = read_mask(capture, pose.key, ROBOT_MASK, label.shape)
        disagreement = np.count_nonzero(mask ^ label) / max(np.count_nonzero(label), 1)
    prior = config.robot_prior
    joint_past, axis_past = float(arm.max()) > prior.warn_joint_offset, axis_offset > prior.warn_axis_offset
    return PoseOffset(pose.key, 1000 * float(arm.max()), 1000 * axis_offset, disagreement, joint_past, axis_past)
