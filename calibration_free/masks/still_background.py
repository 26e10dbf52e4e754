"""A recording's background from its own frames: per pixel, the median of the frames where it was still.

In a robot-only recording the camera is fixed and nothing but the robot moves, so a pixel's colour
in the frames where the flow saw no motion there is the scene behind the robot. Against that
background a frame's robot is every pixel whose colour changed: sharper than a motion mask, which
drops links that move in one interval only and bleeds at the edges (docs/evaluation.md, "The robot
mask", has the figures). Nothing is calibrated or modelled: the flow only says which pixels were still.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import cv2
import numpy as np
from pydantic import Field

from calibration_free.image_checks import check_image, check_mask
from calibration_free.masks.motion import MotionMask
from calibration_free.masks.sensor_noise import NOISE_FACTOR
from calibration_free.settings import Settings

MIN_FRAMES = 3  # a median needs a majority of still frames at a pixel to be the background
ROWS_PER_CHUNK = 16  # bounds the median's working memory: frames x rows x width x 3 floats at a time


class BackgroundError(ValueError):
    """Too few frames, or not one motion mask per frame, for a background."""


class StillBackgroundSettings(Settings):
    """When a pixel differs from a still background: the robot's labels, Ours' and Ours-BG's change;
    when the robot-only session's background no longer matches a pose (Ours falls back to the flow)."""

    threshold: float = Field(
        10.0,
        gt=0.0,
        description="grey levels, a pixel differing more in a channel has changed; raised to "
        f"{NOISE_FACTOR:g} x the measured sensor noise where the camera is noisier",
    )
    # The fraction of the view away from the robot and what moved that differs (reference_change.py),
    # measured in tests/test_reference_change.py (a textured wall, the robot holding a textured disc;
    # references lit by seeds 2-9, captures by four, exposed x0.7-1.3, tinted per channel): a matching
    # reference at a light change of 0.1-0.2 at most 0.001, 0.3 0.003, 0.35 0.020; a camera moved by
    # 5 px 0.91-0.93, 20 px 0.99, a third of the wall changed 0.41. On the simulated mug of
    # tests/test_oracle_object_mask.py (12 poses, the true robot mask; in brackets Ours' mIoU with the
    # change always kept, Ours-Flow's is 0.63): as recorded, or relit by a further 0.1-0.35, tinted or
    # not, at most 0.006 (0.81); moved by 5 px 0.10-0.13 (0.66), 20 px 0.31-0.42 (0.17-0.36). A pose
    # wrongly taken for mismatched costs at most Ours-Flow's shortfall, one wrongly taken for matched
    # can lose the object whole: the bound lies three times below the least mismatch that loses it and
    # five times above the matches' worst, room for what a real cell adds (a mug moved by 5 px falls
    # either side of it, and scores alike both ways).
    mismatch: float = Field(
        0.1,
        gt=0.0,
        le=1.0,
        description="fraction of the view away from the robot and what moved that may differ from the robot-only "
        "session's background; past it a pose takes the flow's motion mask (Ours-Flow's) instead (1 = never)",
    )


def still_background(frames: Sequence[np.ndarray], moved: Sequence[np.ndarray]) -> np.ndarray:
    """HxWx3 float32: per pixel, the median of ``frames`` where ``moved`` is False.

    A pixel that moved in every frame (rare: the robot would have to cover it in all views) takes
    the median of all frames.
    """
    if len(frames) < MIN_FRAMES or len(frames) != len(moved):
        raise BackgroundError(
            f"a still background needs at least {MIN_FRAMES} frames, each with its motion mask; "
            f"got {len(frames)} frames and {len(moved)} masks"
        )
    size = check_image(frames[0], "frame 0").shape[:2]
    stack = np.stack([check_image(f, f"frame {i}", size) for i, f in enumerate(frames)])
    still = ~np.stack([check_mask(m, f"motion mask {i}", size) for i, m in enumerate(moved)])
    return np.concatenate([_median(stack[:, rows], still[:, rows]) for rows in _chunks(size[0])])


def changed(frame: np.ndarray, background: np.ndarray, threshold: float) -> np.ndarray:
    """HxW bool: where ``frame`` differs from ``background`` (float, or uint8 as a frame) by more
    than ``threshold`` grey levels in a channel."""
    check_image(frame, "frame", background.shape[:2])
    difference = cv2.absdiff(frame.astype(background.dtype, copy=False), background)
    return np.maximum.reduce(cv2.split(difference)) > threshold  # per pixel, the largest channel's


def against_background(motion: MotionMask, frame: np.ndarray, background: np.ndarray, threshold: float) -> MotionMask:
    """``motion`` with what changed against ``background`` in place of what moved (Ours-BG): the
    flow still decides which frames have too little motion to segment."""
    return motion if motion.flagged else replace(motion, mask=changed(frame, background, threshold))


def _chunks(height: int) -> list[slice]:
    return [slice(top, min(top + ROWS_PER_CHUNK, height)) for top in range(0, height, ROWS_PER_CHUNK)]


def _median(frames: np.ndarray, still: np.ndarray) -> np.ndarray:
    """The still median of a band of rows; the plain median where a pixel was never still."""
    values = frames.astype(np.float32)
    masked = np.where(still[..., None], values, np.nan)
    never = ~still.any(axis=0)
    masked[:, never] = values[:, never]
    return np.nanmedian(masked, axis=0)
