"""Clutter behind the robot: the cabinets, bins, poles and boxes that stand at the back of a real cell.

A real cell is rarely an empty room. Clutter is still background to the flow and the same in every
session of a cell; what it tests is that the method takes no coloured, edged thing behind the arm
for the robot or the object. Each piece is a box, an upright cylinder or a sphere of random size
and colour, standing on the floor between the back wall and the robot, behind the robot's base
(``BEHIND``), across the width of the wall the camera sees. Pieces are visual only (no collision
shape): nothing can touch them, so the cell's physics is bit for bit that of a cell without them.
They are drawn from a random stream of their own (from the seed), so adding clutter leaves the rest
of the seeded scene (the wall textures) as it was; the label image shows them as background.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

BEHIND = 0.2  # m, every piece's near face at least this far behind the robot base (its carriage reaches 0.12)
SPREAD = 1.4  # m, pieces stand within +-SPREAD along y: the width of the back wall in the default view
WALL_GAP = 0.01  # m, between a piece and the back wall
STREAM = 0xC1A77E5  # the clutter's random stream, beside the world's own under the same seed
TRIES = 30  # placements tried per piece before it may overlap another


@dataclass(frozen=True)
class Piece:
    shape: int  # p.GEOM_BOX | p.GEOM_CYLINDER | p.GEOM_SPHERE
    size: tuple[float, float, float]  # m: box half extents; cylinder radius, radius, half height; sphere radius x3
    yaw: float  # rad, about the vertical
    color: tuple[float, float, float]  # RGB 0..1

    @property
    def depth(self) -> float:
        """m, half its footprint along x (toward the camera)."""
        if self.shape != p.GEOM_BOX:
            return self.size[0]
        return abs(np.cos(self.yaw)) * self.size[0] + abs(np.sin(self.yaw)) * self.size[1]

    @property
    def reach(self) -> float:
        """m, radius of a circle about its footprint (two pieces farther apart than their reaches do not meet)."""
        return float(np.hypot(self.size[0], self.size[1])) if self.shape == p.GEOM_BOX else self.size[0]


def random_piece(rng: np.random.Generator) -> Piece:
    """A box (at most 0.24 m deep, 0.5 m wide, 1.4 m tall), a cylinder (up to 1.5 m tall) or a sphere.

    Sizes keep every piece within the 0.39 m between the back wall and ``BEHIND``, turned or not.
    """
    color = tuple(float(c) for c in rng.uniform(0.05, 0.95, 3))
    kind = int(rng.integers(3))
    if kind == 0:
        half = (rng.uniform(0.05, 0.12), rng.uniform(0.05, 0.25), rng.uniform(0.1, 0.7))
        return Piece(p.GEOM_BOX, tuple(float(v) for v in half), float(rng.uniform(-0.3, 0.3)), color)
    radius = float(rng.uniform(0.04, 0.16)) if kind == 1 else float(rng.uniform(0.06, 0.18))
    height = float(rng.uniform(0.1, 0.75)) if kind == 1 else radius
    return Piece(p.GEOM_CYLINDER if kind == 1 else p.GEOM_SPHERE, (radius, radius, height), 0.0, color)


def footprint_centre(rng: np.random.Generator, piece: Piece, wall_distance: float) -> np.ndarray:
    """x, y of the piece's centre: between the back wall and ``BEHIND``, within +-``SPREAD`` along y."""
    x = rng.uniform(-wall_distance + WALL_GAP + piece.depth, -BEHIND - piece.depth)
    return np.array([x, rng.uniform(-SPREAD, SPREAD)])


def arrange(count: int, seed: int, wall_distance: float) -> list[tuple[Piece, np.ndarray]]:
    """``count`` pieces and their footprint centres, the same for the same seed; each placed apart from
    the others where ``TRIES`` draws find room (else where the last draw put it)."""
    rng = np.random.default_rng([seed, STREAM])
    placed: list[tuple[Piece, np.ndarray]] = []
    for _ in range(count):
        piece = random_piece(rng)
        for _ in range(TRIES):
            centre = footprint_centre(rng, piece, wall_distance)
            if all(np.linalg.norm(centre - c) > piece.reach + other.reach for other, c in placed):
                break
        placed.append((piece, centre))
    return placed


def build_clutter(client: int, count: int, seed: int, floor_height: float, wall_distance: float) -> list[int]:
    """The pieces of ``arrange`` as static, visual-only bodies standing on the floor; their body ids."""
    return [_body(client, piece, centre, floor_height) for piece, centre in arrange(count, seed, wall_distance)]


def _body(client: int, piece: Piece, centre: np.ndarray, floor_height: float) -> int:
    if piece.shape == p.GEOM_BOX:
        shape = {"halfExtents": list(piece.size)}
    elif piece.shape == p.GEOM_CYLINDER:
        shape = {"radius": piece.size[0], "length": 2 * piece.size[2]}
    else:
        shape = {"radius": piece.size[0]}
    visual = p.createVisualShape(piece.shape, rgbaColor=[*piece.color, 1.0], physicsClientId=client, **shape)
    position = [float(centre[0]), float(centre[1]), floor_height + piece.size[2]]
    orientation = p.getQuaternionFromEuler([0.0, 0.0, piece.yaw])
    return p.createMultiBody(0.0, -1, visual, position, orientation, physicsClientId=client)
