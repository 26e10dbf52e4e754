"""The PyBullet backend behind the device interfaces, driven by the executor (DIRECT mode)."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from drivers.camera import Label
from drivers.errors import LifecycleError, LimitViolation, StaleFrame
from drivers.gripper import ObjectStatus
from robot_app.config import load_config
from robot_app.execution.backends import build_devices
from robot_app.execution.executor import ExecutionError, MotionExecutor
from robot_app.execution.simulated import sim_world
from robot_app.planning.planner import Planner
from sim.object_catalog import UnknownObject, resolve_object

TRACKING_TOLERANCE = 0.03  # rad; measured worst case 0.021 rad along the default plan


@pytest.fixture(scope="module")
def config():
    return load_config(None, ["trajectory.n_points=12", "trajectory.second_pass=false", "sim.renderer=tiny"])


@pytest.fixture(scope="module")
def planned(config):
    planner = Planner(config)
    return planner, planner.plan()


@pytest.fixture
def devices(config):
    with build_devices(config) as devices:
        devices.enable()
        devices.axis.home()
        devices.gripper.activate()
        yield devices


def executor(devices, plan) -> MotionExecutor:
    return MotionExecutor(devices.arm, devices.axis, devices.clock, devices.control_period, plan.joint_names)


def test_executor_follows_the_plan_within_tolerance(devices, planned) -> None:
    planner, plan = planned
    trajectory = plan.passes[0].trajectory
    run = executor(devices, plan)
    run.follow(planner.move(run.current(), trajectory.positions[0]))
    errors, passed = [], []
    run.follow(
        trajectory,
        on_tick=lambda t: errors.append(np.max(np.abs(run.current() - trajectory.sample(t)[0]))),
        on_waypoint=lambda k, t: passed.append(k),
    )
    assert max(errors) < TRACKING_TOLERANCE
    assert passed == list(range(len(trajectory.times)))  # progress reported for every waypoint
    np.testing.assert_allclose(run.current(), trajectory.positions[-1], atol=TRACKING_TOLERANCE)
    assert devices.clock.now_ns() / 1e9 >= trajectory.duration  # simulated time moved in lockstep


def test_a_command_outside_the_limits_is_refused_and_not_applied(devices) -> None:
    state = devices.arm.read_state()
    target = state.positions.copy()
    target[1] = 2.5  # lbr_joint_2's limit is 120 deg = 2.094 rad
    with pytest.raises(LimitViolation, match=r"lbr_joint_2 commanded to 2\.5000, outside \[-2\.0944, 2\.0944\]"):
        devices.arm.command(target)
    for _ in range(50):
        devices.world.step()
    np.testing.assert_allclose(devices.arm.read_state().positions, state.positions, atol=1e-3)


def test_a_step_faster_than_the_velocity_limit_is_refused(devices) -> None:
    here = devices.arm.read_state().positions
    devices.arm.command(here)
    devices.world.step()
    jump = here.copy()
    jump[0] += 0.1  # 0.1 rad in one 4 ms cycle: 25 rad/s
    with pytest.raises(LimitViolation, match=r"lbr_joint_1 step 0\.10000 in 4\.0 ms exceeds the velocity limit"):
        devices.arm.command(jump)


def test_a_step_is_judged_over_the_commanders_own_period_when_it_gives_one(devices) -> None:
    """The emulated FRI controller passes its cycles since the last applied command: a skipped late
    answer makes the next step two cycles long, while the world (stepped by a starved thread in
    hil) may not have moved at all."""
    cycle = devices.control_period
    here = devices.arm.read_state().positions
    devices.arm.command(here)
    two_cycles = here.copy()
    two_cycles[0] += 1.8 * devices.arm.limits.velocity[0] * cycle  # within two cycles, not within one
    with pytest.raises(LimitViolation, match="lbr_joint_1 step"):
        devices.arm.command(two_cycles)  # over the world's time, which has not moved: one cycle at most
    devices.arm.command(two_cycles, period_s=2 * cycle)
    assert np.allclose(devices.arm.joints.last_command, two_cycles)


def test_motion_needs_enable_and_the_axis_needs_homing(config) -> None:
    with build_devices(config) as devices:
        with pytest.raises(LifecycleError, match="cannot command while connected"):
            devices.arm.command(devices.arm.read_state().positions)
        devices.axis.enable()
        with pytest.raises(LifecycleError, match="before homing"):
            devices.axis.command(0.0)


def test_executor_refuses_a_trajectory_that_does_not_start_here(devices, planned) -> None:
    _, plan = planned
    trajectory = plan.passes[0].trajectory
    far = trajectory.positions[0].copy()
    far[3] += 0.5
    devices.world.step()
    run = executor(devices, plan)
    if np.max(np.abs(run.current() - trajectory.positions[0])) < 0.1:
        pytest.skip("robot happens to start at the trajectory")
    with pytest.raises(ExecutionError, match="from the trajectory's start"):
        run.follow(trajectory)


def test_a_robot_stopped_short_of_its_goal_holds_and_says_so(devices, planned) -> None:
    """Something the planner does not know of (a box where the gripper goes) stops the arm: the
    move ends with an error naming the joint, not with the next motion starting from elsewhere."""
    planner, plan = planned
    run = executor(devices, plan)
    rest, start = run.current(), plan.passes[0].trajectory.positions[0]
    run.follow(planner.move(rest, start))
    tcp, _ = devices.world.tcp_pose()
    run.follow(planner.move(run.current(), rest))
    world = devices.world
    box = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.08, 0.08, 0.08], physicsClientId=world.client)
    p.createMultiBody(0.0, box, -1, tcp.tolist(), physicsClientId=world.client)
    with pytest.raises(ExecutionError, match=r"the robot stopped \d\.\d+ short of the end of its motion at \w+"):
        run.follow(planner.move(run.current(), start))


def test_gripper_detects_an_object_like_gobj(devices, config) -> None:
    g = config.gripper
    gripper = devices.gripper
    gripper.close(g.speed, g.force)
    empty = gripper.wait(5.0)
    assert empty.object_status is ObjectStatus.AT_TARGET and empty.opening < 0.002 and not empty.holding
    gripper.open(g.speed, g.force)
    assert gripper.wait(5.0).opening == pytest.approx(0.085, abs=0.002)
    devices.world.hand_over("cube")  # scaled to a cube of sim.object_grasp_width
    gripper.close(g.speed, g.force)
    held = gripper.wait(5.0)
    assert held.holding and held.opening == pytest.approx(config.sim.object_grasp_width, abs=0.006)
    with pytest.raises(ValueError, match=r"force 500.0 N outside \[20.0, 235.0\] N"):
        gripper.go_to(0.0, 0.1, 500.0)


def test_losing_the_object_changes_the_status(devices, config) -> None:
    g = config.gripper
    devices.world.hand_over("jenga")
    devices.gripper.close(g.speed, g.force)
    assert devices.gripper.wait(5.0).holding
    devices.world.remove_object()  # it slips out and is gone: the jaws close on nothing
    for _ in range(10):
        devices.world.step()
    assert devices.gripper.read_state().object_status is ObjectStatus.MOVING
    lost = devices.gripper.wait(5.0)
    assert lost.object_status is ObjectStatus.AT_TARGET and not lost.holding


def test_object_stays_in_the_gripper_along_the_whole_trajectory(devices, planned, config) -> None:
    planner, plan = planned
    trajectory = plan.passes[0].trajectory
    run = executor(devices, plan)
    run.follow(planner.move(run.current(), trajectory.positions[0]))
    held = devices.world.hand_over("mug")
    devices.gripper.close(config.gripper.speed, config.gripper.force)
    assert devices.gripper.wait(5.0).holding
    world = devices.world

    def relative_pose() -> np.ndarray:
        tcp_position, tcp_orientation = world.tcp_pose()
        position, orientation = p.getBasePositionAndOrientation(held.body, physicsClientId=world.client)
        inverse = p.invertTransform(tcp_position, tcp_orientation)
        local, _ = p.multiplyTransforms(inverse[0], inverse[1], position, orientation)
        return np.array(local)

    start = relative_pose()
    drift, pixels = [], []

    def tick(t: float) -> None:
        drift.append(np.linalg.norm(relative_pose() - start))
        if len(drift) % 100 == 0:
            pixels.append(int((devices.camera.latest(1.0).labels == Label.OBJECT).sum()))

    run.follow(trajectory, on_tick=tick)
    assert max(drift) < 0.003  # m: attached, not sliding in the jaws
    assert min(pixels) > 0 and np.median(pixels) > 2000  # in view throughout (partly hidden at some views)
    assert devices.gripper.read_state().holding


def test_camera_renders_at_its_own_rate_and_refuses_stale_frames(devices, config) -> None:
    camera = devices.camera
    first = camera.latest(0.1)
    assert first.image.shape == (config.camera.height, config.camera.width, 3) and first.image.dtype == np.uint8
    assert set(np.unique(first.labels)) <= {int(label) for label in Label}
    assert camera.latest(0.1) is first  # same frame period: the same frame
    period_ns = 1e9 / config.camera.fps
    devices.clock.sleep_until(round((first.index + 1) * period_ns))
    second = camera.latest(0.1)
    assert second.index == first.index + 1 and second.timestamp_ns > first.timestamp_ns
    step_ns = int(config.sim.time_step * 1e9)
    devices.clock.sleep_until(round((second.index + 1) * period_ns) - 2 * step_ns)  # same period, later
    with pytest.raises(StaleFrame, match="s old"):
        camera.latest(0.001)


def test_world_is_deterministic_under_its_seed(config) -> None:
    def render(seed: int) -> np.ndarray:
        world = sim_world(config.model_copy(update={"seed": seed}))
        try:
            return world.render()[0]
        finally:
            world.close()

    assert np.array_equal(render(3), render(3))
    assert not np.array_equal(render(3), render(4))


def test_objects_by_name_number_and_path(tmp_path) -> None:
    assert resolve_object("duck").name == "duck_vhacd.urdf"
    assert resolve_object("random_042").name == "042.urdf"
    mesh = resolve_object("torus")
    assert resolve_object(str(mesh)) == mesh
    with pytest.raises(UnknownObject, match=r"random_000 \.\. random_999"):
        resolve_object("random_1234")
    with pytest.raises(UnknownObject, match="not a known model"):
        resolve_object(str(tmp_path / "nothing.urdf"))


def test_every_named_object_is_scaled_to_the_gripper(config) -> None:
    world = sim_world(config)
    try:
        for name in ("mug", "duck", "teddy", "lego", "jenga", "random_007", "torus"):
            held = world.hand_over(name)
            low, high = (np.array(v) for v in p.getAABB(held.body, -1, physicsClientId=world.client))
            size = high - low
            assert size.max() <= config.sim.object_max_size + 0.01, name
            assert size.min() <= config.sim.object_grasp_width + 0.01, name
    finally:
        world.close()
