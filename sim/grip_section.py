"""Where along the pads' width an object is handed over: where the pads bear on it broadside.

Pads that close on a neck or beside a ridge touch the object with their edges, on faces that
slope away from the squeeze, and push it sideways out of the grip (the duck, centred on its box,
is held by the pads' edges on the flanks of its neck, 40-50 deg from the squeeze, and is lost a
second into the pass). A person holds an object out so that the pads meet it square; this finds
that place by casting rays across the jaws over the pads' reach along the tool axis: the place
where the object is thickest under the whole width of a pad, the one nearest the centre among
equals. Where the object is as thick everywhere (a box, a mug), the centre stays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

STEP = 0.002  # m between two columns of rays along the pads' width
ROWS = 8  # rays along the pads' reach per column
MARGIN = 0.005  # m outside the object's box where the rays start (inside the open pads)
TIE = 0.001  # m: places that bear within this of the best count as equal; the one nearest the centre is taken


Pose = tuple[np.ndarray, np.ndarray]  # position, quaternion (x, y, z, w)


@dataclass(frozen=True)
class PadReach:
    """The finger pads' face, in the TCP frame (x along the pads' width, y across the jaws, z along the tool)."""

    half_width: float  # m along x
    low: float  # m, the pads' span along z
    high: float


def broadside_shift(client: int, body: int, tcp: Pose, pads: PadReach, length: float, across: float) -> float:
    """Tool-x at which the pads, centred there, find the most of ``body`` under their whole width.

    ``length``: the object's extent along tool x, ``across``: across the jaws (m); the body stands
    where it is handed over, the rays start outside it on both sides.
    """
    n = int(np.ceil((length / 2 + pads.half_width) / STEP))
    xs = STEP * np.arange(-n, n + 1)  # symmetric, through 0: an object as wide everywhere stays centred
    zs = np.linspace(pads.low, pads.high, ROWS)
    columns = _thickness(client, body, tcp, xs, zs, across / 2 + MARGIN).max(axis=1)
    k = round(pads.half_width / STEP)
    bearing = np.lib.stride_tricks.sliding_window_view(columns, 2 * k + 1).min(axis=1)
    centres = xs[k : len(xs) - k]
    wide = np.flatnonzero(bearing >= bearing.max() - TIE)
    return float(centres[wide[np.argmin(np.abs(centres[wide]))]])


def _thickness(client: int, body: int, tcp: Pose, xs: np.ndarray, zs: np.ndarray, reach: float) -> np.ndarray:
    """The body's thickness across the jaws (tool y) at each (x, z), 0 where a ray misses it."""
    grid = [(x, z) for x in xs for z in zs]

    def points(y: float) -> list[tuple[float, float, float]]:
        return [p.multiplyTransforms(tcp[0], tcp[1], (x, y, z), (0, 0, 0, 1))[0] for x, z in grid]

    one_way = p.rayTestBatch(points(reach), points(-reach), physicsClientId=client)
    other_way = p.rayTestBatch(points(-reach), points(reach), physicsClientId=client)
    thickness = [
        2 * reach * (1 - a[2] - b[2]) if a[0] == body and b[0] == body else 0.0
        for a, b in zip(one_way, other_way, strict=True)
    ]
    return np.array(thickness).reshape(len(xs), len(zs))
