"""Segmenting one recorded pose: flow, motion mask, robot mask, object mask, post-processing.

Shared by the online worker (while a capture runs) and the offline ``robot-app segment``; it
reads a pose's frames from the session and writes its masks next to them (robot_app/pose_masks).
``timer`` adds up where the time goes, for the benchmark and for tuning.
"""

from __future__ import annotations

import time
from dataclasses import replace

from calibration_free.motion_mask import motion_mask
from calibration_free.object_mask import RobotSegmenter, segment_object
from robot_app.config import Config
from robot_app.method_settings import motion_mask_settings, optical_flow, postprocess_settings
from robot_app.pose_masks import MOTION_MASK, OBJECT_MASK, OBJECT_MASK_RAW, ROBOT_MASK, write_pose_masks
from robot_app.session import ROLES_TRIPLE, PoseRecord, Session
from robot_app.spot_table import Spots, nearest_spot
from robot_app.stage_timer import StageTimer

STAGES = ("read", "flow", "motion_mask", "robot_network", "object_mask", "write")


class PoseSegmentation:
    def __init__(self, config: Config, robot: RobotSegmenter, spots: Spots) -> None:
        self.flow = optical_flow(config)
        self.motion_settings = motion_mask_settings(config)
        self.postprocess = postprocess_settings(config)
        self.robot = robot
        self.spots = spots
        self.timer = StageTimer(STAGES)

    def segment(self, session: Session, pose: PoseRecord) -> bool:
        """Write the pose's masks; whether it was flagged (too little motion for an object mask)."""
        started = time.perf_counter()
        with self.timer("read"):
            previous, current, following = (session.image(pose.key, role) for role in ROLES_TRIPLE)
        with self.timer("flow"):
            pair = self.flow.pair(previous, current, following)
        with self.timer("motion_mask"):
            motion = motion_mask(current, pair, self.motion_settings)
        with self.timer("robot_network"):
            robot = self.robot(current)
        with self.timer("object_mask"):
            spot = nearest_spot(self.spots, pose.pass_index, pose.view_index)
            settings = self.postprocess if spot is not None else replace(self.postprocess, keep_near_spot=False)
            result = segment_object(current, motion, lambda _: robot, spot or (0.0, 0.0), settings)
        with self.timer("write"):
            masks = {OBJECT_MASK: result.mask, OBJECT_MASK_RAW: result.raw, ROBOT_MASK: robot, MOTION_MASK: motion.mask}
            write_pose_masks(session.directory, pose.key, masks, result.flagged, time.perf_counter() - started)
        return result.flagged
