"""Room lighting: how brightly the cell is lit, the light that differs between recording sessions,
and the camera's sensor noise.

Cells differ in how brightly they are lit (a dim corner, a bright lab): every render of the cell is
scaled by its ``gain`` (``sim.light_gain``). The gain is applied to the rendered image, not given to
PyBullet, because the EGL renderer (the one ``sim.renderer: auto`` picks) ignores ``lightColor``,
``lightDistance`` and the ambient, diffuse and specular coefficients of ``getCameraImage`` (a render
with any of them changed is the same byte for byte), while TinyRenderer honours them: a gain on the
image is the same with both. Both renderers honour ``lightDirection`` (shading and shadows follow
it), so the light's direction is the renderer's (``sim.light_direction``).

Two sessions recorded at different times never see the same light (daylight, lamps, the
camera's automatic exposure): change detection between them, which the baselines rely on,
meets that difference everywhere, while optical flow within one session does not. The simulator
reproduces it as a smooth multiplicative field per session, seeded by what is being recorded,
and adds per-frame sensor noise; both are off when their settings are 0.
"""

from __future__ import annotations

import zlib

import cv2
import numpy as np


def brightened(rgb: np.ndarray, gain: float) -> np.ndarray:
    """``rgb`` under a cell lit ``gain`` times as brightly (1: as rendered, untouched); saturates at 255."""
    if gain == 1.0:
        return rgb
    return np.clip(np.rint(rgb.astype(np.float32) * gain), 0, 255).astype(np.uint8)


def session_seed(seed: int, what: str) -> int:
    """A stable seed per (configuration seed, session subject): the same session resumed sees the same light."""
    return zlib.crc32(f"{seed}:{what}".encode())


def illumination_field(seed: int, size: tuple[int, int], change: float) -> np.ndarray:
    """HxW float32 gain around 1 (within about +-``change``), smooth over the image."""
    rng = np.random.default_rng(seed)
    coarse = (1.0 + change * rng.uniform(-1.0, 1.0, (3, 4))).astype(np.float32)
    return cv2.resize(coarse, (size[1], size[0]), interpolation=cv2.INTER_CUBIC)


def sensed(rgb: np.ndarray, field: np.ndarray | None, noise: float, frame_index: int) -> np.ndarray:
    """The image the sensor delivers: ``rgb`` under the session's light, plus Gaussian noise (grey levels)."""
    image = rgb.astype(np.float32)
    if field is not None:
        image *= field[:, :, None]
    if noise > 0:
        image += np.random.default_rng(frame_index).normal(0.0, noise, image.shape).astype(np.float32)
    return np.clip(image, 0, 255).astype(np.uint8)
