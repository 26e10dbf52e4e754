"""What differs between a frame and a reference frame of the same view taken in another session.

Two sessions never see the same light (daylight, lamps, the camera's exposure; the simulator
draws a smooth field per session), so the reference is first brought to the frame's light: per
cell of a coarse grid, the median ratio of the two frames' grey levels where both see the still
scene. The robot, and whatever it may hold, is left out of that ratio (``exclude``); so a held
object only needs to stay a minority of a cell outside that region.

Against the robot-only session's still background the same comparison finds, online, everything
that is neither that scene nor (once the robot mask is taken away) the robot: the held object,
whole, where the flow sees only its textured and moving parts (``against_reference``). It assumes
the scene behind the robot is as it was in the robot-only session.
"""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np

from calibration_free.image_checks import check_image, check_mask
from calibration_free.masks.motion import MotionMask, grown
from calibration_free.masks.still_background import changed

GRID = (3, 4)  # cells (rows, columns) of the light's ratio: smooth over the image, as room light is
SCALE = 0.25  # the ratio is taken at this fraction of the frame's size: a smooth light needs no more
MIN_SCENE = 0.2  # fraction of a cell that must show the still scene for the cell's own ratio
DARK = 8.0  # grey levels added to both frames: the ratio of near-black pixels is noise
LIGHT_EXCLUSION = 16.0  # px at 736x414 around the robot left out of the light's ratio (the held object)


def light_gain(frame: np.ndarray, reference: np.ndarray, exclude: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """HxW float32: the factor that brings ``reference``'s light to ``frame``'s (1 where they agree);
    ``exclude`` grown by ``margin`` px (at 736x414) is left out, grown at the ratio's scale: cheaper
    than at the frame's, where a pose's own mask would be grown every time."""
    size = frame.shape[:2]
    check_image(reference, "reference frame", size)
    check_mask(exclude, "excluded region", size)
    ratio = np.log((_grey(frame) + DARK) / (_grey(reference) + DARK))
    scene = ~grown(_small(exclude.astype(np.uint8) * 255) > 0, margin)  # wholly outside it
    small = ratio.shape
    overall = float(np.median(ratio[scene])) if scene.any() else 0.0
    cells = np.full(GRID, overall, np.float32)
    for row, rows in enumerate(_bands(small[0], GRID[0])):
        for column, columns in enumerate(_bands(small[1], GRID[1])):
            cell = scene[rows, columns]
            if np.count_nonzero(cell) > MIN_SCENE * cell.size:
                cells[row, column] = np.median(ratio[rows, columns][cell])
    return np.exp(cv2.resize(cells, (size[1], size[0]), interpolation=cv2.INTER_LINEAR))


def reference_change(
    frame: np.ndarray, reference: np.ndarray, exclude: np.ndarray, threshold: float, margin: float = 0.0
) -> np.ndarray:
    """HxW bool: where ``frame`` differs from ``reference``, in ``frame``'s light (``exclude`` and
    ``margin`` as for ``light_gain``), by more than ``threshold`` grey levels in a channel."""
    return changed(frame, relit(frame, reference, exclude, margin), threshold)


def relit(frame: np.ndarray, reference: np.ndarray, exclude: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """``reference`` in ``frame``'s light (``exclude`` and ``margin`` as for ``light_gain``), uint8."""
    gain = light_gain(frame, reference, exclude, margin)
    return cv2.multiply(reference, cv2.merge((gain, gain, gain)), dtype=cv2.CV_8U)  # rounded, saturated


def against_reference(
    motion: MotionMask, frame: np.ndarray, reference: np.ndarray, robot: np.ndarray, threshold: float
) -> MotionMask:
    """``motion`` with what differs from ``reference`` (another session's still background, HxWx3
    uint8) in ``frame``'s light in place of what moved; the ``robot`` mask and ``LIGHT_EXCLUSION``
    around it stay out of the light's ratio. The flow still decides which frames moved too little."""
    if motion.flagged:
        return motion
    return replace(motion, mask=reference_change(frame, reference, robot, threshold, LIGHT_EXCLUSION))


def _grey(image: np.ndarray) -> np.ndarray:
    """The image's grey levels at ``SCALE``, float32."""
    return _small(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)).astype(np.float32)


def _small(image: np.ndarray) -> np.ndarray:
    return cv2.resize(image, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_AREA)


def _bands(length: int, count: int) -> list[slice]:
    return [slice(i * length // count, (i + 1) * length // count) for i in range(count)]
