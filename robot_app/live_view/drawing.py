"""What a session looks like in the view: each pose, its masks, the FRI link and the warnings, drawn
into the session's recording. The live view and the replay draw through this one class, so both
look the same.

Everything of a pose is drawn at its frames' timestamps (``capture_time``) and at its place in the
trajectory (``pose``); the jaw frames of a robot-only session, a second visit of a view that is
already on the ``pose`` timeline, only at their timestamps. The link's statistics and the
warnings belong to no frame: they are drawn at the newest pose drawn (before the first, on the
viewer's own log clock only).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import rerun as rr

from calibration_free.robot_net.synthesis import OBJECT, ROBOT
from drivers.fri.link_statistics import LinkStatistics
from drivers.fri.protocol import FriQuality
from robot_app.live_view.layout import (
    AXIS,
    CAMERA,
    CAPTURE_TIME,
    GRIPPER_OPENING,
    GRIPPER_STATUS,
    IMAGE,
    JOINTS,
    LATENCY,
    LINK,
    MASKS,
    POSE,
    SPOT,
    SPOT_COLOUR,
    WARNINGS,
    annotation_context,
)
from robot_app.live_view.view_sphere import ViewSphere
from robot_app.planning.motion_plan import MotionPlan
from robot_app.planning.robot_model import robot_spec
from robot_app.robot_only.spots import Spots, load_spots, nearest_spot
from robot_app.session.errors import SessionError
from robot_app.session.masks import JAWS_SUFFIX, ROBOT_MASK, SegmentedPose, object_mask, read_mask
from robot_app.session.origin import stored_config
from robot_app.session.store import PoseRecord, Session

log = logging.getLogger(__name__)

JPEG_QUALITY = 85  # the frames travel to a browser, 30 kB instead of 900 kB at 736x414; the masks stay exact


def shown_role(pose: PoseRecord) -> str:
    """The frame of a pose that the camera view shows."""
    return "jaws_closed" if pose.key.endswith(JAWS_SUFFIX) else "pose"


def pose_labels(session: Session, item: SegmentedPose, size: tuple[int, int]) -> np.ndarray:
    """The pose's robot and object masks as one class-id image (the object over the robot), as the report draws them."""
    labels = np.zeros(size, np.uint8)
    labels[read_mask(session, item.pose.key, ROBOT_MASK, size)] = ROBOT
    labels[object_mask(session, item, size)] = OBJECT
    return labels


class SessionDrawing:
    def __init__(self, recording: rr.RecordingStream, session: Session, plan: MotionPlan) -> None:
        self.recording, self.session = recording, session
        self._config = stored_config(session)
        camera = session.manifest["camera"]
        self._size = (int(camera["height"]), int(camera["width"]))
        names = list(session.manifest["joint_names"])
        axis_joint = robot_spec(plan.robot).axis_joint
        self._axis = names.index(axis_joint) if axis_joint in names else None
        self._arm = [k for k in range(len(names)) if k != self._axis]
        recording.log(JOINTS, rr.SeriesLines(names=[names[k] for k in self._arm]), static=True)
        self._spots: Spots | None = None
        self._newest: tuple[int, int | None] | None = None  # timestamp and pose index of the newest pose drawn
        recording.log(CAMERA, annotation_context(), static=True)
        direction = None if self._config is None else np.array(self._config.trajectory.camera_direction)
        self.sphere = ViewSphere(recording, plan, direction)

    def pose(self, pose: PoseRecord, image: np.ndarray | None) -> None:
        """The pose's joints, axis and gripper at each of its frames, then its shown frame."""
        index = None if pose.key.endswith(JAWS_SUFFIX) else pose.index
        for frame in pose.frames:
            self._at(frame.timestamp_ns, index)
            self.recording.log(JOINTS, rr.Scalars([frame.joints[k] for k in self._arm]))
            if self._axis is not None:
                self.recording.log(AXIS, rr.Scalars(frame.joints[self._axis]))
            self.recording.log(GRIPPER_OPENING, rr.Scalars(frame.gripper_opening))
            self.recording.log(GRIPPER_STATUS, rr.Scalars(frame.gripper_status))
        self._at(pose.frame(shown_role(pose)).timestamp_ns, index)
        if image is not None:
            self.recording.log(IMAGE, rr.Image(image).compress(jpeg_quality=JPEG_QUALITY))
        self.sphere.visited((pose.pass_index, pose.view_index))
        self._newest = (pose.frame(shown_role(pose)).timestamp_ns, index)

    def masks(self, item: SegmentedPose) -> None:
        """The pose's masks over its frame, and its gripper spot, at the time of the frame they segment."""
        pose = item.pose
        self._at(pose.frame("pose").timestamp_ns, pose.index)
        self.recording.log(MASKS, rr.SegmentationImage(pose_labels(self.session, item, self._size)))
        spot = nearest_spot(self._spot_table(), pose.pass_index, pose.view_index)
        if spot is not None:
            self.recording.log(SPOT, rr.Points2D([spot], radii=6.0, colors=SPOT_COLOUR, labels=["gripper spot"]))
        self.sphere.segmented((pose.pass_index, pose.view_index))

    def link(self, statistics: LinkStatistics, quality: FriQuality | None) -> None:
        if not self._at_newest():
            return
        self.recording.log(f"{LINK}/answer_rate_percent", rr.Scalars(100 * statistics.answer_rate))
        self.recording.log(f"{LINK}/missed_cycles", rr.Scalars(statistics.missed))
        if quality is not None:
            self.recording.log(f"{LINK}/quality", rr.Scalars(int(quality)))
        for name in ("median", "p99", "max"):
            value = getattr(statistics, f"latency_{name}_ms")
            if np.isfinite(value):
                self.recording.log(f"{LATENCY}/{name}", rr.Scalars(value))

    def warning(self, level: int, text: str) -> None:
        if not self._at_newest():
            self.recording.disable_timeline(CAPTURE_TIME)
            self.recording.disable_timeline(POSE)
        self.recording.log(WARNINGS, rr.TextLog(text, level=_text_level(level)))

    def _at(self, timestamp_ns: int, pose_index: int | None) -> None:
        self.recording.set_time(CAPTURE_TIME, duration=np.timedelta64(timestamp_ns, "ns"))
        if pose_index is None:
            self.recording.disable_timeline(POSE)
        else:
            self.recording.set_time(POSE, sequence=pose_index)

    def _at_newest(self) -> bool:
        if self._newest is None:
            return False
        self._at(*self._newest)
        return True

    def _spot_table(self) -> Spots:
        """The spots of the robot-only session the capture was segmented with, read when the first masks are
        drawn (the segmentation has taken them by then); empty for a robot-only session or when that session
        is not where the capture's configuration says."""
        if self._spots is None:
            self._spots = {}
            if self.session.manifest["kind"] == "object" and self._config is not None:
                try:
                    self._spots = load_spots(Path(self._config.capture.robot_session), self._config)
                except SessionError as missing:
                    log.info("live view: no gripper spots (%s)", missing)
        return self._spots


def _text_level(level: int) -> str:
    """A ``logging`` level as the viewer's text log shows it."""
    if level >= logging.CRITICAL:
        return rr.TextLogLevel.CRITICAL
    if level >= logging.ERROR:
        return rr.TextLogLevel.ERROR
    return rr.TextLogLevel.WARN if level >= logging.WARNING else rr.TextLogLevel.INFO
