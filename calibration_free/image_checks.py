"""Checks of the array conventions shared by the whole method, with errors that say what was wrong.

Images are HxWx3 uint8 RGB, masks HxW bool, flow fields HxWx2 float32 (dx, dy) in pixels. A wrong
array caught at the entry of a function names the argument and what it got, instead of failing deep
inside OpenCV or torch with a message about C++ types.
"""

from __future__ import annotations

import numpy as np


class ImageFormatError(ValueError):
    """An array that is not the image, mask or flow field a function expects (shape, dtype or size)."""


def _describe(value: object) -> str:
    if isinstance(value, np.ndarray):
        return f"shape {value.shape}, dtype {value.dtype}"
    return f"a {type(value).__name__}"


def _check_size(array: np.ndarray, name: str, size: tuple[int, int] | None) -> None:
    if size is not None and array.shape[:2] != tuple(size):
        raise ImageFormatError(f"{name} is {array.shape[0]}x{array.shape[1]} (HxW), expected {size[0]}x{size[1]}")


def check_image(image: object, name: str = "image", size: tuple[int, int] | None = None) -> np.ndarray:
    """``image`` if it is an HxWx3 uint8 RGB array (of ``size`` = (H, W) when given)."""
    if not (isinstance(image, np.ndarray) and image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3):
        raise ImageFormatError(f"{name} must be an HxWx3 uint8 RGB image, got {_describe(image)}")
    _check_size(image, name, size)
    return image


def check_mask(mask: object, name: str = "mask", size: tuple[int, int] | None = None) -> np.ndarray:
    """``mask`` if it is an HxW bool array (of ``size`` = (H, W) when given); 0/255 masks must be converted."""
    if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.ndim == 2):
        raise ImageFormatError(f"{name} must be an HxW bool mask (convert with `mask > 0`), got {_describe(mask)}")
    _check_size(mask, name, size)
    return mask


def check_flow(flow: object, name: str = "flow", size: tuple[int, int] | None = None) -> np.ndarray:
    """``flow`` if it is an HxWx2 float32 field of (dx, dy) pixel displacements."""
    if not (isinstance(flow, np.ndarray) and flow.dtype == np.float32 and flow.ndim == 3 and flow.shape[2] == 2):
        raise ImageFormatError(f"{name} must be an HxWx2 float32 flow field, got {_describe(flow)}")
    _check_size(flow, name, size)
    return flow
