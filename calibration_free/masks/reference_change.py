"""What differs between a frame and a reference frame of the same view taken in another session.

Two sessions never see the same light (daylight, lamps, the camera's exposure and white balance;
the simulator draws a smooth field per session), so the reference is first brought to the frame's
light (``light_gain``), from the log ratio of the two frames where both see the still scene. The
light is taken for a smooth brightness times a colour tint that varies more slowly still (a warmer
lamp on one side): a pixel whose channels disagree about the brightness beyond that tint is not
light, and neither is one far from the estimate so far. The estimate starts from per-cell medians
of a coarse grid, which a held object does not move while it stays a minority of a cell, and is
refined by ever narrower Gaussians over the pixels that still agree with it: a room's light varies
more sharply than the cells follow (the simulator's does), and each refinement leaves out what
differs from the one before. The robot, and whatever it may hold, is left out (``exclude``); a
held object beyond that region is kept out by its colour, or by its brightness where it differs
from the scene by more than about a tenth (less, on a plain wall, it is partly taken for light).

Against the robot-only session's still background the same comparison finds, online, everything
that is neither that scene nor (once the robot mask is taken away) the robot: the held object,
whole, where the flow sees only its textured and moving parts (``against_reference``). It assumes
the scene behind the robot is as it was in the robot-only session. Where it is not (the camera was
bumped, the scene behind the robot or its light changed beyond what the light model follows), much
of the view differs, and that change would pass for the object. A matching reference differs only
where the robot and the object are, and the flow sees both move; so a pose where more than
``mismatch`` of the view away from them differs takes the flow's motion mask instead.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from calibration_free.image_checks import check_image, check_mask
from calibration_free.image_scale import scaled_distance
from calibration_free.masks.motion import MotionMask, grown
from calibration_free.masks.still_background import StillBackgroundSettings, changed

GRID = (3, 4)  # cells (rows, columns) of the light's first estimate, a median each: a held object stays a minority
LIGHT_SCALE = 0.125  # the light is estimated at this fraction of the frame's size: a smooth light needs no more
SCALE = 0.25  # the unexplained fraction is taken at this fraction of the frame's size
MIN_SCENE = 0.2  # fraction of a cell that must show the still scene for the cell's own median
# The refinements, wide to narrow: Gaussian widths (px at 736x414). A pixel counts in one where it lies
# within DROP (log ratio) of the estimate so far, or within SPREAD times the median distance of its
# cell, up to MAX_DROP: where the light varies within a cell more than the cells follow, the whole
# cell is off, while a held object, a minority of it, is not. Chosen on tests/test_reference_change.py's
# scenes (docs/method.md, section 11, has the figures).
WIDTHS = (60.0, 30.0, 20.0, 12.0)
DROP, SPREAD, MAX_DROP = 0.05, 2.0, 0.2
TINT_DROP = 0.08  # log ratio: a pixel whose channels disagree more than this about the light is not light
SPARSE = 0.05  # where a refinement sees less than this share of the mean support, the coarser estimate stays
SATURATED = 250  # a channel at this level or above (or at BLACK or below) says nothing about the light
BLACK = 2
LIGHT_EXCLUSION = 16.0  # px at 736x414 around the robot left out of the light's ratio (the held object)


def light_gain(frame: np.ndarray, reference: np.ndarray, exclude: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """HxWx3 float32: the factor per channel that brings ``reference``'s light to ``frame``'s (1 where
    they agree); ``exclude`` grown by ``margin`` px (at 736x414) is left out, grown at the ratio's
    scale: cheaper than at the frame's, where a pose's own mask would be grown every time."""
    size = frame.shape[:2]
    check_image(reference, "reference frame", size)
    check_mask(exclude, "excluded region", size)
    ratio, usable = _log_ratio(frame, reference)
    usable &= ~grown(_at_light_scale(exclude.astype(np.uint8) * 255) > 0, margin)[..., None]  # wholly outside it
    tint = _cell_medians(ratio - ratio.mean(axis=2, keepdims=True), usable.all(axis=2))
    brightness, light = _brightness(ratio - tint, usable)
    start = _cell_medians(brightness[..., None], light)[..., 0]
    field = _refined(brightness, light, start)[..., None] + tint
    return cv2.resize(np.exp(field), (size[1], size[0]), interpolation=cv2.INTER_LINEAR)


def reference_change(
    frame: np.ndarray, reference: np.ndarray, exclude: np.ndarray, threshold: float, margin: float = 0.0
) -> np.ndarray:
    """HxW bool: where ``frame`` differs from ``reference``, in ``frame``'s light (``exclude`` and
    ``margin`` as for ``light_gain``), by more than ``threshold`` grey levels in a channel; in a
    channel the reference saturated, only by being darker."""
    return changed(frame, _at_least(relit(frame, reference, exclude, margin), frame, reference), threshold)


def relit(frame: np.ndarray, reference: np.ndarray, exclude: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """``reference`` in ``frame``'s light (``exclude`` and ``margin`` as for ``light_gain``), uint8."""
    gain = light_gain(frame, reference, exclude, margin)
    return cv2.multiply(reference, gain, dtype=cv2.CV_8U)  # rounded, saturated


def _at_least(relit: np.ndarray, frame: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``relit`` raised to ``frame`` where ``reference`` saturated: there it says only that the scene
    was at least that bright (a brighter session blows out what a darker one still shows)."""
    np.copyto(relit, np.maximum(relit, frame), where=reference >= SATURATED)
    return relit


def _log_ratio(frame: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The log ratio of the frames' channels at ``LIGHT_SCALE`` (float32), and where a channel may speak for
    the light: neither frame saturated or black there, where a ratio says only how far the sensor reached."""
    ours, theirs = (_at_light_scale(image).astype(np.float32) for image in (frame, reference))
    ratio = np.log(np.maximum(ours, 1.0) / np.maximum(theirs, 1.0))
    usable = (np.minimum(ours, theirs) > BLACK) & (np.maximum(ours, theirs) < SATURATED)
    return ratio, usable


def _cell_medians(values: np.ndarray, scene: np.ndarray) -> np.ndarray:
    """HxWxC: per cell of ``GRID`` and channel, the median of ``values`` (HxWxC) over ``scene`` (the
    other cells' median where the scene covers too little of a cell), cubic between the cells' centres."""
    inside = _cells(scene)
    medians, count = _medians(_cells(values), inside)
    enough = count > MIN_SCENE * inside.shape[1]
    overall = np.median(medians[enough], axis=0) if enough.any() else np.zeros(values.shape[2], np.float32)
    cells = np.where(enough[:, None], medians, overall).astype(np.float32).reshape(*GRID, values.shape[2])
    return cv2.resize(cells, values.shape[1::-1], interpolation=cv2.INTER_CUBIC).reshape(values.shape)


def _medians(values: np.ndarray, inside: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per cell (cells x pixels x channels), the median of ``values`` over ``inside`` and how many
    pixels that is: all cells in one sort, the others sorted to the end (a call per cell and channel
    would cost more than the rest of the light's estimate)."""
    count = np.count_nonzero(inside, axis=1)
    ordered = np.sort(np.where(inside[..., None], values, np.inf), axis=1)
    middle = np.stack([np.maximum(count - 1, 0) // 2, count // 2], axis=1)[..., None]
    return np.take_along_axis(ordered, middle.repeat(values.shape[2], axis=2), axis=1).mean(axis=1), count


def _cells(image: np.ndarray) -> np.ndarray:
    """``image`` (HxW...) as GRID cells x pixels (x channels), the rows and columns that do not fill
    a whole cell left out."""
    rows, columns = GRID
    height, width = image.shape[0] // rows, image.shape[1] // columns
    blocks = image[: rows * height, : columns * width].reshape(rows, height, columns, width, *image.shape[2:])
    return blocks.swapaxes(1, 2).reshape(rows * columns, height * width, *image.shape[2:])


def _brightness(neutral: np.ndarray, usable: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per pixel, the log ratio its usable channels agree on once the tint is taken out (``neutral``),
    and whether they do agree, to within ``TINT_DROP``: a light change scales them alike, a held
    object of another colour does not."""
    count = np.count_nonzero(usable, axis=2)
    brightness = (np.where(usable, neutral, 0.0).sum(axis=2) / np.maximum(count, 1)).astype(np.float32)
    spread = np.where(usable, np.abs(neutral - brightness[..., None]), 0.0).max(axis=2)
    return brightness, (count > 0) & (spread < TINT_DROP)


def _refined(brightness: np.ndarray, light: np.ndarray, field: np.ndarray) -> np.ndarray:
    """``field`` (the first estimate of ``brightness``) refined by ever narrower Gaussians over the
    ``light`` pixels near the estimate before each: what differs from the scene stays out of the
    narrow ones that could otherwise follow it. Near is within ``DROP``, or, where the estimate is
    still off over much of a cell (a light that varies within it more than the cells follow),
    within ``SPREAD`` times the cell's median distance: a held object, a minority of the cell,
    does not widen it."""
    for width in WIDTHS:
        distance = np.abs(brightness - field)
        spread = _cell_medians(distance[..., None], light)[..., 0]
        weights = (light & (distance < np.clip(SPREAD * spread, DROP, MAX_DROP))).astype(np.float32)
        field = field + _normalised(brightness - field, weights, scaled_distance(width, brightness.shape))
    return field


def _normalised(values: np.ndarray, weights: np.ndarray, sigma: float) -> np.ndarray:
    """The Gaussian-weighted mean of ``values`` over ``weights``; towards 0 (no correction) where
    they are sparse (the robot, a changed region)."""
    support = cv2.GaussianBlur(weights, (0, 0), sigma, borderType=cv2.BORDER_REFLECT)
    total = cv2.GaussianBlur(values * weights, (0, 0), sigma, borderType=cv2.BORDER_REFLECT)
    return total / (support + SPARSE * float(weights.mean()) + 1e-6)


@dataclass(frozen=True)
class OnlineChange:
    """What Ours takes the object from at a pose, and whether the reference matched there.

    ``unexplained``: the fraction of the view away from the robot and from what the flow saw move
    that differs from the reference; ``fell_back``: it exceeded ``mismatch``, so ``moving`` is the
    flow's motion mask (Ours-Flow's), not the change."""

    moving: MotionMask
    unexplained: float
    fell_back: bool


def against_reference(
    motion: MotionMask, frame: np.ndarray, reference: np.ndarray, robot: np.ndarray, settings: StillBackgroundSettings
) -> OnlineChange:
    """``motion`` with what differs from ``reference`` (another session's still background, HxWx3
    uint8) in ``frame``'s light in place of what moved, unless the reference does not match this
    view; the ``robot`` mask and ``LIGHT_EXCLUSION`` around it stay out of the light's ratio. The
    flow still decides which frames moved too little."""
    if motion.flagged:
        return OnlineChange(motion, 0.0, fell_back=False)
    change = reference_change(frame, reference, robot, settings.threshold, LIGHT_EXCLUSION)
    unexplained = unexplained_fraction(change, robot | motion.mask)
    if unexplained > settings.mismatch:
        return OnlineChange(motion, unexplained, fell_back=True)
    return OnlineChange(replace(motion, mask=change), unexplained, fell_back=False)


def unexplained_fraction(change: np.ndarray, explained: np.ndarray) -> float:
    """The fraction of the view farther than ``LIGHT_EXCLUSION`` from ``explained`` (the robot and
    what moved) that ``change`` covers: what neither the robot nor the held object accounts for (0
    when nothing lies that far). Taken at ``SCALE``: a fraction needs no more."""
    away = ~grown(_small(explained.astype(np.uint8) * 255) > 0, LIGHT_EXCLUSION)
    unexplained = (_small(change.astype(np.uint8) * 255) > 127) & away
    count = np.count_nonzero(away)
    return np.count_nonzero(unexplained) / count if count else 0.0


def _small(image: np.ndarray) -> np.ndarray:
    return cv2.resize(image, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_AREA)


def _at_light_scale(image: np.ndarray) -> np.ndarray:
    """``image`` at ``LIGHT_SCALE`` (a factor, not a size: OpenCV averages whole blocks then, at a
    third of the cost), and never smaller than a pixel per cell of ``GRID``."""
    height, width = image.shape[:2]
    if height * LIGHT_SCALE < GRID[0] or width * LIGHT_SCALE < GRID[1]:
        return cv2.resize(image, GRID[::-1], interpolation=cv2.INTER_AREA)
    return cv2.resize(image, None, fx=LIGHT_SCALE, fy=LIGHT_SCALE, interpolation=cv2.INTER_AREA)
