"""Segmenting recorded poses: flow, motion mask, robot mask, object mask, post-processing.

Shared by the online worker (while a capture runs) and the offline ``robot-app segment``; it
reads a pose's frames from the session and writes its masks next to them (robot_app/pose_masks).
Poses go through in order, overlapped on the machine's cores: the next pose's frames are read
while this one is segmented, and the robot network runs beside the flow (it needs only frame t).
OpenCV and torch release the GIL, so threads suffice. The robot prior (robot_app/robot_prior.py)
corrects the network's mask in the network's thread. ``timer`` adds up each stage's own time
(for the benchmark and for tuning); overlapped stages add up to more than the time per pose.
Given a capture's still background, the change against it takes the motion mask's place
(robot_app/background_refinement.py); the flow still flags poses without motion.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

from calibration_free.motion_mask import motion_mask
from calibration_free.object_mask import RobotSegmenter, segment_object
from calibration_free.robot_segmenter import RobotSegmenter as RobotNetwork
from calibration_free.still_background import against_background
from robot_app.config import Config
from robot_app.method_settings import motion_mask_settings, network_spec, optical_flow, postprocess_settings
from robot_app.pose_masks import MOTION_MASK, OBJECT_MASK, OBJECT_MASK_RAW, ROBOT_MASK, write_pose_masks
from robot_app.robot_only_tables import load_view_tables
from robot_app.robot_prior import NO_PRIOR, RobotPrior
from robot_app.session import ROLES_TRIPLE, PoseRecord, Session
from robot_app.spot_table import Spots, nearest_spot
from robot_app.stage_timer import StageTimer

STAGES = ("read", "flow", "motion_mask", "robot_network", "robot_prior", "object_mask", "write")
Triple = tuple[np.ndarray, np.ndarray, np.ndarray]


class PoseSegmentation:
    def __init__(
        self,
        config: Config,
        robot: RobotSegmenter,
        spots: Spots,
        background: np.ndarray | None = None,
        prior: RobotPrior = NO_PRIOR,
    ) -> None:
        self.flow = optical_flow(config)
        self.motion_settings = motion_mask_settings(config)
        self.postprocess = postprocess_settings(config)
        self.robot = robot
        self.spots = spots
        self.prior = prior
        self.background = background
        self.background_threshold = config.still_background.threshold
        self.timer = StageTimer(STAGES)

    @classmethod
    def from_config(cls, config: Config, background: np.ndarray | None = None) -> PoseSegmentation:
        """With the configured robot network, and the spots and the robot prior of ``capture.robot_session``."""
        r = config.robot_seg
        robot = RobotNetwork.load(Path(r.model), r.threads, r.torchscript, network_spec(config, object_class=False))
        spots, prior = load_view_tables(Path(config.capture.robot_session), config)
        return cls(config, robot.robot_mask, spots, background, prior)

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
            moving = motion
            if self.background is not None:
                moving = against_background(motion, current, self.background, self.background_threshold)
        robot_mask = robot.result()
        with self.timer("object_mask"):
            spot = nearest_spot(self.spots, pose.pass_index, pose.view_index)
            settings = self.postprocess if spot is not None else replace(self.postprocess, keep_near_spot=False)
            result = segment_object(current, moving, lambda _: robot_mask, spot or (0.0, 0.0), settings)
        with self.timer("write"):
            masks = {
                OBJECT_MASK: result.mask,
                OBJECT_MASK_RAW: result.raw,
                ROBOT_MASK: robot_mask,
                MOTION_MASK: motion.mask,
            }
            seconds = time.perf_counter() - started
            write_pose_masks(session.directory, pose.key, masks, result.flagged, seconds, self.background is not None)
