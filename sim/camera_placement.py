"""Where the simulated camera stands: from the config, optionally perturbed by a seeded offset.

The perturbation exists so that nothing downstream can depend on a calibrated camera pose: the
method only ever sees the images.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p


@dataclass(frozen=True)
class CameraPlacement:
    position: np.ndarray  # m
    look_at: np.ndarray  # m
    fov_deg: float  # vertical
    near: float
    far: float
    width: int
    height: int

    def view_matrix(self) -> list[float]:
        return list(p.computeViewMatrix(self.position.tolist(), self.look_at.tolist(), [0.0, 0.0, 1.0]))

    def projection_matrix(self) -> list[float]:
        return list(p.computeProjectionMatrixFOV(self.fov_deg, self.width / self.height, self.near, self.far))


def perturbed_placement(
    position: tuple[float, float, float],
    look_at: tuple[float, float, float],
    position_jitter: float,
    look_at_jitter: float,
    rng: np.random.Generator,
    **optics: float,
) -> CameraPlacement:
    """The configured placement, each point moved by a normal offset of the given standard deviation."""
    return CameraPlacement(
        position=np.asarray(position, dtype=float) + rng.normal(0.0, position_jitter, 3),
        look_at=np.asarray(look_at, dtype=float) + rng.normal(0.0, look_at_jitter, 3),
        **optics,  # type: ignore[arg-type]
    )
