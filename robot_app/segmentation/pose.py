"""Segmenting recorded poses: flow, motion mask, robot mask, object mask, post-processing.

Shared by the online worker (while a capture runs) and the offline ``robot-app segment``; it
reads a pose's frames from the session and writes its masks next to them (robot_app/pose_masks).
Poses go through in order, overlapped on the machine's cores: the next pose's frames are read
while this one is segmented, and the robot network runs beside the flow (it needs only frame t).
OpenCV and torch release the GIL, so threads suffice. The robot prior (robot_app/robot_only/prior.py)
corrects the network's mask in the network's thread. ``timer`` adds up each stage's own time
(for the benchmark and for tuning); overlapped stages add up to more than the time per pose.
What moved is, online (``still_background.online``), what differs from the robot-only session's
still background in the frame's light (``reference``), else the flow's motion mask (the paper's
form); online too, the flow's motion mask at a pose that background does not match (each such
pose is counted, the first warned of). Given a capture's own still background, the change against
it (the refinement, robot_app/segmentation/refinement.py). The flow always flags poses without motion.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np

from calibration_free.flow.registry import create_flow
from calibration_free.masks.motion import MotionMask, motion_mask
from calibration_free.masks.object import RobotSegmenter, segment_object
from calibration_free.masks.reference_change import against_reference
from calibration_free.masks.still_background import against_background
from robot_app.config import Config
from robot_app.robot_network import load_segmenter
from robot_app.robot_only.prior import NO_PRIOR, RobotPrior
from robot_app.robot_only.sensor_noise import noise_adapted
from robot_app.robot_only.spots import Spots, nearest_spot
from robot_app.robot_only.still_background import robot_only_background
from robot_app.robot_only.tables import load_view_tables
from robot_app.session.masks import MOTION_MASK, OBJECT_MASK, OBJECT_MASK_RAW, ROBOT_MASK, write_pose_masks
from robot_app.session.store import ROLES_TRIPLE, PoseRecord, Session
from robot_app.stage_timer import StageTimer

log = logging.getLogger(__name__)
STAGES = ("read", "flow", "motion_mask", "robot_network", "robot_prior", "change", "object_mask", "write")
Triple = tuple[np.ndarray, np.ndarray, np.ndarray]


class PoseSegmentation:
    def __init__(
        self,
        config: Config,
        robot: RobotSegmenter,
        spots: Spots,
        background: np.ndarray | None = None,
        prior: RobotPrior = NO_PRIOR,
        reference: np.ndarray | None = None,
        reference_source: str = "",
    ) -> None:
        self.flow = create_flow(config.flow)
        self.motion_settings = config.motion_mask
        self.postprocess = config.postprocess
        self.robot = robot
        self.spots = spots
        self.prior = prior
        self.background = background
        self.reference = reference
        self.reference_source = reference_source
        self.fallbacks: list[str] = []  # the poses whose online reference did not match, in order
        self.still_background = config.still_background
        self.timer = StageTimer(STAGES)

    @classmethod
    def from_config(cls, config: Config, background: np.ndarray | None = None) -> PoseSegmentation:
        """With the configured robot network, and the spots, the robot prior and (online) the still
        background of ``capture.robot_session``; its thresholds as that session's noise asks."""
        robot_session = Path(config.capture.robot_session)
        config = noise_adapted(config, Session(robot_session))
        r = config.robot_seg
        robot = load_segmenter(config, Path(r.model), object_class=False, torchscript=r.torchscript)
        spots, prior = load_view_tables(robot_session, config)
        online = background is None and config.still_background.online
        reference = robot_only_background(Session(robot_session), config) if online else None
        return cls(config, robot.robot_mask, spots, background, prior, reference, str(robot_session))

    def segment(self, session: Session, poses: Sequence[PoseRecord]) -> Iterator[PoseRecord]:
        """Write each pose's masks, in order, yielding each pose once its masks are written; a failure
        is raised at the pose it concerns, after every earlier pose's masks."""
        if not poses:
            return
        with ThreadPoolExecutor(max_workers=2, thread_name_prefix="segmentation") as pool:
            frames = pool.submit(self._read, session, poses[0])
            for index, pose in enumerate(poses):
                started = time.perf_counter()
                triple = frames.result()
                if index + 1 < len(poses):
                    frames = pool.submit(self._read, session, poses[index + 1])
                self._segment(session, pose, triple, pool.submit(self._robot, pose, triple[1]), started)
                yield pose

    def _read(self, session: Session, pose: PoseRecord) -> Triple:
        with self.timer("read"):
            return tuple(session.image(pose.key, role) for role in ROLES_TRIPLE)  # type: ignore[return-value]

    def _robot(self, pose: PoseRecord, frame: np.ndarray) -> np.ndarray:
        """The network's robot mask, corrected by the robot prior (both beside the flow)."""
        with self.timer("robot_network"):
            mask = self.robot(frame)
        with self.timer("robot_prior"):
            return self.prior.limit(mask, pose, frame)

    def _segment(self, session: Session, pose: PoseRecord, triple: Triple, robot: Future, started: float) -> None:
        current = triple[1]
        with self.timer("flow"):
            pair = self.flow.pair(*triple)
        with self.timer("motion_mask"):
            motion = motion_mask(current, pair, self.motion_settings)
        robot_mask = robot.result()
        with self.timer("change"):
            moving, fell_back = self._moving(pose, motion, current, robot_mask)
        with self.timer("object_mask"):
            spot = nearest_spot(self.spots, pose.pass_index, pose.view_index)
            settings = self.postprocess
            if spot is None:  # no spot to keep components near
                settings = settings.model_copy(update={"keep_near_spot": False})
            result = segment_object(current, moving, lambda _: robot_mask, spot or (0.0, 0.0), settings)
        with self.timer("write"):
            masks = {
                OBJECT_MASK: result.mask,
                OBJECT_MASK_RAW: result.raw,
                ROBOT_MASK: robot_mask,
                MOTION_MASK: motion.mask,
            }
            seconds = time.perf_counter() - started
            refined = self.background is not None
            write_pose_masks(session.directory, pose.key, masks, result.flagged, seconds, refined, fell_back)

    def _moving(
        self, pose: PoseRecord, motion: MotionMask, frame: np.ndarray, robot_mask: np.ndarray
    ) -> tuple[MotionMask, bool]:
        """What the object is taken from: the change against a still background where one is given;
        and whether the online form fell back to the flow's motion mask at this pose."""
        if self.background is not None:
            return against_background(motion, frame, self.background, self.still_background.threshold), False
        if self.reference is None:
            return motion, False
        online = against_reference(motion, frame, self.reference, robot_mask, self.still_background)
        if online.fell_back:
            self._fell_back(pose, online.unexplained)
        return online.moving, online.fell_back

    def _fell_back(self, pose: PoseRecord, unexplained: float) -> None:
        """Count a pose the robot-only session's background does not match, and warn at the first:
        the operator should know the online masks are the paper's form there, and how to get ours back."""
        self.fallbacks.append(pose.key)
        if len(self.fallbacks) > 1:
            return
        log.warning(
            "the robot-only session %s no longer matches pose %s: %.0f %% of the view away from the robot and what "
            "moved differs from its background (the camera moved, or the scene behind the robot or its light "
            "changed); there, and at every pose it does not match, the online masks take the flow's motion mask "
            "instead (the paper's form, poorer); record the robot-only session again",
            self.reference_source,
            pose.key,
            100 * unexplained,
        )

    def report_fallbacks(self, segmented: int) -> None:
        """At the end of a run: how many of the ``segmented`` poses took the flow's motion mask."""
        if self.fallbacks:
            log.warning(
                "%d of %d poses took the flow's motion mask: the robot-only session %s did not match them "
                "(first %s); record the robot-only session again",
                len(self.fallbacks),
                segmented,
                self.reference_source,
                self.fallbacks[0],
            )
