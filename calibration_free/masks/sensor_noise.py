"""The camera's sensor noise, from frames of a still scene, and the change thresholds it asks for.

A pixel "has changed" where it differs by more than a threshold in grey levels. The configured
thresholds were chosen on a camera of 2 grey levels of noise; on a noisier one (3-6 grey levels on
real cameras) a frame's own noise passes them at a good share of the pixels, and the change masks
fill with speckle. Two frames of a still scene differ by the noise of both; what else differs
between them (the jaws of a still gripper) covers few pixels, so a median of the difference
measures the noise without a mask of it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from calibration_free.image_checks import check_image

# Thresholds clear this many noise standard deviations of the difference they threshold: a Gaussian
# passes 3.5 std in a channel at ~0.05 % of the pixels (0.14 % in any of three). At the default
# cell's 2 grey levels this stays under the configured thresholds (7 < 10 against a background,
# 9.9 < 20 frame against frame), so they hold there (up to 2.9 and 4 grey levels); at 6: 21 and 29.7.
NOISE_FACTOR = 3.5
MAD_TO_STD = 1.4826  # a Gaussian's standard deviation per median absolute deviation
LEVELS = 256  # uint8 grey levels


class NoiseError(ValueError):
    """No pair of frames to measure the noise from, or none with unclipped pixels."""


def pair_noise(first: np.ndarray, second: np.ndarray) -> float:
    """Grey levels, the noise standard deviation of each of two frames (RGB, uint8) of the same still scene.

    Their difference has sqrt(2) times one frame's noise; its median absolute value ignores what
    moved while it covers well under half of the values. Values clipped at 0 or 255 in either frame
    are left out (clipping hides noise). The differences are whole grey levels, so their median is
    interpolated within its level, spread evenly over it: the plain median would move the noise in
    steps of 1.05 grey levels.
    """
    check_image(second, "second frame", check_image(first, "first frame").shape[:2])
    unclipped = (first > 0) & (first < LEVELS - 1) & (second > 0) & (second < LEVELS - 1)
    if not unclipped.any():
        raise NoiseError("every value of the frames is clipped at 0 or 255: no noise to measure")
    difference = np.abs(first[unclipped].astype(np.int16) - second[unclipped].astype(np.int16))
    below = np.cumsum(np.bincount(difference, minlength=LEVELS)) / difference.size  # share <= each level
    level_tops = np.arange(LEVELS) + 0.5  # level k spread over [k - 0.5, k + 0.5], level 0 over [0, 0.5]
    median = float(np.interp(0.5, np.concatenate([[0.0], below]), np.concatenate([[0.0], level_tops])))
    return MAD_TO_STD * median / math.sqrt(2.0)


def sensor_noise(pairs: Iterable[tuple[np.ndarray, np.ndarray]]) -> float:
    """Grey levels, the median of ``pair_noise`` over ``pairs``: one pair whose light flickered does not decide."""
    noises = [pair_noise(first, second) for first, second in pairs]
    if not noises:
        raise NoiseError("no pair of frames of a still scene to measure the sensor noise from")
    return float(np.median(noises))


def noise_threshold(configured: float, noise: float, noisy_frames: int) -> float:
    """``configured``, or NOISE_FACTOR standard deviations of the difference of ``noisy_frames``
    frames of ``noise`` each (1: a frame against a median background, nearly noise-free; 2: a frame
    against a frame) where that is higher, rounded to 0.1 grey level."""
    return max(configured, round(NOISE_FACTOR * noise * math.sqrt(noisy_frames), 1))
