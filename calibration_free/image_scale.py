"""The image size at which the paper's pixel thresholds are given, and scaling them to another size.

The paper states its thresholds (100 px to the gripper spot, 2500 px minimum area) for 736x414
images. A distance scales with the image's linear size and an area with its pixel count; using the
square root of the pixel-count ratio as the linear factor keeps the two consistent (area = distance²)
even for an image whose aspect ratio differs from the reference.
"""

from __future__ import annotations

import math

REFERENCE_WIDTH = 736
REFERENCE_HEIGHT = 414


def linear_scale(size: tuple[int, int]) -> float:
    """Factor from the reference to an image of ``size`` = (H, W), for lengths."""
    height, width = size
    return math.sqrt(height * width / (REFERENCE_HEIGHT * REFERENCE_WIDTH))


def scaled_distance(distance: float, size: tuple[int, int]) -> float:
    """A distance in pixels at 736x414 expressed in pixels of an image of ``size`` = (H, W)."""
    return distance * linear_scale(size)


def scaled_area(area: float, size: tuple[int, int]) -> float:
    """An area in pixels at 736x414 expressed in pixels of an image of ``size`` = (H, W)."""
    return area * linear_scale(size) ** 2
