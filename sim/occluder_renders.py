"""Renders of pybullet_data models to paste as occluders while training the robot network.

The paper pastes crops of objects that are never test objects (BigBIRD). Without a download,
renders of pybullet_data's random_urdfs numbered 900 and above stand in; no test object set may
use them. Each render shows one model in a random pose and colour on an empty background; the
segmentation buffer gives its exact mask.
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from sim.object_catalog import resolve_object
from sim.renderer import Renderer

OCCLUDER_MODELS = tuple(f"random_{n:03d}" for n in range(900, 1000))
SIZE = 160  # px, square render


def render_occluders(count: int, seed: int, renderer: str = "auto") -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` renders (RGB HxWx3 uint8, mask HxW bool), cycling through the reserved models."""
    rng = np.random.default_rng(seed)
    client = p.connect(p.DIRECT)
    try:
        render = Renderer(client, renderer)
        return [_render_one(client, render, OCCLUDER_MODELS[k % len(OCCLUDER_MODELS)], rng) for k in range(count)]
    finally:
        p.disconnect(client)


def _render_one(client: int, render: Renderer, name: str, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    orientation = p.getQuaternionFromEuler(rng.uniform(-np.pi, np.pi, 3).tolist())
    body = p.loadURDF(str(resolve_object(name)), [0, 0, 0], orientation, physicsClientId=client)
    p.changeVisualShape(body, -1, rgbaColor=[*rng.uniform(0.05, 1.0, 3).tolist(), 1.0], physicsClientId=client)
    low, high = (np.array(v) for v in p.getAABB(body, -1, physicsClientId=client))
    centre, radius = (low + high) / 2, float(np.linalg.norm(high - low)) / 2
    eye = centre + np.array([0.0, -1.0, 0.4]) / np.linalg.norm([0.0, -1.0, 0.4]) * radius * 2.2
    view = list(p.computeViewMatrix(eye.tolist(), centre.tolist(), [0, 0, 1]))
    projection = list(p.computeProjectionMatrixFOV(40.0, 1.0, radius * 0.5, radius * 8.0))
    out = render.render(SIZE, SIZE, view, projection, tuple([*rng.uniform(-1, 1, 2).tolist(), 1.0]))
    p.removeBody(body, physicsClientId=client)
    return out.rgb, (out.segmentation & ((1 << 24) - 1)) == body
