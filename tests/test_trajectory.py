"""The paper's view trajectory: its equations, rotations, mirroring, coverage, ellipse and passes."""

from __future__ import annotations

import numpy as np
import pytest

from calibration_free.trajectory import (
    GOLDEN_RATIO,
    ellipse_points,
    fibonacci_lattice,
    mirror_to_camera,
    rotation_from_forward_up,
    sphere_points,
    spiral_order,
    transported_up,
    turn_about_tool_axis,
    view_trajectory,
)

CAMERA = np.array([1.0, 0.0, 0.2])
UP = np.array([0.0, 0.0, 1.0])


def nearest_neighbour_distances(points: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return d.min(axis=1)


def angles_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0))


def make(n: int = 301, second_pass: bool = True):
    ellipse = ellipse_points(np.array([0.7, 0.0, 0.4]), (0.1, 0.06), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]), 20)
    return view_trajectory(n, CAMERA, UP, ellipse, 0.1, 0.02, second_pass)


def test_lattice_is_equation_2() -> None:
    x, y = fibonacci_lattice(301)
    i = np.arange(301)
    np.testing.assert_allclose(x, (i + 0.5) / 301)
    np.testing.assert_allclose(y, i / ((1 + np.sqrt(5)) / 2))
    assert GOLDEN_RATIO == pytest.approx(1.6180339887)


def test_sphere_mapping_is_the_papers() -> None:
    x, y = fibonacci_lattice(301)
    p = sphere_points(301)
    theta = np.arccos(2 * x - 1) - np.pi / 2
    lam = 2 * np.pi * y
    np.testing.assert_allclose(p[:, 0], np.cos(theta) * np.cos(lam), atol=1e-12)
    np.testing.assert_allclose(p[:, 1], np.cos(theta) * np.sin(lam), atol=1e-12)
    np.testing.assert_allclose(p[:, 2], np.sin(theta), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), 1.0)
    # the area-preserving map makes z uniform: z_i = 1 - 2 x_i
    np.testing.assert_allclose(p[:, 2], 1 - 2 * x, atol=1e-12)


def test_points_cover_the_sphere_evenly() -> None:
    nn = nearest_neighbour_distances(sphere_points(301))
    # measured: spread 1.3 % of the mean for N=301 (random points: ~49 %)
    assert nn.std() / nn.mean() < 0.03
    assert nn.min() > 0.9 * nn.mean()
    # and the mean spacing is that of N equal areas on the unit sphere
    assert nn.mean() == pytest.approx(np.sqrt(4 * np.pi / 301), rel=0.1)


def test_rotations_are_orthonormal_with_forward_as_tool_axis() -> None:
    views = make()
    r = views.rotations
    np.testing.assert_allclose(np.einsum("nij,nik->njk", r, r), np.broadcast_to(np.eye(3), r.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-12)
    forward = mirror_to_camera(sphere_points(301), CAMERA)
    assert {tuple(np.round(f, 9)) for f in views.forward[:301]} == {tuple(np.round(f, 9)) for f in forward}


def test_rotation_from_forward_up_handles_the_parallel_case() -> None:
    r = rotation_from_forward_up(np.array([0, 0, 2.0]), UP)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(r[:, 2], [0, 0, 1])
    r = rotation_from_forward_up(np.array([1.0, 0, 0]), UP)
    np.testing.assert_allclose(r[:, 1], UP, atol=1e-12)  # y leans toward up


def test_mirrored_forward_vectors_face_the_camera() -> None:
    c = CAMERA / np.linalg.norm(CAMERA)
    forward = mirror_to_camera(sphere_points(301), CAMERA)
    assert np.all(forward @ c >= -1e-12)
    np.testing.assert_allclose(np.linalg.norm(forward, axis=1), 1.0)
    # those already facing the camera are untouched, the others are reflected through the plane
    original = sphere_points(301)
    facing = original @ c >= 0
    np.testing.assert_allclose(forward[facing], original[facing])
    np.testing.assert_allclose((forward @ c)[~facing], -(original @ c)[~facing])


def test_second_pass_is_the_first_turned_about_the_tool_axis() -> None:
    views = make()
    first, second = views.passes == 0, views.passes == 1
    assert first.sum() == second.sum() == 301
    r1, r2 = views.rotations[first], views.rotations[second]
    turn = np.diag([-1.0, -1.0, 1.0])  # 180 degrees about z
    np.testing.assert_allclose(r2, r1 @ turn, atol=1e-12)
    np.testing.assert_allclose(r2[:, :, 2], r1[:, :, 2])  # same tool axes
    np.testing.assert_allclose(angles_between(r1[:, :, 0], r2[:, :, 0]), np.pi, atol=1e-6)
    np.testing.assert_allclose(views.positions[first], views.positions[second])
    np.testing.assert_allclose(turn_about_tool_axis(turn_about_tool_axis(r1)), r1, atol=1e-12)


def test_single_pass() -> None:
    views = make(50, second_pass=False)
    assert len(views) == 50 and set(views.passes) == {0}


def test_ellipse_points_are_equidistant_on_the_ellipse_in_its_plane() -> None:
    centre, u, v = np.array([0.7, 0.0, 0.4]), np.array([0.0, 2.0, 0.0]), np.array([0.0, 0.3, 1.0])
    pts = ellipse_points(centre, (0.12, 0.05), u, v, 20)
    u_hat = u / np.linalg.norm(u)
    v_hat = v - (v @ u_hat) * u_hat
    v_hat /= np.linalg.norm(v_hat)
    a, b = (pts - centre) @ u_hat, (pts - centre) @ v_hat
    np.testing.assert_allclose((a / 0.12) ** 2 + (b / 0.05) ** 2, 1.0, atol=1e-6)
    normal = np.cross(u_hat, v_hat)
    np.testing.assert_allclose((pts - centre) @ normal, 0.0, atol=1e-12)
    chords = np.linalg.norm(np.diff(np.vstack([pts, pts[:1]]), axis=0), axis=1)
    # equal arcs: chords differ only by curvature (measured 1.3 %); equal angles would give ~35 %
    assert chords.std() / chords.mean() < 0.02


def test_parallel_ellipse_axes_are_refused() -> None:
    with pytest.raises(ValueError, match="parallel"):
        ellipse_points(np.zeros(3), (0.1, 0.1), np.array([1.0, 0, 0]), np.array([2.0, 0, 0]), 10)


def test_translations_loop_the_ellipse_and_the_axis_alternates() -> None:
    views = make()
    first = views.passes == 0
    pos = views.positions[first]
    np.testing.assert_allclose(pos[:20], pos[20:40])
    assert len(np.unique(np.round(pos, 9), axis=0)) == 20
    axis = views.axis_positions[first]
    a = 0.02 / np.sqrt(2)
    np.testing.assert_allclose(axis[:8], 0.1 + np.array([a, a, -a, -a, a, a, -a, -a]), atol=1e-12)
    central = axis[2:] - axis[:-2]  # nonzero everywhere: no view sits on a turning point
    assert np.all(np.abs(central) > 0.02)


def test_spiral_order_keeps_consecutive_views_close() -> None:
    forward = mirror_to_camera(sphere_points(301), CAMERA)
    order = spiral_order(forward, CAMERA, UP)
    assert sorted(order) == list(range(301))
    index_steps = angles_between(forward[1:], forward[:-1])
    spiral_steps = angles_between(forward[order][1:], forward[order][:-1])
    # the index order jumps by the golden angle; the spiral moves about one point spacing
    assert spiral_steps.mean() < 0.25 * index_steps.mean()
    assert np.degrees(spiral_steps.max()) < 30


def test_rotations_change_smoothly_along_the_trajectory() -> None:
    views = make()
    r = views.rotations[views.passes == 0]
    relative = np.einsum("nji,njk->nik", r[:-1], r[1:])
    steps = np.degrees(np.arccos(np.clip((np.trace(relative, axis1=1, axis2=2) - 1) / 2, -1, 1)))
    assert np.percentile(steps, 99) < 35  # no flip about the tool axis between neighbours


def test_transported_up_is_up_at_the_camera_direction_and_stays_unit() -> None:
    c = CAMERA / np.linalg.norm(CAMERA)
    forward = mirror_to_camera(sphere_points(301), CAMERA)
    ups = transported_up(np.vstack([c, forward]), CAMERA, UP)
    np.testing.assert_allclose(ups[0], UP, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(ups, axis=1), 1.0, atol=1e-12)
