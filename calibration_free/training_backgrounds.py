"""Backgrounds the robot is pasted on for training: photographs from a folder, or generated ones.

The paper uses MS COCO so the network cannot learn the lab behind the robot. Without a data
download, generated backgrounds stand in: cluttered scenes of gradients, shapes, lines and
texture, seeded, and made with a different recipe than the simulator's wall textures, so the
network never sees its test background while training.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")


class BackgroundFolderError(ValueError):
    """The configured background folder is missing or holds no images."""


def background_files(folder: Path) -> list[Path]:
    if not folder.is_dir():
        raise BackgroundFolderError(
            f"background folder {folder} does not exist; point robot_seg.backgrounds at a folder of images "
            "(e.g. MS COCO train2017 from https://cocodataset.org) or set it to null for generated backgrounds"
        )
    files = sorted(f for f in folder.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise BackgroundFolderError(f"background folder {folder} holds no {'/'.join(IMAGE_SUFFIXES)} images")
    return files


def load_background(path: Path, size: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """A random crop of the image at ``path`` covering ``size`` = (H, W), RGB uint8."""
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise BackgroundFolderError(f"{path}: not a readable image")
    height, width = size
    scale = max(height / image.shape[0], width / image.shape[1]) * rng.uniform(1.0, 1.5)
    image = cv2.resize(image, (max(width, round(image.shape[1] * scale)), max(height, round(image.shape[0] * scale))))
    top = int(rng.integers(image.shape[0] - height + 1))
    left = int(rng.integers(image.shape[1] - width + 1))
    return cv2.cvtColor(image[top : top + height, left : left + width], cv2.COLOR_BGR2RGB)


def generated_background(size: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """A cluttered random scene, RGB uint8 of ``size`` = (H, W)."""
    height, width = size
    corners = rng.uniform(0, 255, (2, 2, 3)).astype(np.float32)
    image = cv2.resize(corners, (width, height), interpolation=cv2.INTER_LINEAR)
    for _ in range(int(rng.integers(15, 45))):
        _draw_shape(image, rng, width, height)
    grain = cv2.GaussianBlur(rng.normal(0, rng.uniform(4, 20), (height, width, 3)).astype(np.float32), (0, 0), 1.0)
    image = cv2.GaussianBlur(image, (0, 0), rng.uniform(0.3, 2.0)) + grain
    return np.clip(image, 0, 255).astype(np.uint8)


def _draw_shape(image: np.ndarray, rng: np.random.Generator, width: int, height: int) -> None:
    colour = tuple(float(c) for c in rng.uniform(0, 255, 3))
    x, y = int(rng.integers(width)), int(rng.integers(height))
    size = int(rng.integers(5, max(6, width // 4)))
    kind = rng.integers(4)
    if kind == 0:
        cv2.circle(image, (x, y), size, colour, -1, cv2.LINE_AA)
    elif kind == 1:
        angle = rng.uniform(0, 180)
        box = cv2.boxPoints(((x, y), (size, rng.uniform(3, size * 2)), angle)).astype(np.int32)
        cv2.fillPoly(image, [box], colour, cv2.LINE_AA)
    elif kind == 2:
        end = (x + int(rng.integers(-width // 2, width // 2)), y + int(rng.integers(-height // 2, height // 2)))
        cv2.line(image, (x, y), end, colour, int(rng.integers(1, 8)), cv2.LINE_AA)
    else:
        points = (np.array([x, y]) + rng.integers(-size, size, (int(rng.integers(3, 7)), 2))).astype(np.int32)
        cv2.fillPoly(image, [points], colour, cv2.LINE_AA)


class BackgroundSource:
    """Backgrounds of one size: from a folder when given, else generated; deterministic under ``rng``."""

    def __init__(self, folder: Path | None) -> None:
        self.files = background_files(folder) if folder is not None else []

    def sample(self, size: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
        if self.files:
            return load_background(self.files[int(rng.integers(len(self.files)))], size, rng)
        return generated_background(size, rng)
