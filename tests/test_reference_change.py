"""The change of a frame against another session's frame of the same view, under other light, and
the poses where that session's still background no longer matches and the flow's mask is taken."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import cv2
import numpy as np
import pytest

from calibration_free.evaluation.metrics import frame_scores
from calibration_free.flow.registry import FlowSettings, create_flow
from calibration_free.image_checks import ImageFormatError
from calibration_free.masks.alignment import shifted
from calibration_free.masks.motion import MotionMask, MotionMaskSettings, grown, motion_mask
from calibration_free.masks.object import segment_object
from calibration_free.masks.postprocess import PostprocessSettings
from calibration_free.masks.reference_change import (
    LIGHT_EXCLUSION,
    OnlineChange,
    against_reference,
    light_gain,
    reference_change,
)
from calibration_free.masks.still_background import StillBackgroundSettings
from sim.lighting import illumination_field, sensed
from tests.robot_scene import robot_region, textured

SIZE = (414, 736)


def scene(seed: int = 0) -> np.ndarray:
    """A textured view: smooth colour blobs at several scales, as walls and the robot show."""
    rng = np.random.default_rng(seed)
    coarse = rng.uniform(40, 220, (12, 20, 3)).astype(np.float32)
    fine = rng.uniform(-25, 25, (60, 100, 3)).astype(np.float32)
    image = cv2.resize(coarse, SIZE[::-1], interpolation=cv2.INTER_CUBIC)
    image += cv2.resize(fine, SIZE[::-1], interpolation=cv2.INTER_CUBIC)
    return np.clip(image, 0, 255).astype(np.uint8)


def two_sessions(change: float = 0.15) -> tuple[np.ndarray, np.ndarray]:
    """The same view seen by two sessions under their own light and noise (sim/lighting.py)."""
    view = scene()
    frame = sensed(view, illumination_field(1, SIZE, change), 2.0, 1)
    reference = sensed(view, illumination_field(2, SIZE, change), 2.0, 2)
    return frame, reference


def test_the_gain_brings_the_reference_to_the_frames_light() -> None:
    """The light model follows a smooth light closely: measured here, 0.1 % off at the median and
    0.3 % at the 95th percentile, where the two lights differ by up to 39 % (a 3x4 grid of medians
    alone: 3.4 % and 10.7 %)."""
    frame, reference = two_sessions()
    truth = illumination_field(1, SIZE, 0.15) / illumination_field(2, SIZE, 0.15)
    error = np.abs(light_gain(frame, reference, np.zeros(SIZE, bool)) / truth[..., None] - 1)
    assert np.median(error) < 0.01 and np.percentile(error, 95) < 0.03
    assert np.abs(truth - 1).max() > 0.3  # the light did differ


def test_a_patch_in_the_frame_is_the_change_and_nothing_else_is() -> None:
    """Unmatched, the light alone differs by more than the threshold; matched, only the patch does."""
    frame, reference = two_sessions()
    frame[150:230, 300:400] = scene(seed=7)[150:230, 300:400]  # something in front of the view
    patch = np.zeros(SIZE, bool)
    patch[150:230, 300:400] = True
    exclude = cv2.dilate(patch.astype(np.uint8), np.ones((33, 33), np.uint8)) > 0
    change = reference_change(frame, reference, exclude, 40.0)
    assert change[patch].mean() > 0.5  # two random textures: most of it differs by 40 levels
    assert change[~exclude].mean() < 0.001
    unmatched = np.abs(frame.astype(np.float32) - reference).max(axis=2) > 40.0
    assert unmatched[~exclude].mean() > 0.05


def test_an_object_covering_a_whole_cell_leaves_the_gain_to_the_rest() -> None:
    frame, reference = two_sessions()
    frame[:138, :184] = 255  # a cell that is all changed: its ratio is not the light's
    exclude = np.zeros(SIZE, bool)
    exclude[:138, :184] = True
    gain = light_gain(frame, reference, exclude)
    assert np.abs(gain[:138, :184] - 1).max() < 0.3  # the overall ratio, not 255 / the reference


def test_where_the_reference_is_blown_out_only_a_darker_frame_differs() -> None:
    """A session lit more brightly saturates the wall's bright parts: there the reference says only
    that the wall was at least that bright, so a frame in dimmer light matches it, and an object
    darker than that still differs."""
    wall = textured(0)
    reference = sensed(wall, np.full(SIZE, 1.6, np.float32), 2.0, 99)
    frame = sensed(wall, None, 2.0, 1)
    blown = (reference >= 250).any(axis=2)
    assert blown.mean() > 0.2
    assert reference_change(frame, reference, np.zeros(SIZE, bool), 10.0)[blown].mean() < 0.01
    frame[150:230, 300:400] = 30  # something dark in front of the wall
    patch = np.zeros(SIZE, bool)
    patch[150:230, 300:400] = True
    change = reference_change(frame, reference, patch, 10.0, LIGHT_EXCLUSION)
    assert change[patch & blown].mean() > 0.99 and change[blown & ~patch].mean() < 0.01


def test_frames_of_other_sizes_are_refused() -> None:
    frame, reference = two_sessions()
    with pytest.raises(ImageFormatError, match="reference frame"):
        reference_change(frame, reference[:-2], np.zeros(SIZE, bool), 40.0)
    with pytest.raises(ImageFormatError, match="excluded region"):
        light_gain(frame, reference, np.zeros((10, 10), bool))


def test_against_the_reference_the_change_replaces_what_moved_but_the_flow_still_flags() -> None:
    """Ours online: a frame the flow saw move gets, as its mask, what differs from the robot-only
    session's background in its light (the robot, kept out of the light's ratio, and the object
    beside it); a frame the flow flagged stays flagged and empty."""
    frame, reference = two_sessions()
    robot, held = np.zeros(SIZE, bool), np.zeros(SIZE, bool)
    robot[100:300, 200:300], held[150:230, 300:380] = True, True
    frame[robot | held] = scene(seed=7)[robot | held]
    moved = MotionMask(robot, flagged=False, moving_fraction=float(robot.mean()), thresholds=(1.0, 1.0))
    settings = StillBackgroundSettings(threshold=40.0)
    result = against_reference(moved, frame, reference, robot, settings).moving
    assert not result.flagged and result.mask[held].mean() > 0.5 and result.mask[robot].mean() > 0.5
    near = cv2.dilate((robot | held).view(np.uint8), np.ones((33, 33), np.uint8)) > 0
    assert result.mask[~near].mean() < 0.001  # the rest of the view is the scene, in the frame's light
    still = MotionMask(np.zeros(SIZE, bool), flagged=True, moving_fraction=0.0, thresholds=(1.0, 1.0))
    flagged = against_reference(still, frame, reference, robot, settings)
    assert flagged.moving is still and not flagged.fell_back


# The robot (tests/robot_scene.py) holding a textured disc beside its gripper, both moving 4 px a
# frame, seen with real DIS flow; the robot-only session's background is the wall alone, in a light
# of its own (session seed REFERENCE_LIGHT, the capture's is 1).
HELD_CENTRE, HELD_RADIUS = (280, 465), 45  # px (row, column): right of the gripper block
SPOT = (425.0, 280.0)  # px (x, y), between the gripper and the disc
STEP = 4  # px per frame
REFERENCE_LIGHT = 3


def held_disc() -> np.ndarray:
    rows, columns = np.mgrid[: SIZE[0], : SIZE[1]]
    return np.hypot(rows - HELD_CENTRE[0], columns - HELD_CENTRE[1]) <= HELD_RADIUS


NEUTRAL = (1.0, 1.0, 1.0)  # the capture's light has the robot-only session's colour
WARM = (1.08, 1.0, 0.9)  # per channel (RGB): a warmer lamp than in the robot-only session


def capture_view(dx: int, light: float, exposure: float, tint: tuple[float, float, float]) -> np.ndarray:
    """Frame t + dx / STEP: the robot and the disc moved ``dx`` px, in the capture's light."""
    view = textured(0)
    robot = robot_region((0, dx))
    held = shifted(held_disc(), (0, dx)) & ~robot
    view[robot] = shifted(textured(5), (0, dx))[robot]
    view[held] = shifted(textured(7), (0, dx))[held]
    return sensed(tinted(view, tint), exposure * illumination_field(1, SIZE, light), 2.0, 10 + dx)


def tinted(view: np.ndarray, tint: tuple[float, float, float]) -> np.ndarray:
    return np.clip(view * np.asarray(tint, np.float32), 0, 255).astype(np.uint8)


@dataclass(frozen=True)
class HeldPose:
    frame: np.ndarray
    motion: MotionMask
    robot: np.ndarray
    held: np.ndarray


@cache
def held_pose(light: float, exposure: float = 1.0, tint: tuple[float, float, float] = NEUTRAL) -> HeldPose:
    """The capture's pose under a light ``light`` away from even, the camera's ``exposure`` and a
    colour ``tint``, its flow's motion mask and the truth."""
    triple = tuple(capture_view(dx, light, exposure, tint) for dx in (-STEP, 0, STEP))
    motion = motion_mask(triple[1], create_flow(FlowSettings()).pair(*triple), MotionMaskSettings())
    robot = robot_region()
    return HeldPose(triple[1], motion, robot, held_disc() & ~robot)


def reference_of(wall: np.ndarray, light: float, seed: int = REFERENCE_LIGHT) -> np.ndarray:
    """The robot-only session's still background: ``wall`` alone, in that session's light."""
    return sensed(wall, illumination_field(seed, SIZE, light), 2.0, 99)


def online(pose: HeldPose, reference: np.ndarray) -> OnlineChange:
    return against_reference(pose.motion, pose.frame, reference, pose.robot, StillBackgroundSettings())


def object_iou(pose: HeldPose, moving: MotionMask) -> float:
    """The held object's IoU after post-processing, the object taken from ``moving``."""
    found = segment_object(pose.frame, moving, lambda _: pose.robot, SPOT, PostprocessSettings())
    return frame_scores(found.mask, pose.held).iou


def test_a_matching_reference_gives_the_whole_object_where_the_flow_sees_part_of_it() -> None:
    """Sessions lit alike to within 0.05: the change is the mask, and it finds the object better
    than the flow does. Measured: 0.0 of the view unexplained, IoU 1.00 against the flow's 0.88."""
    pose = held_pose(0.05)
    reference = reference_of(textured(0), 0.05)
    result = online(pose, reference)
    assert not result.fell_back and result.unexplained < 0.02
    change = reference_change(pose.frame, reference, pose.robot, StillBackgroundSettings().threshold, LIGHT_EXCLUSION)
    assert np.array_equal(result.moving.mask, change)
    assert object_iou(pose, result.moving) > object_iou(pose, pose.motion) + 0.05


@pytest.mark.parametrize("shift", [(0, 20), (20, 0)])
def test_a_reference_from_a_moved_camera_falls_back_to_the_flows_motion_mask(shift: tuple[int, int]) -> None:
    """The camera bumped by 20 px since the robot-only session: nearly the whole textured view differs
    (measured 0.99), so the pose takes what the flow saw move, and says so."""
    pose = held_pose(0.1)
    result = online(pose, reference_of(shifted(textured(0), shift), 0.1))
    assert result.fell_back and result.unexplained > 0.9
    assert result.moving is pose.motion


def test_a_reference_of_a_changed_scene_falls_back_to_the_flows_motion_mask() -> None:
    """A third of the wall behind the robot looks otherwise than in the robot-only session (measured:
    0.46 of the view away from the robot and what moved differs)."""
    pose = held_pose(0.1)
    wall = textured(0)
    wall[:, :250] = textured(9)[:, :250]
    result = online(pose, reference_of(wall, 0.1))
    assert result.fell_back and result.unexplained > 0.4
    assert result.moving is pose.motion


@pytest.mark.parametrize(("light", "exposure"), [(0.1, 1.0), (0.1, 0.7), (0.3, 1.0), (0.3, 0.7), (0.3, 1.3)])
def test_a_smooth_light_change_the_model_follows_keeps_the_change(light: float, exposure: float) -> None:
    """The simulator's light change between sessions, and with it a capture exposed a third darker or
    brighter: the light model brings the reference to the frame's light, and the change is kept
    (measured: under 0.001 of the view unexplained at 0.1 and 0.3; a 3x4 grid of grey medians left
    0.04-0.05 at 0.1 and 0.19-0.56 at 0.3)."""
    pose = held_pose(light, exposure)
    result = online(pose, reference_of(textured(0), light))
    assert not result.fell_back and result.unexplained < 0.05
    assert object_iou(pose, result.moving) > object_iou(pose, pose.motion)


def test_a_strong_tinted_light_change_is_matched_and_the_held_object_still_differs() -> None:
    """A light change of 0.3 and a warmer lamp (per channel 1.08, 1, 0.9) in the capture: matched,
    the change finds the disc nearly whole, and the light model has not taken the disc, which it
    partly sees (beyond the robot's margin), for light. Measured: under 0.001 of the view
    unexplained, IoU 1.00 (the flow's 0.88), 0.998 of the disc differs (a 3x4 grid of grey
    medians: 0.93 unexplained)."""
    pose = held_pose(0.3, tint=WARM)
    reference = reference_of(textured(0), 0.3)
    result = online(pose, reference)
    assert not result.fell_back and result.unexplained < 0.05
    assert object_iou(pose, result.moving) > 0.95
    assert result.moving.mask[pose.held].mean() > 0.95


@pytest.mark.parametrize(
    ("light", "colour"),
    [
        (0.1, (1.1, 1.1, 1.1)),
        (0.1, (0.9, 0.9, 0.9)),
        (0.3, (1.2, 1.2, 1.2)),
        (0.3, (0.75, 0.75, 0.75)),
        (0.3, (1.1, 1.0, 0.9)),
    ],
)
def test_a_uniform_object_on_a_plain_wall_stays_out_of_the_light(
    light: float, colour: tuple[float, float, float]
) -> None:
    """The hardest held object for a light model: no texture, on a plain wall, as smooth as light,
    differing from the wall by a tenth in brightness (a fifth or a quarter under a strong light
    change) or a little in colour, in a capture under a tint. It stays out of the estimate: the
    cells' medians do not follow a minority of a cell, the refinements leave out what lies farther
    from them, and the channels' disagreement about the light keeps a colour out.
    Measured: 0.98-1.00 of the disc differs, the plain wall away from it at most 0.005; under a
    light of 0.3, one of six lights takes a disc a tenth or 15 % darker partly for light (0.13 and
    0.45 of it differ)."""
    wall = np.full((*SIZE, 3), (150, 140, 130), np.uint8)
    view, robot, held = wall.copy(), robot_region(), held_disc() & ~robot_region()
    view[robot] = textured(5)[robot]
    view[held] = np.clip(wall[held] * np.asarray(colour, np.float32), 0, 255).astype(np.uint8)
    frame = sensed(tinted(view, WARM), illumination_field(1, SIZE, light), 2.0, 10)
    for seed in range(2, 8):
        change = reference_change(frame, reference_of(wall, light, seed), robot, 10.0, LIGHT_EXCLUSION)
        assert change[held].mean() > 0.9, seed
        assert change[~grown(robot | held, LIGHT_EXCLUSION)].mean() < 0.01, seed


@pytest.mark.parametrize("light", [0.1, 0.2, 0.3, 0.35])
def test_online_the_object_is_never_found_worse_than_by_the_flow(light: float) -> None:
    """Over other sessions' lights (seeds 2-7): the light model follows them, so no pose falls back
    and the change finds the object better than the flow (IoU 0.97-1.00 against 0.88). Measured:
    under 0.001 of the view unexplained at a change of 0.1-0.3, at most 0.019 at 0.35 (a 3x4 grid of
    grey medians: 0.03-0.14 at 0.1, two of six falling back, 0.18-0.56 at 0.2 and 0.3, all falling
    back)."""
    pose = held_pose(light)
    flow_iou = object_iou(pose, pose.motion)
    for seed in range(2, 8):
        result = online(pose, reference_of(textured(0), light, seed))
        assert not result.fell_back, (seed, result.unexplained)
        assert object_iou(pose, result.moving) >= flow_iou, (seed, result.unexplained)
