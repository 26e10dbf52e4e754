"""The view trajectory of the paper (section "Trajectory Generation", appendix "Fibonacci Sampling").

Gripper rotations come from a Fibonacci lattice mapped onto the sphere; rotations whose tool axis
points away from the camera are mirrored to the camera side (the arm would hide the object), and the
whole run is repeated with the gripper turned 180 degrees about the tool axis to see the back.
Translations loop over n_e equidistant points of an ellipse roughly parallel to the image plane,
so that consecutive frames always see motion. Only the rough direction of the camera is needed.
Pure numpy; every vector is in the robot base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GOLDEN_RATIO = (1.0 + np.sqrt(5.0)) / 2.0


def fibonacci_lattice(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Equation (2): (x_i, y_i) = ((i + 1/2) / N, i / phi) for 0 <= i < N."""
    i = np.arange(n, dtype=float)
    return (i + 0.5) / n, i / GOLDEN_RATIO


def sphere_points(n: int) -> np.ndarray:
    """Area-preserving map of the lattice onto the unit sphere, (n, 3)."""
    x, y = fibonacci_lattice(n)
    theta = np.arccos(2.0 * x - 1.0) - np.pi / 2.0
    lam = 2.0 * np.pi * y
    return np.stack([np.cos(theta) * np.cos(lam), np.cos(theta) * np.sin(lam), np.sin(theta)], axis=1)


def unit(v: np.ndarray) -> np.ndarray:
    """``v`` scaled to length 1 along its last axis; a zero vector is an error, not a NaN."""
    v = np.asarray(v, dtype=float)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(norm < 1e-12):
        raise ValueError(f"cannot normalise a zero vector: {v.tolist()}")
    return v / norm


def rotation_from_forward_up(forward: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Rotation whose z axis (tool axis) is ``forward`` and whose y axis leans toward ``up``.

    When ``forward`` is parallel to ``up`` the base axis least aligned with ``forward`` is used
    as up instead, so every view gets a well-defined rotation.
    """
    z = unit(forward)
    up = unit(up)
    if abs(float(z @ up)) > 0.999:
        up = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = unit(np.cross(up, z))
    return np.stack([x, np.cross(z, x), z], axis=1)


def transported_up(forward: np.ndarray, camera_direction: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Up vectors for each forward vector: ``up`` carried from the camera direction along the arc.

    One fixed up vector is parallel to some forward vector of the hemisphere, where the rotation
    about the tool axis flips by 180 degrees between neighbouring views. Rotating ``up`` with the
    shortest rotation that takes the camera direction to each forward vector (Rodrigues) is smooth
    over the whole camera-side hemisphere.
    """
    c = unit(camera_direction)
    axis = np.cross(c, forward)
    sin = np.linalg.norm(axis, axis=1, keepdims=True)
    cos = (forward @ c)[:, None]
    k = np.divide(axis, sin, out=np.zeros_like(axis), where=sin > 1e-12)
    up = np.broadcast_to(np.asarray(up, dtype=float), forward.shape)
    return up * cos + np.cross(k, up) * sin + k * np.sum(k * up, axis=1, keepdims=True) * (1.0 - cos)


def mirror_to_camera(forward: np.ndarray, camera_direction: np.ndarray) -> np.ndarray:
    """Reflect the tool axes that point away from the camera through the plane facing it."""
    c = unit(camera_direction)
    dots = forward @ c
    return forward - 2.0 * np.minimum(dots, 0.0)[:, None] * c[None, :]


def spiral_order(forward: np.ndarray, camera_direction: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Indices that visit the camera-side points along the sphere's spiral, folded by the mirror.

    The sphere's spiral climbs in latitude about the up axis while turning in longitude; mirrored
    onto the camera side it becomes rows of latitude swept alternately left to right and right to
    left. Consecutive rotations stay close (the Fibonacci index order jumps by the golden angle,
    almost half a turn), and, unlike loops around the camera direction, no row winds the wrist a
    full turn, which joint limits would force the arm to unwind with large jumps.
    """
    c = unit(camera_direction)
    u = unit(np.asarray(up, dtype=float) - (np.asarray(up, dtype=float) @ c) * c)
    side = np.cross(u, c)
    latitude = np.arcsin(np.clip(forward @ u, -1.0, 1.0))
    azimuth = np.arctan2(forward @ side, forward @ c)
    spacing = np.sqrt(2.0 * np.pi / len(forward))
    row = np.round((latitude + np.pi / 2.0) / spacing)
    along = np.where(row % 2 == 0, azimuth, -azimuth)
    return np.lexsort((along, row))


def ellipse_points(
    center: np.ndarray, semi_axes: tuple[float, float], axis_u: np.ndarray, axis_v: np.ndarray, n: int
) -> np.ndarray:
    """``n`` points equally spaced by arc length on the ellipse, (n, 3), starting on ``axis_u``."""
    u = unit(axis_u)
    v = np.asarray(axis_v, dtype=float) - (np.asarray(axis_v, dtype=float) @ u) * u
    if np.linalg.norm(v) < 1e-6:
        raise ValueError("the ellipse axes axis_u and axis_v are parallel: they must span a plane")
    v = unit(v)
    t = np.linspace(0.0, 2.0 * np.pi, 4097)
    dense = semi_axes[0] * np.cos(t)[:, None] * u + semi_axes[1] * np.sin(t)[:, None] * v
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    t_equal = np.interp(np.arange(n) * arc[-1] / n, arc, t)
    return np.asarray(center, dtype=float) + (
        semi_axes[0] * np.cos(t_equal)[:, None] * u + semi_axes[1] * np.sin(t_equal)[:, None] * v
    )


def turn_about_tool_axis(rotations: np.ndarray) -> np.ndarray:
    """The same views with the gripper turned 180 degrees about its own z axis."""
    return rotations @ np.diag([-1.0, -1.0, 1.0])


@dataclass(frozen=True)
class ViewTrajectory:
    """Target TCP poses in visiting order; pass 1 holds the object as handed over, pass 2 turned."""

    positions: np.ndarray  # (M, 3) m
    rotations: np.ndarray  # (M, 3, 3), columns are the tool axes
    axis_positions: np.ndarray  # (M,) m, linear-axis position wanted at each pose
    passes: np.ndarray  # (M,) 0 or 1
    view_indices: np.ndarray  # (M,) index of the view within its pass

    def __len__(self) -> int:
        return len(self.positions)

    @property
    def forward(self) -> np.ndarray:
        """Tool axes, (M, 3)."""
        return self.rotations[:, :, 2]


def view_trajectory(
    n_points: int,
    camera_direction: np.ndarray,
    up: np.ndarray,
    ellipse: np.ndarray,
    axis_home: float,
    axis_offset: float,
    second_pass: bool,
) -> ViewTrajectory:
    """Assemble the paper's trajectory: spiral-ordered mirrored views on the looped ellipse.

    The linear axis swings around ``axis_home`` by up to ``axis_offset``, as a sine of period four
    poses sampled 45 degrees off its peaks (+a, +a, -a, -a, ... with a = offset / sqrt 2): no view
    falls on a turning point, so at every view the axis, and with it the whole robot, base
    included, is moving. Alternating the sign at every pose would stop the axis at every view.
    The two positions, 2a apart, should be further apart than the robot's base is wide: where the
    base overlaps itself it is in every frame, and a still background keeps it.
    """
    forward = mirror_to_camera(sphere_points(n_points), camera_direction)
    forward = forward[spiral_order(forward, camera_direction, up)]
    ups = transported_up(forward, camera_direction, up)
    rotations = np.stack([rotation_from_forward_up(f, u) for f, u in zip(forward, ups, strict=True)])
    index = np.arange(n_points)
    positions = ellipse[index % len(ellipse)]
    axis = axis_home + axis_offset * np.sin(np.pi / 2 * index + np.pi / 4)
    passes = [(rotations, 0)] + ([(turn_about_tool_axis(rotations), 1)] if second_pass else [])
    return ViewTrajectory(
        positions=np.concatenate([positions for _ in passes]),
        rotations=np.concatenate([r for r, _ in passes]),
        axis_positions=np.concatenate([axis for _ in passes]),
        passes=np.concatenate([np.full(n_points, p) for _, p in passes]),
        view_indices=np.concatenate([index for _ in passes]),
    )
