"""Scoring captures against the simulator's ground truth: ours, the oracle, and the baselines.

Per object, the annotated poses (``metrics.annotated_fraction`` of the views, the same poses for
every object) are scored for ours (the learned robot network), the oracle (ours with the
ground-truth robot mask: what the network costs), CD_RGB and CD_OF (the capture against the
robot-only session's frames at the same pose) and Obj-Agn (when its network is given).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calibration_free.change_detection import CdRgbSettings
from calibration_free.evaluation import MethodScores, MethodSettings, PoseRecording, evaluate_object
from calibration_free.metrics import annotated_poses
from calibration_free.robot_segmenter import RobotSegmenter
from robot_app.config import Config
from robot_app.method_settings import motion_mask_settings, optical_flow, postprocess_settings
from robot_app.pose_masks import capture_poses
from robot_app.session import ROLES_TRIPLE, PoseRecord, Session, SessionError
from robot_app.spot_table import Spots, nearest_spot
from sim.world import Label

METHOD_KEYS = {"Ours": "ours", "Oracle": "oracle", "CD_RGB": "cd_rgb", "CD_OF": "cd_of", "Obj-Agn": "obj_agn"}


@dataclass(frozen=True)
class ObjectResult:
    name: str
    annotated: int
    scores: dict[str, MethodScores]  # by method name, in METHOD_KEYS order


def method_settings(config: Config) -> MethodSettings:
    return MethodSettings(
        motion=motion_mask_settings(config),
        postprocess=postprocess_settings(config),
        cd_rgb=CdRgbSettings(**config.baselines.cd_rgb.model_dump()),
    )


def evaluate_capture(
    config: Config,
    capture: Session,
    robot_only: Session,
    spots: Spots,
    robot: RobotSegmenter,
    obj_agn: RobotSegmenter | None,
    settings: MethodSettings | None = None,
) -> ObjectResult:
    """Every method's mean scores over the capture's annotated poses."""
    if not capture.has_labels():
        raise SessionError(f"{capture.directory}: no ground truth to score against (record it in simulation)")
    settings = settings or method_settings(config)
    poses = capture_poses(capture)
    annotated = [poses[i] for i in annotated_poses(len(poses), config.metrics.annotated_fraction)]
    flow = optical_flow(config)
    ours = [_recording(capture, robot_only, spots, pose, robot.robot_mask) for pose in annotated]
    scores = evaluate_object(ours, flow, settings, obj_agn.object_mask if obj_agn else None)
    oracle = [_recording(capture, robot_only, spots, pose, _truth_robot(capture, pose)) for pose in annotated]
    scores["Oracle"] = evaluate_object(oracle, flow, settings)["Ours"]
    ordered = {m: scores[m] for m in METHOD_KEYS if m in scores}
    return ObjectResult(str(capture.manifest["object"]), len(annotated), ordered)


def _truth_robot(capture: Session, pose: PoseRecord):
    robot = np.isin(capture.labels(pose.key, "pose"), (Label.ROBOT, Label.GRIPPER))
    return lambda _: robot


def _recording(capture: Session, robot_only: Session, spots: Spots, pose: PoseRecord, robot_mask) -> PoseRecording:
    if not robot_only.pose_dir(pose.key).is_dir():
        raise SessionError(f"{robot_only.directory}: no pose {pose.key} to compare {capture.directory} with")
    with_object = tuple(capture.image(pose.key, role) for role in ROLES_TRIPLE)
    spot = nearest_spot(spots, pose.pass_index, pose.view_index)
    return PoseRecording(
        with_object=with_object,  # type: ignore[arg-type]
        without_object=tuple(robot_only.image(pose.key, role) for role in ROLES_TRIPLE),  # type: ignore[arg-type]
        robot_mask=robot_mask(with_object[1]),
        truth=capture.labels(pose.key, "pose") == Label.OBJECT,
        spot=spot if spot is not None else (with_object[1].shape[1] / 2, with_object[1].shape[0] / 2),
    )
