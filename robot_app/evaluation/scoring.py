"""Scoring captures against the simulator's ground truth: ours, the oracles, and the baselines.

Per object, the annotated poses (``metrics.annotated_fraction`` of the views, the same poses for
every object) are scored for ours in its three forms with the learned robot network (Ours, online
against the robot-only session's still background; Ours-Flow, the paper's form with the flow's
motion mask; Ours-BG, exported, against the capture's own still background:
robot_app/robot_only/still_background.py), each form's oracle (the same with the ground-truth robot mask:
what the network costs), CD_RGB and CD_OF (the capture against the robot-only session's frames
at the same pose) and Obj-Agn (when its network is given).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from calibration_free.evaluation.metrics import Scores, annotated_poses, frame_scores, mean_scores
from calibration_free.evaluation.scoring import MethodScores, MethodSettings, PoseRecording, evaluate_object
from calibration_free.flow.base import OpticalFlow
from calibration_free.flow.registry import create_flow
from calibration_free.masks.change_detection import ObjectSegmenter
from calibration_free.robot_net.segmenter import RobotSegmenter
from drivers.camera import Label
from robot_app.config import Config
from robot_app.robot_only.prior import NO_PRIOR, RobotPrior
from robot_app.robot_only.sensor_noise import noise_adapted
from robot_app.robot_only.spots import Spots, nearest_spot
from robot_app.robot_only.still_background import capture_background, robot_only_background
from robot_app.session.errors import SessionError
from robot_app.session.masks import capture_poses
from robot_app.session.store import ROLES_TRIPLE, PoseRecord, Session

RobotMask = Callable[[np.ndarray], np.ndarray]  # frame -> robot mask
Backgrounds = tuple[np.ndarray | None, np.ndarray | None]  # the capture's (float32), the robot-only session's (uint8)
METHOD_KEYS = {
    "Ours": "ours",
    "Oracle": "oracle",
    "CD_RGB": "cd_rgb",
    "CD_OF": "cd_of",
    "Obj-Agn": "obj_agn",
    "Ours-Flow": "ours_flow",
    "Oracle-Flow": "oracle_flow",
    "Ours-BG": "ours_bg",
    "Oracle-BG": "oracle_bg",
}
ORACLES = {"Ours": "Oracle", "Ours-Flow": "Oracle-Flow", "Ours-BG": "Oracle-BG"}  # each form of ours' oracle


@dataclass(frozen=True)
class ObjectResult:
    name: str
    annotated: int
    scores: dict[str, MethodScores]  # by method name, in METHOD_KEYS order
    robot_mask: Scores | None = None  # ours' robot mask (network and prior) against the simulator's, mean over poses


def method_settings(config: Config) -> MethodSettings:
    """The configuration's sections that every method's scoring reads, in one value."""
    return MethodSettings(
        motion=config.motion_mask,
        postprocess=config.postprocess,
        cd_rgb=config.baselines.cd_rgb,
        still_background=config.still_background,
    )


def evaluate_capture(
    config: Config,
    capture: Session,
    robot_only: Session,
    spots: Spots,
    prior: RobotPrior,
    robot: RobotSegmenter,
    obj_agn: RobotSegmenter | None,
    settings: MethodSettings | None = None,
) -> ObjectResult:
    """Every method's mean scores over the capture's annotated poses, the thresholds as ``robot_only``'s noise asks."""
    config = noise_adapted(config, robot_only)
    poses = annotated(capture, config.metrics.annotated_fraction)
    backgrounds = capture_background(capture, config), robot_only_background(robot_only, config)
    ours = pose_recordings(capture, robot_only, spots, poses, robot.robot_mask, backgrounds, prior)
    oracle = with_robot_masks(ours, truth_robot_masks(capture, poses))
    settings = settings or method_settings(config)
    return score_object(
        capture, ours, oracle, create_flow(config.flow), settings, obj_agn.object_mask if obj_agn else None
    )


def annotated(capture: Session, fraction: float) -> list[PoseRecord]:
    """The capture poses with ground truth: ``fraction`` of them, the same pose indices for every object."""
    if not capture.has_labels():
        raise SessionError(f"{capture.directory}: no ground truth to score against (record it in simulation)")
    poses = capture_poses(capture)
    return [poses[i] for i in annotated_poses(len(poses), fraction)]


def pose_recordings(
    capture: Session,
    robot_only: Session,
    spots: Spots,
    poses: list[PoseRecord],
    robot_mask: RobotMask,
    backgrounds: Backgrounds = (None, None),
    prior: RobotPrior = NO_PRIOR,
) -> list[PoseRecording]:
    """What the methods see at each pose, the robot mask from ``robot_mask`` on frame t, limited by
    ``prior``; with the capture's and the robot-only session's still ``backgrounds``, Ours-BG and
    Ours are scored too."""
    background, reference = backgrounds
    return [
        dataclasses.replace(
            _recording(capture, robot_only, spots, pose, robot_mask, prior), background=background, reference=reference
        )
        for pose in poses
    ]


def truth_robot_masks(capture: Session, poses: list[PoseRecord]) -> list[np.ndarray]:
    """The simulator's robot (arm and gripper) at frame t of each pose: the oracle's robot masks."""
    return [np.isin(capture.labels(pose.key, "pose"), (Label.ROBOT, Label.GRIPPER)) for pose in poses]


def oracle_recordings(
    capture: Session, robot_only: Session, spots: Spots, poses: list[PoseRecord]
) -> list[PoseRecording]:
    """The poses with the simulator's robot mask at frame t: ours without the robot network's errors."""
    truth = iter(truth_robot_masks(capture, poses))  # pose_recordings asks once per pose, in order
    return pose_recordings(capture, robot_only, spots, poses, lambda frame: next(truth))


def predicted_robot_masks(
    recordings: list[PoseRecording], poses: list[PoseRecord], robot_mask: RobotMask, prior: RobotPrior
) -> list[np.ndarray]:
    """Another network's robot mask at frame t of each pose, limited by ``prior`` (the ablation's
    retrained networks)."""
    return [
        prior.limit(robot_mask(r.with_object[1]), p, r.with_object[1]) for r, p in zip(recordings, poses, strict=True)
    ]


def with_robot_masks(recordings: list[PoseRecording], masks: list[np.ndarray]) -> list[PoseRecording]:
    """The same poses (the same frame arrays) with other robot masks: other robot networks, or the oracle."""
    return [dataclasses.replace(r, robot_mask=m) for r, m in zip(recordings, masks, strict=True)]


def score_object(
    capture: Session,
    ours: list[PoseRecording],
    oracle: list[PoseRecording],
    flow: OpticalFlow,
    settings: MethodSettings,
    obj_agn: ObjectSegmenter | None,
) -> ObjectResult:
    """Ours, the baselines and the oracles (``oracle``: ours with the ground-truth robot masks)."""
    scores = evaluate_object(ours, flow, settings, obj_agn)
    oracle_scores = evaluate_object(oracle, flow, settings)
    scores |= {name: oracle_scores[form] for form, name in ORACLES.items() if form in oracle_scores}
    ordered = {m: scores[m] for m in METHOD_KEYS if m in scores}
    robot = mean_scores(frame_scores(o.robot_mask, t.robot_mask) for o, t in zip(ours, oracle, strict=True))
    return ObjectResult(str(capture.manifest["object"]), len(ours), ordered, robot)


def _recording(
    capture: Session, robot_only: Session, spots: Spots, pose: PoseRecord, robot_mask: RobotMask, prior: RobotPrior
) -> PoseRecording:
    if not robot_only.pose_dir(pose.key).is_dir():
        raise SessionError(f"{robot_only.directory}: no pose {pose.key} to compare {capture.directory} with")
    with_object = tuple(capture.image(pose.key, role) for role in ROLES_TRIPLE)
    spot = nearest_spot(spots, pose.pass_index, pose.view_index)
    return PoseRecording(
        with_object=with_object,  # type: ignore[arg-type]
        without_object=tuple(robot_only.image(pose.key, role) for role in ROLES_TRIPLE),  # type: ignore[arg-type]
        robot_mask=prior.limit(robot_mask(with_object[1]), pose, with_object[1]),
        truth=capture.labels(pose.key, "pose") == Label.OBJECT,
        spot=spot if spot is not None else (with_object[1].shape[1] / 2, with_object[1].shape[0] / 2),
    )


def summary(results: dict[str, ObjectResult]) -> dict[str, dict[str, float]]:
    """Each method's average (post-processed) mIoU, precision and recall, by the short keys."""
    methods = list(next(iter(results.values())).scores)
    out = {}
    for method in methods:
        mean = mean_scores([r.scores[method].postprocessed for r in results.values()])
        out[METHOD_KEYS[method]] = {"miou": mean.iou, "precision": mean.precision, "recall": mean.recall}
    return out
