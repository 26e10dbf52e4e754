"""The simulated backends. ``sim``: PyBullet devices in simulated time. ``hil``: the real drivers
against emulated devices over their real protocols (UDP, a pseudo-terminal, python-can's virtual
bus), PyBullet moving the emulated robot in wall-clock time. Imported only when one is asked for,
so a hardware run loads no simulator."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import numpy as np

from drivers.canopen.axis import CanopenAxis
from drivers.clock import WallClock
from drivers.device import Device
from drivers.fri.arm import FriArm
from drivers.fri.protocol import FriQuality
from drivers.fri.udp_socket import free_port
from drivers.robotiq.gripper import RobotiqGripper
from robot_app.config import Config, ConfigError, updated
from robot_app.execution.devices import Devices, connect_all, disconnect_all
from robot_app.planning.robot_model import RobotSpec, robot_spec
from sim.camera_placement import perturbed_placement
from sim.devices.arm import SimArm
from sim.devices.axis import SimLinearAxis
from sim.devices.camera import SimCamera
from sim.devices.clock import SimClock
from sim.devices.gripper import SimGripper
from sim.distractor import Walk
from sim.emulators.cia402 import Cia402Emulator
from sim.emulators.fri import FriEmulator, FriEmulatorSettings
from sim.emulators.robotiq import RobotiqEmulator
from sim.realtime_stepper import RealTimeStepper
from sim.render_server import RenderServer
from sim.world import SimWorld, WorldSettings

HIL_QUALITY_WINDOW_S = 2.5  # s the emulated controller judges link quality over: a 1 s stall is BAD, not UNACCEPTABLE


def sim_world(config: Config) -> SimWorld:
    """The PyBullet world for this configuration (robot, table, walls, camera placed with jitter)."""
    spec = _simulated_spec(config)
    s, cam, d = config.sim, config.sim.camera, config.sim.distractor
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
            light_gain=s.light_gain,
            clutter=s.clutter.count,
            distractor=Walk(d.speed, d.distance, d.span) if d.enabled else None,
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
        camera=SimCamera(world, clock, config.camera.fps, config.sim.sensor.noise),
        clock=clock,
        control_period=config.sim.time_step,
        world=world,
    )


@dataclass
class EmulatedCell:
    """The cell that hil runs talk to: a PyBullet world stepped in wall-clock time and an emulator
    serving each device's real protocol (FRI over UDP to 127.0.0.1, Modbus RTU on a pseudo-terminal,
    CiA 402 on python-can's virtual bus). Any driver configured for these endpoints talks to it as
    to the cell: the hil backend's, or the hardware backend's pointed here.
    A context manager: connect (stepper first, then the emulators) on entry, the reverse and the
    world closed on exit."""

    world: SimWorld
    arm: FriEmulator
    gripper: RobotiqEmulator
    axis: Cia402Emulator
    channel: str  # python-can virtual channel of the axis drive
    stepper: RealTimeStepper = field(init=False)

    def __post_init__(self) -> None:
        self.stepper = RealTimeStepper(self.world)

    @property
    def devices(self) -> list[Device]:
        return [self.stepper, self.arm, self.gripper, self.axis]

    def __enter__(self) -> EmulatedCell:
        connect_all(self.devices, self._close)
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self._close()

    def _close(self) -> None:
        disconnect_all(self.devices)
        self.world.close()


def emulated_cell(config: Config) -> EmulatedCell:
    """The emulators of ``config``'s cell (``drivers.*`` ids, counts and ports), not connected yet."""
    spec = _simulated_spec(config)
    world = sim_world(config)
    d = config.drivers
    # the emulated controller shares this process's GIL and cores: it tolerates the stalls the PC
    # side tolerates (hil.fri_link_loss_cycles, hil.fri_min_quality), judges quality over 2.5 s, not 0.4 s,
    # and starts command mode at hil.fri_start_quality: a whole window without a late answer may not come
    controller = FriEmulatorSettings(
        pc_port=d.fri.port,
        pc_host="127.0.0.1",
        cycle=d.fri.cycle,
        max_missed=config.hil.fri_link_loss_cycles,
        window=round(HIL_QUALITY_WINDOW_S / d.fri.cycle),
        start_quality=FriQuality[config.hil.fri_start_quality.upper()],
    )
    gripper = RobotiqEmulator(
        SimGripper(world, SimClock(world, False), spec.gripper_joints),  # type: ignore[arg-type]
        slave_id=d.robotiq.slave_id,
        open_count=d.robotiq.open_count,
        closed_count=d.robotiq.closed_count,
    )
    channel = f"hil-axis-{id(world)}"  # python-can's virtual bus of this rig alone
    sim_axis = SimLinearAxis(world, spec.axis_joint)  # type: ignore[arg-type]
    axis = Cia402Emulator(sim_axis, channel, d.axis.node_id, d.axis.counts_per_metre, sign=d.axis.sign)
    return EmulatedCell(world, FriEmulator(SimArm(world, spec.arm_joints), controller), gripper, axis, channel)


def hil_devices(config: Config) -> Devices:
    """The real FRI, Robotiq and CANopen drivers against the emulated cell, PyBullet behind it.

    The camera is the simulated one, rendered in a process of its own. Connect order: the render
    server, the cell, then the drivers, which need a device answering; disconnect runs in reverse.
    """
    config = updated(config, {"drivers": {"fri": {"port": free_port()}}})  # two hil runs at once never share one
    cell = emulated_cell(config)
    world, d, hil = cell.world, config.drivers, config.hil
    renderer = RenderServer(world.settings)
    clock = WallClock()
    fri = {
        "host": "127.0.0.1",
        "link_loss_cycles": hil.fri_link_loss_cycles,
        "min_quality": hil.fri_min_quality,
        "handshake_timeout": hil.fri_handshake_timeout,
    }
    axis = d.axis.model_copy(update={"interface": "virtual", "channel": cell.channel})
    return Devices(
        arm=FriArm(d.fri.model_copy(update=fri), cell.arm.arm.limits),
        axis=CanopenAxis(axis, cell.axis.axis.limits, command_period=d.fri.cycle),
        gripper=RobotiqGripper(d.robotiq.model_copy(update={"port": cell.gripper.port})),
        camera=SimCamera(
            world, clock, config.camera.fps, config.sim.sensor.noise, lambda: renderer.render(world.snapshot())
        ),
        clock=clock,
        control_period=d.fri.cycle,
        world=world,
        extra=[renderer, *cell.devices],
    )
