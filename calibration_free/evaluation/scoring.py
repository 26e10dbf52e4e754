"""Scoring every method on recorded poses: ours in its three forms, CD_RGB, CD_OF and (when given) Obj-Agn.

Input is plain frames and masks, so the same function serves a recorded PyBullet session, real
annotated data or the synthetic scene of the benchmark. Each pose carries the frame triple with
the object, the triple at the same pose without it (for change detection), the robot mask at t
(the simulator's ground truth as an oracle, or a network's prediction), the annotated object mask
and the gripper spot. Pass only the annotated poses (``metrics.annotated_poses``). Ours-Flow, the
paper's form, takes the object from the flow's motion mask. A pose that carries the robot-only
session's still background is also scored as Ours, the capture's online form: the change against
that background in the frame's light in place of the motion mask, or the motion mask where that
background does not match the pose, decided as the capture decides (``against_reference``). One
that carries its capture's own still background is scored as Ours-BG, the exported form: the
change against it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from calibration_free.evaluation.metrics import Scores, frame_scores, mean_scores
from calibration_free.flow.base import OpticalFlow
from calibration_free.masks.change_detection import (
    CdRgbSettings,
    ObjectSegmenter,
    cd_of,
    cd_rgb_raw,
    obj_agn,
    open_close,
)
from calibration_free.masks.motion import MotionMask, MotionMaskSettings, motion_mask
from calibration_free.masks.object import segment_object
from calibration_free.masks.postprocess import PostprocessSettings, postprocess
from calibration_free.masks.reference_change import against_reference
from calibration_free.masks.still_background import StillBackgroundSettings, against_background
from calibration_free.settings import Settings

FrameTriple = tuple[np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class PoseRecording:
    """One annotated pose: frames (t-1, t, t+1) with and without the object, masks at t, the gripper spot."""

    with_object: FrameTriple
    without_object: FrameTriple
    robot_mask: np.ndarray
    truth: np.ndarray
    spot: tuple[float, float]
    background: np.ndarray | None = None  # the capture's still background (HxWx3 float32), for Ours-BG
    reference: np.ndarray | None = None  # the robot-only session's still background (HxWx3 uint8), for Ours


class MethodSettings(Settings):
    """Settings shared by the methods: motion masks, post-processing, CD_RGB's threshold and kernel,
    Ours' and Ours-BG's change against a still background."""

    motion: MotionMaskSettings = MotionMaskSettings()
    postprocess: PostprocessSettings = PostprocessSettings()
    cd_rgb: CdRgbSettings = CdRgbSettings()
    still_background: StillBackgroundSettings = StillBackgroundSettings()


@dataclass(frozen=True)
class Prediction:
    """A method's mask before and after its post-processing."""

    vanilla: np.ndarray
    postprocessed: np.ndarray


@dataclass(frozen=True)
class MethodScores:
    """A method's mean scores over the poses, before and after post-processing."""

    vanilla: Scores
    postprocessed: Scores


def predict(
    pose: PoseRecording,
    flow: OpticalFlow,
    settings: MethodSettings,
    object_segmenter: ObjectSegmenter | None = None,
) -> dict[str, Prediction]:
    """Every method's object mask at frame t of ``pose``, keyed by the paper's method names."""
    frame, empty_frame = pose.with_object[1], pose.without_object[1]
    motion = motion_mask(frame, flow.pair(*pose.with_object), settings.motion)
    motion_empty = motion_mask(empty_frame, flow.pair(*pose.without_object), settings.motion)
    rgb = cd_rgb_raw(frame, empty_frame, settings.cd_rgb.tau_fraction)
    optical = cd_of(motion, motion_empty)
    predictions = {
        "CD_RGB": Prediction(rgb, open_close(rgb, settings.cd_rgb.kernel_size)),
        "CD_OF": Prediction(optical, postprocess(optical, pose.spot, settings.postprocess)),
    }
    if object_segmenter is not None:
        agnostic = obj_agn(frame, object_segmenter)
        predictions["Obj-Agn"] = Prediction(agnostic, postprocess(agnostic, pose.spot, settings.postprocess))
    predictions["Ours-Flow"] = _ours(pose, motion, settings)
    still = settings.still_background
    if pose.reference is not None:
        online = against_reference(motion, frame, pose.reference, pose.robot_mask, still)
        predictions["Ours"] = _ours(pose, online.moving, settings)
    if pose.background is not None:
        changes = against_background(motion, frame, pose.background, still.threshold)
        predictions["Ours-BG"] = _ours(pose, changes, settings)
    return predictions


def _ours(pose: PoseRecording, moving: MotionMask, settings: MethodSettings) -> Prediction:
    """Ours with ``moving`` as what moved: the motion mask, or what changed against a still background."""
    ours = segment_object(pose.with_object[1], moving, lambda _: pose.robot_mask, pose.spot, settings.postprocess)
    return Prediction(ours.raw, ours.mask)


def evaluate_object(
    poses: Iterable[PoseRecording],
    flow: OpticalFlow,
    settings: MethodSettings,
    object_segmenter: ObjectSegmenter | None = None,
) -> dict[str, MethodScores]:
    """Mean scores per method over the annotated poses of one object."""
    frames: dict[str, list[tuple[Scores, Scores]]] = {}
    for pose in poses:
        for method, prediction in predict(pose, flow, settings, object_segmenter).items():
            scored = (frame_scores(prediction.vanilla, pose.truth), frame_scores(prediction.postprocessed, pose.truth))
            frames.setdefault(method, []).append(scored)
    if not frames:
        raise ValueError("no poses to evaluate")
    return {
        method: MethodScores(vanilla=mean_scores(s for s, _ in pairs), postprocessed=mean_scores(s for _, s in pairs))
        for method, pairs in frames.items()
    }
