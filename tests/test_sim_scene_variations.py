"""What makes simulated cells differ beyond camera and walls: light strength and direction, clutter behind
the robot, a person walking past. All of it off by default, visual only, background in the labels."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pybullet as p
import pytest

from drivers.camera import Label
from robot_app.config import DistractorConfig, load_config
from robot_app.execution.simulated import sim_world
from sim.clutter import SPREAD, arrange
from sim.distractor import HALF_WIDTH, Walk, walked
from sim.world import WALL_DISTANCE, SimWorld

SMALL = ("camera.width=160", "camera.height=90", "sim.background.kind=plain")
DEFAULTS = ("sim.light_gain=1.0", "sim.clutter.count=0", "sim.distractor.enabled=false")
SCENE_BODIES = 6  # robot, table, back wall, two side walls, floor
IN_VIEW = {"lbr_joint_4": 2.0, "lbr_joint_6": 0.1}  # rad: the elbow bent, the TCP at (0.56, 0, 0.48) m in front


@contextmanager
def cell(*overrides: str, renderer: str = "tiny") -> Iterator[SimWorld]:
    """A small simulated cell (160x90, plain walls) with ``overrides``, closed afterwards."""
    world = sim_world(load_config(None, [f"sim.renderer={renderer}", *SMALL, *overrides]))
    try:
        yield world
    finally:
        world.close()


def collides(world: SimWorld, body: int) -> bool:
    """Whether ``body`` has a collision shape (one that something could touch or be pushed by)."""
    return bool(p.getCollisionShapeData(body, -1, physicsClientId=world.client))


def hold_in_view(world: SimWorld) -> None:
    """The arm bent toward the camera, the duck handed over: robot, gripper and object in the image."""
    for name, position in IN_VIEW.items():
        p.resetJointState(world.robot, world.joints[name], position, physicsClientId=world.client)
    world.hand_over("duck")


def held_render(*overrides: str) -> tuple[np.ndarray, np.ndarray]:
    """RGB and labels of a cell holding the duck in view."""
    with cell(*overrides) as world:
        hold_in_view(world)
        return world.render()


def test_the_default_cell_is_untouched() -> None:
    with cell() as untouched, cell(*DEFAULTS) as explicit:
        assert p.getNumBodies(physicsClientId=untouched.client) == SCENE_BODIES
        assert untouched.clutter == [] and untouched.distractor is None
        for world in (untouched, explicit):
            hold_in_view(world)
            for _ in range(20):
                world.step()
        ours, theirs = untouched.render(), explicit.render()
        assert all(np.array_equal(a, b) for a, b in zip(ours, theirs, strict=True))


def test_clutter_stands_behind_the_robot_as_background() -> None:
    plain_rgb, plain_labels = held_render()
    rgb, labels = held_render("sim.clutter.count=12")
    again, _ = held_render("sim.clutter.count=12")
    other, _ = held_render("sim.clutter.count=12", "seed=5")
    changed = np.any(rgb != plain_rgb, axis=2)
    assert changed.sum() > 200  # of 14400 pixels
    assert (labels[changed] == Label.BACKGROUND).all()
    assert np.array_equal(labels, plain_labels)  # robot, gripper and object where they were
    assert (labels == Label.OBJECT).any()
    assert np.array_equal(rgb, again) and not np.array_equal(rgb, other)
    with cell("sim.clutter.count=12") as world:
        assert len(world.clutter) == 12 and not any(collides(world, body) for body in world.clutter)


def test_clutter_and_the_person_keep_clear_of_the_robot_and_the_wall() -> None:
    with cell() as world:
        links = range(-1, p.getNumJoints(world.robot, physicsClientId=world.client))
        rear = min(p.getAABB(world.robot, link, physicsClientId=world.client)[0][0] for link in links)  # the carriage
    for piece, (x, y) in arrange(60, 3, WALL_DISTANCE):
        assert -WALL_DISTANCE <= x - piece.depth and x + piece.depth < rear and abs(y) <= SPREAD
    limits = {type(m).__name__: m for m in DistractorConfig.model_fields["distance"].metadata}
    nearest, farthest = limits["Ge"].ge, limits["Le"].le
    assert -nearest + HALF_WIDTH < rear and -farthest - HALF_WIDTH >= -WALL_DISTANCE


def test_a_person_walks_past_as_background_and_moves_nothing() -> None:
    later = 250  # steps of 4 ms: 1 s, the person 1 m further
    with cell("sim.distractor.enabled=true") as walking, cell() as empty:
        renders: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {"walking": [], "empty": []}
        for name, world in (("walking", walking), ("empty", empty)):
            hold_in_view(world)
            renders[name].append(world.render())
            for _ in range(later):
                world.step()
            renders[name].append(world.render())
        assert walking.snapshot() == empty.snapshot()  # every joint and the held object bit for bit
        assert walking.distractor is not None and not any(collides(walking, b) for b in walking.distractor.bodies)
    (first, first_labels), (then, then_labels) = renders["walking"]
    (still, still_labels), (still_then, still_then_labels) = renders["empty"]
    assert np.array_equal(first_labels, still_labels) and np.array_equal(then_labels, still_then_labels)
    for shown, without in ((first, still), (then, still_then)):
        assert np.any(shown != without, axis=2).sum() > 100  # the person is in view
    moved = np.any(first != then, axis=2) & ~np.any(still != still_then, axis=2)
    assert moved.sum() > 100
    assert (first_labels[moved] == Label.BACKGROUND).all()


def test_the_walk_is_a_function_of_time() -> None:
    walk = Walk(speed=1.0, distance=0.36, span=1.3)
    assert walked(walk, 0.0) == (-1.3, 1.0)
    assert walked(walk, 1.0)[0] == pytest.approx(-0.3)
    assert walked(walk, 3.0) == pytest.approx((0.9, -1.0))  # turned at +1.3 after 2.6 s
    assert walked(walk, 5.2)[0] == pytest.approx(-1.3)  # back at the start


def test_a_mirror_world_shows_the_person_where_the_stepped_world_has_it() -> None:
    with cell("sim.distractor.enabled=true") as stepped, cell("sim.distractor.enabled=true") as mirror:
        for _ in range(150):
            stepped.step()
        mirror.show(stepped.snapshot())
        assert np.array_equal(mirror.render()[0], stepped.render()[0])


def test_a_dim_cell_renders_darker_by_its_gain() -> None:
    with cell() as normal, cell("sim.light_gain=0.6") as dim, cell("sim.light_gain=1.3") as bright:
        (base, labels), (darker, dim_labels), (lighter, _) = normal.render(), dim.render(), bright.render()
    assert darker.mean() / base.mean() == pytest.approx(0.6, abs=0.01)
    assert 1.0 < lighter.mean() / base.mean() <= 1.3
    assert np.array_equal(labels, dim_labels)


@pytest.mark.parametrize("renderer", ["tiny", "auto"])
def test_the_light_direction_changes_the_image(renderer: str) -> None:
    with cell(renderer=renderer) as above, cell("sim.light_direction=[-0.6, 0.8, 0.3]", renderer=renderer) as side:
        (one, labels), (other, side_labels) = above.render(), side.render()
    assert np.abs(one.astype(int) - other.astype(int)).mean() > 2.0
    assert np.array_equal(labels, side_labels)
