"""The devices of a backend, built from the configuration: the application never knows which.

``sim``: PyBullet devices. (``hil`` and ``hardware`` add the real drivers; see the drivers issue.)
The returned ``Devices`` is a context manager that connects everything on entry and disables
and disconnects everything on exit, in reverse order, also after an error.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import numpy as np

from drivers.arm import Arm
from drivers.camera import Camera
from drivers.clock import Clock
from drivers.device import Device
from drivers.gripper import Gripper
from drivers.linear_axis import LinearAxis
from robot_app.config import Config, ConfigError
from robot_app.robot_model import RobotSpec, robot_spec
from sim.camera_placement import perturbed_placement
from sim.sim_arm import SimArm
from sim.sim_axis import SimLinearAxis
from sim.sim_camera import SimCamera
from sim.sim_clock import SimClock
from sim.sim_gripper import SimGripper
from sim.world import SimWorld, WorldSettings


@dataclass
class Devices:
    arm: Arm
    axis: LinearAxis | None
    gripper: Gripper
    camera: Camera
    clock: Clock
    control_period: float  # s between two streamed commands
    world: SimWorld | None = None  # the simulated world, when there is one (hand-over, ground truth)
    extra: list[Device] = field(default_factory=list)  # further devices to connect (emulator links)

    @property
    def all(self) -> list[Device]:
        return [*self.extra, self.arm, *([self.axis] if self.axis else []), self.gripper, self.camera]

    def __enter__(self) -> Devices:
        try:
            for device in self.all:
                device.connect()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.close()

    def enable(self) -> None:
        for device in self.all:
            device.enable()

    def close(self) -> None:
        """Disable and disconnect every device, last first; one failing does not stop the others."""
        for device in reversed(self.all):
            with contextlib.suppress(Exception):
                device.disconnect()
        if self.world is not None:
            self.world.close()


def sim_world(config: Config) -> SimWorld:
    """The PyBullet world for this configuration (robot, table, walls, camera placed with jitter)."""
    spec = _simulated_spec(config)
    s, cam = config.sim, config.sim.camera
    rng = np.random.default_rng(config.seed)
    placement = perturbed_placement(
        cam.position,
        cam.look_at,
        cam.position_jitter,
        cam.look_at_jitter,
        rng,
        fov_deg=cam.fov_deg,
        near=cam.near,
        far=cam.far,
        width=config.camera.width,
        height=config.camera.height,
    )
    return SimWorld(
        WorldSettings(
            urdf=spec.urdf,
            gripper_root_link="robotiq_base",
            tcp_link=spec.tcp_frame,
            renderer=s.renderer,
            time_step=s.time_step,
            camera=placement,
            light_direction=s.light_direction,
            table_center=config.scene.table.center,
            table_size=config.scene.table.size,
            background_kind=s.background.kind,
            background_folder=Path(s.background.folder) if s.background.folder else None,
            background_color=s.background.color,
            seed=config.seed,
            object_grasp_width=s.object_grasp_width,
            object_max_size=s.object_max_size,
            object_mass=s.object_mass,
        )
    )


def _simulated_spec(config: Config) -> RobotSpec:
    if config.robot.name != "lbr4_robotiq":
        raise ConfigError(f"robot.name {config.robot.name!r}: the simulator models only 'lbr4_robotiq'")
    return robot_spec(config.robot.name)


def sim_devices(config: Config) -> Devices:
    spec = _simulated_spec(config)
    world = sim_world(config)
    clock = SimClock(world, config.sim.realtime)
    return Devices(
        arm=SimArm(world, spec.arm_joints),
        axis=SimLinearAxis(world, spec.axis_joint) if spec.axis_joint else None,
        gripper=SimGripper(world, clock, spec.gripper_joints),  # type: ignore[arg-type]
        camera=SimCamera(world, config.camera.fps),
        clock=clock,
        control_period=config.sim.time_step,
        world=world,
    )


def build_devices(config: Config) -> Devices:
    if config.backend == "sim":
        return sim_devices(config)
    raise ConfigError(f"backend {config.backend!r} is not available yet (only 'sim')")
