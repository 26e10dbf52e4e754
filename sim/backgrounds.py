"""Wall textures behind the robot: plain, image files from a folder, or generated from the seed.

The flow needs a static, reasonably textured background; generated textures give that without any
data download, and a folder of photographs (e.g. a few COCO images) makes scenes more realistic.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
TEXTURE_SIZE = 512


class BackgroundError(ValueError):
    """The configured background cannot be built (missing or empty folder)."""


def folder_textures(folder: Path) -> list[Path]:
    if not folder.is_dir():
        raise BackgroundError(f"sim.background.folder {folder} is not a directory")
    images = sorted(f for f in folder.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
    if not images:
        raise BackgroundError(f"sim.background.folder {folder} holds no {'/'.join(IMAGE_SUFFIXES)} images")
    return images


def generated_texture(rng: np.random.Generator) -> np.ndarray:
    """A seeded RGB texture: smooth colour noise under random shapes and stripes."""
    size = TEXTURE_SIZE
    coarse = rng.uniform(0, 255, (8, 8, 3)).astype(np.float32)
    base = cv2.resize(coarse, (size, size), interpolation=cv2.INTER_CUBIC)
    fine = rng.normal(0, 18, (size, size, 3)).astype(np.float32)
    image = np.clip(base + cv2.GaussianBlur(fine, (0, 0), 2.0), 0, 255).astype(np.uint8)
    for _ in range(int(rng.integers(20, 40))):
        colour = tuple(int(c) for c in rng.integers(0, 256, 3))
        x, y = (int(v) for v in rng.integers(0, size, 2))
        r = int(rng.integers(8, 60))
        if rng.random() < 0.5:
            cv2.circle(image, (x, y), r, colour, -1, lineType=cv2.LINE_AA)
        else:
            cv2.rectangle(image, (x, y), (x + 2 * r, y + int(rng.integers(4, 2 * r))), colour, -1)
    if rng.random() < 0.5:
        period = int(rng.integers(12, 48))
        stripes = (np.arange(size) // period) % 2 == 0
        image[stripes] = (0.7 * image[stripes]).astype(np.uint8)
    return image


def write_generated_textures(rng: np.random.Generator, count: int, directory: Path) -> list[Path]:
    """Write ``count`` generated textures as PNG files (PyBullet loads textures from files)."""
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for k in range(count):
        path = directory / f"texture_{k}.png"
        cv2.imwrite(str(path), cv2.cvtColor(generated_texture(rng), cv2.COLOR_RGB2BGR))
        paths.append(path)
    return paths
