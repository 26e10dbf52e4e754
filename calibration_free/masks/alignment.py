"""The small shift that lays a reference frame's robot onto a frame of the same view.

A robot that passes its views in motion never stands exactly where it stood in another session:
its joints trail their set-points by a few mrad and the linear axis by several mm, which moves its
whole silhouette by several pixels in the image. Compared pixel by pixel, a robot moved by a few
pixels differs from its reference along every edge. The shift is searched where the reference's
robot is (``region``): the one that makes the most of its pixels look as in the frame, first on
every second pixel over the whole reach, then at full resolution around the best. One shift for
the whole robot fits the axis's offset, which moves all of it alike, and most of an arm's; it
leaves what moved otherwise (a link turned by a few mrad more, a sub-pixel rest) a pixel or so
off, so that every edge there would differ: ``changed_near`` compares each pixel with the
reference around it, within a ``tolerance``.
"""

from __future__ import annotations

import cv2
import numpy as np

from calibration_free.image_checks import check_image, check_mask
from calibration_free.image_scale import scaled_distance

Shift = tuple[int, int]  # (rows, columns) px: where a reference pixel lands in the frame
MATCH = 12.0  # grey levels: a region pixel within this of the frame matches it (a few times the sensor noise)


def best_shift(frame: np.ndarray, reference: np.ndarray, region: np.ndarray, reach: float) -> Shift:
    """The shift of ``reference`` within ``reach`` px (at 736x414) in each direction that makes the
    most ``region`` pixels match ``frame`` in grey level; (0, 0) when ``region`` is empty or
    ``reach`` is under a pixel."""
    check_image(reference, "reference frame", frame.shape[:2])
    check_mask(region, "region to align", frame.shape[:2])
    radius = round(scaled_distance(reach, region.shape))
    if radius < 1:
        return (0, 0)
    grey = _grey(frame), _grey(reference)
    half = radius // 2
    coarse = _best(grey[0][::2, ::2], grey[1][::2, ::2], region[::2, ::2], _square(half, (0, 0), half))
    return _best(*grey, region, _square(1, (2 * coarse[0], 2 * coarse[1]), radius))


def changed_near(
    frame: np.ndarray, reference: np.ndarray, region: np.ndarray, threshold: float, tolerance: float
) -> np.ndarray:
    """HxW bool: where ``frame`` lies more than ``threshold`` grey levels, in a channel, outside the range
    that channel of ``reference`` takes at the ``region`` pixels within ``tolerance`` px (at 736x414) of
    the pixel. An edge a pixel off lies within that range; a held object, which differs over its whole
    area, does not; nor does the scene just past the region, whose pixels are left out of the range.
    Farther from the region, every pixel is changed."""
    check_image(reference, "reference frame", frame.shape[:2])
    check_mask(region, "region to compare", frame.shape[:2])
    radius = round(scaled_distance(tolerance, frame.shape[:2]))
    square = np.ones((2 * radius + 1, 2 * radius + 1), np.uint8)
    inside = cv2.merge([region.view(np.uint8) * np.uint8(255)] * 3)
    highest = cv2.bitwise_and(reference, inside)  # the scene's pixels 0: left out of the maximum
    lowest = cv2.bitwise_or(reference, cv2.bitwise_not(inside))  # and 255: out of the minimum
    above = cv2.subtract(frame, cv2.dilate(highest, square))  # saturating: 0 where not above the range
    below = cv2.subtract(cv2.erode(lowest, square), frame)
    near = cv2.dilate(region.view(np.uint8), square) > 0
    return (np.maximum.reduce(cv2.split(cv2.max(above, below))) > threshold) | ~near


def shifted(image: np.ndarray, shift: Shift) -> np.ndarray:
    """``image`` moved by ``shift``; what comes in from outside repeats the border (bool stays bool)."""
    rows, columns = shift
    moved = np.float32([[1, 0, columns], [0, 1, rows]])
    data = image.view(np.uint8) if image.dtype == bool else image
    out = cv2.warpAffine(data, moved, data.shape[1::-1], flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
    return out.view(bool) if image.dtype == bool else out


def _square(half_width: int, around: Shift, limit: int) -> list[Shift]:
    """The shifts within ``half_width`` of ``around`` in each direction, none past ``limit``."""
    steps = range(-half_width, half_width + 1)
    shifts = [(around[0] + dy, around[1] + dx) for dy in steps for dx in steps]
    return [s for s in shifts if max(abs(s[0]), abs(s[1])) <= limit]


def _best(frame: np.ndarray, reference: np.ndarray, region: np.ndarray, shifts: list[Shift]) -> Shift:
    """Of ``shifts``, the one with the most matching region pixels: the region's bounding box of
    ``reference`` against the frame's, moved by each shift."""
    ys, xs = np.nonzero(region)
    if ys.size == 0:
        return (0, 0)
    top, bottom, left, right = ys.min(), ys.max() + 1, xs.min(), xs.max() + 1
    pad = max(max(abs(dy), abs(dx)) for dy, dx in shifts)
    padded = cv2.copyMakeBorder(frame, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
    source, inside = reference[top:bottom, left:right], region[top:bottom, left:right]
    height, width = bottom - top, right - left
    best, best_count = shifts[0], -1
    for dy, dx in shifts:
        y, x = top + pad + dy, left + pad + dx
        matches = cv2.absdiff(padded[y : y + height, x : x + width], source) <= MATCH
        count = int(np.count_nonzero(matches & inside))
        if count > best_count:
            best, best_count = (dy, dx), count
    return best


def _grey(image: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
