"""Objects given by path appear at the size docs/simulation.md promises, with either renderer and in
the hil render server's mirror world; an object the jaws cannot hold is reported with why.

The expected pixel sizes come from the promise (narrow side sim.object_grasp_width across the
jaws, no side over sim.object_max_size, the longest along the tool), the files' own vertices and
the camera's settings, never from the world's own numbers. The EGL renderer draws a file loaded
again at another scale at its first scale (sim/scale_aliases.py): TinyRenderer alone would not show it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pybullet_data
import pytest

from drivers.camera import Label
from robot_app.capture.recorder import why_not_held
from robot_app.config import Config, load_config
from robot_app.execution.backends import build_devices
from robot_app.execution.executor import MotionExecutor
from robot_app.execution.simulated import sim_world
from robot_app.planning.planner import Planner
from sim.render_server import RenderServer
from sim.world import SimWorld, WorldState

DATA = Path(pybullet_data.getDataPath())
REST_TCP = (0.0, 0.0, 1.3125)  # m, the TCP at the rest posture, its axes the world's
DISTANCE = 0.6  # m from the camera to the TCP, along x: the image spans world y (across the jaws) and z (the tool)
SLACK = 1  # px for the silhouette's edge pixels


def camera_config(renderer: str) -> Config:
    x, y, z = REST_TCP
    return load_config(
        None,
        [
            f"sim.renderer={renderer}",
            "camera.width=200",
            "camera.height=240",
            f"sim.camera.position=[{x + DISTANCE}, {y}, {z}]",
            f"sim.camera.look_at=[{x}, {y}, {z}]",
            "sim.camera.position_jitter=0.0",
            "sim.camera.look_at_jitter=0.0",
        ],
    )


def obj_extents(path: Path) -> np.ndarray:
    """The box of an OBJ file's vertices, in the file's units."""
    vertices = np.array([line.split()[1:4] for line in path.read_text().splitlines() if line.startswith("v ")], float)
    return vertices.max(axis=0) - vertices.min(axis=0)


def promised(extents: np.ndarray, config: Config) -> np.ndarray:
    """Narrow, middle, long side once handed over (m)."""
    s = config.sim
    return np.sort(extents) * min(s.object_grasp_width / extents.min(), s.object_max_size / extents.max())


def pixel_range(config: Config, size: float, depth: float) -> tuple[float, float]:
    """Pixels that ``size`` m across the view may span when the object is ``depth`` m deep about the TCP."""
    focal = config.camera.height / 2 / math.tan(math.radians(config.sim.camera.fov_deg) / 2)
    return focal * size / (DISTANCE + depth / 2) - SLACK, focal * size / (DISTANCE - depth / 2) + SLACK


def object_extent(labels: np.ndarray) -> tuple[int, int]:
    """Width (across the jaws) and height (along the tool) of the object's pixels."""
    rows, columns = np.nonzero(labels == Label.OBJECT)
    assert rows.size, "the object is not in view"
    return int(np.ptp(columns)) + 1, int(np.ptp(rows)) + 1


def check_size(config: Config, labels: np.ndarray, sides: np.ndarray, what: str) -> None:
    narrow, middle, long = sides
    width, height = object_extent(labels)
    low, high = pixel_range(config, narrow, middle)
    assert low <= width <= high, f"{what}: {width} px across the jaws, promised {low:.1f}..{high:.1f}"
    low, high = pixel_range(config, long, middle)
    assert low <= height <= high, f"{what}: {height} px along the tool, promised {low:.1f}..{high:.1f}"


def world_for(renderer: str) -> SimWorld:
    try:
        return sim_world(camera_config(renderer))
    except RuntimeError as exc:  # sim.renderer egl without the plugin
        pytest.skip(str(exc))


@pytest.mark.parametrize("renderer", ["tiny", "egl"])
def test_objects_by_path_render_at_the_promised_size_one_after_another(renderer: str) -> None:
    world = world_for(renderer)
    config = camera_config(renderer)
    meshes = [DATA / "bunny.obj", DATA / "torus" / "torus_textured.obj"]
    try:
        for mesh in meshes:  # two meshes in one world, each first loaded at scale 1 to be measured
            world.hand_over(str(mesh))
            check_size(config, world.render()[1], promised(obj_extents(mesh), config), mesh.name)
        world.hand_over(str(DATA / "cube_small.urdf"))  # a URDF by path: its box's side is 5 cm
        check_size(config, world.render()[1], promised(np.full(3, 0.05), config), "cube_small.urdf")
        world.hand_over(str(meshes[0]))  # the first mesh again: still at its promised size
        check_size(config, world.render()[1], promised(obj_extents(meshes[0]), config), "bunny.obj again")
    finally:
        world.close()


def test_one_file_at_two_scales_in_one_world_and_in_the_render_server() -> None:
    """The mirror world loads the object at the scale it is told; the same file at another scale
    in one client is where the EGL renderer's cache kept the first."""
    world = world_for("egl")
    mesh = DATA / "bunny.obj"
    try:
        world.hand_over(str(mesh))
        state = world.snapshot()
        held_size = object_extent(world.render()[1])
        server = RenderServer(world.settings)
        with server:
            assert object_extent(server.render(state)[1]) == held_size
        name, scale, position, orientation = state.held
        world.show(WorldState(state.joints, (name, scale / 2, position, orientation)))
        half = object_extent(world.render()[1])
    finally:
        world.close()
    assert held_size[1] > 40  # the bunny stands about 60 px tall: a half is told from a whole
    np.testing.assert_allclose(half, np.array(held_size) / 2, atol=2)


class Lost(Exception):
    """gOBJ dropped during the pass."""


@pytest.fixture(scope="module")
def pass_plan():
    config = load_config(None, ["trajectory.n_points=60", "sim.renderer=tiny", "camera.width=64", "camera.height=48"])
    planner = Planner(config)
    return config, planner, planner.plan()


def test_an_object_that_slips_out_of_the_jaws_is_reported_with_why(pass_plan) -> None:
    """random_891's end between the pads is thinner than its box and slopes away from their squeeze:
    the jaws stop at half its width, and within the first seconds of the pass they close further."""
    config, planner, plan = pass_plan
    g = config.gripper
    with build_devices(config) as devices:
        devices.enable()
        devices.axis.home()
        devices.gripper.activate()
        run = MotionExecutor(devices.arm, devices.axis, devices.clock, devices.control_period, plan.joint_names)
        trajectory = plan.passes[0].trajectory
        run.follow(planner.move(run.current(), trajectory.positions[0]))
        devices.world.hand_over("random_891")
        devices.gripper.close(g.speed, g.force)
        assert devices.gripper.wait(5.0).holding
        lost = []

        def watch(t: float) -> None:
            state = devices.gripper.read_state()
            if not state.holding:
                lost.append(state)
                raise Lost

        with pytest.raises(Lost):
            run.follow(trajectory, on_tick=watch)
        report = devices.world.why_not_held(lost[0].opening, devices.gripper.stroke)
        message = why_not_held(devices, lost[0])
    assert max(report.slopes) > report.friction_angle
    assert message.startswith("; the random_891 as simulated: 0.15 kg (1.5 N), friction 1.00 (pads 0.50), 65 mm ")
    assert "across the jaws of their 85 mm stroke" in message and "more than the 27 deg its friction holds" in message


def test_a_heavy_object_and_one_the_pads_miss_are_reported_with_why(pass_plan) -> None:
    config, _, _ = pass_plan
    heavy = config.model_copy(update={"sim": config.sim.model_copy(update={"object_mass": 20.0})})
    g = config.gripper
    with build_devices(heavy) as devices:
        devices.enable()
        devices.gripper.activate()
        devices.world.hand_over("cube")
        missed = devices.world.why_not_held(devices.gripper.read_state().opening, devices.gripper.stroke)
        devices.gripper.close(g.speed, g.force)
        state = devices.gripper.wait(5.0)
        report = devices.world.why_not_held(state.opening, devices.gripper.stroke)
    assert "the jaws are at 85 mm: the pads touch nothing of it" in str(missed)
    assert report.slopes and max(report.slopes) < math.radians(5)  # flat on the cube's faces
    assert "20.00 kg (196.2 N)" in str(report) and "less than its weight" in str(report)


def test_objects_are_handed_over_where_the_pads_meet_them_broadside(pass_plan) -> None:
    """teddy's base (inertial) frame lies 7 cm off its link frame: placed by its link frame, the jaws
    would close on nothing beside it. The duck, centred on its box, would be held by the pads' edges
    on the flanks of its neck, 40-50 deg from their squeeze, and slip out early in the pass."""
    config, _, _ = pass_plan
    g = config.gripper
    with build_devices(config) as devices:
        devices.enable()
        devices.gripper.activate()
        slopes = {}
        for name in ("teddy", "duck"):
            devices.gripper.open(g.speed, g.force)
            devices.gripper.wait(5.0)
            devices.world.hand_over(name)
            devices.gripper.close(g.speed, g.force)
            state = devices.gripper.wait(5.0)
            assert state.holding, name
            slopes[name] = max(devices.world.why_not_held(state.opening, devices.gripper.stroke).slopes)
    assert max(slopes.values()) < math.radians(5), slopes  # flat on the pads
