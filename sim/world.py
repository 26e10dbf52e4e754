"""The PyBullet world: our robot on its linear axis, a table, textured walls, a camera, an object.

DIRECT mode, deterministic under a seed. The renderer is chosen before any body is loaded (the
EGL plugin requires it). The world owns simulated time: it advances only by ``step``, in fixed
steps of ``time_step``, which the simulated devices and the simulated clock share. PyBullet is
not safe to call from two threads at once: every call on the client holds ``lock`` (the
hardware-in-the-loop emulators step and read the world from their own threads). The world is
PyBullet's deformable world, so a cloth can be held (sim/deformable.py); rigid bodies move in it
bit for bit as in the plain world (a recorded session compared frame by frame and joint by joint).
What varies between cells beyond the camera and the walls (clutter behind the robot, a person
walking past, the light's strength) is visual only and leaves the physics as it is.
"""

from __future__ import annotations

import functools
import logging
import shutil
import tempfile
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet as p

from drivers.camera import Label
from sim.backgrounds import folder_textures, write_generated_textures
from sim.camera_placement import CameraPlacement
from sim.clutter import build_clutter
from sim.deformable import ClothSpec, hold_cloth, is_deformable, write_cloth
from sim.distractor import Distractor, Walk
from sim.grip_section import PadReach, Pose, broadside_shift
from sim.hold_report import HoldReport, hold_report
from sim.lighting import brightened, illumination_field, session_seed
from sim.object_catalog import MESH_SUFFIXES, resolve_object
from sim.quiet import quiet_c_output
from sim.renderer import Renderer
from sim.scale_aliases import ScaleAliases

log = logging.getLogger(__name__)

PALM_CLEARANCE = 0.03  # m from the TCP toward the palm that an object may reach (palm at 0.035)
PADS = PadReach(half_width=0.011, low=-0.035, high=0.020)  # the URDF's finger pads, in the TCP frame
WALL_DISTANCE = 0.6  # m behind the robot base
FLOOR_HEIGHT = -0.75  # m


def check_object(name: str) -> None:
    """``UnknownObject`` for a name the world could not hand over: checked before anything moves."""
    if not is_deformable(name):
        resolve_object(name)


@dataclass(frozen=True)
class WorldSettings:
    urdf: Path
    gripper_root_link: str  # this link and everything below it is labelled GRIPPER
    tcp_link: str
    renderer: str  # auto | egl | tiny
    time_step: float  # s
    camera: CameraPlacement
    light_direction: tuple[float, float, float]
    table_center: tuple[float, float, float]
    table_size: tuple[float, float, float]
    background_kind: str  # plain | folder | generated
    background_folder: Path | None
    background_color: tuple[float, float, float]
    seed: int
    object_grasp_width: float  # m
    object_max_size: float  # m
    object_mass: float  # kg
    light_gain: float = 1.0  # the cell's brightness, times the render (sim/lighting.py)
    clutter: int = 0  # static pieces behind the robot (sim/clutter.py)
    distractor: Walk | None = None  # a person walking behind the robot (sim/distractor.py); None: nobody


@dataclass(frozen=True)
class WorldState:
    joints: dict[int, float]  # robot joint index -> position (rad, m)
    held: tuple[str, float, tuple[float, ...], tuple[float, ...]] | None  # name, scale, position, quaternion
    steps: int = 0  # the world's steps: its simulated time, where the distractor walks


@dataclass
class HeldObject:
    name: str
    body: int
    scale: float
    constraint: int | None
    parts: tuple[int, ...] = ()  # further bodies of the object (a cloth's sheet), removed and labelled with it
    across: float = 0.0  # m, its box across the jaws (0 in a mirror world, whose jaws hold nothing)


def locked(method: Callable) -> Callable:
    """Run ``method`` holding the world's lock (see the module docstring)."""

    @functools.wraps(method)
    def wrapper(self: SimWorld, *args, **kwargs):
        with self.lock:
            return method(self, *args, **kwargs)

    return wrapper


class SimWorld:
    def __init__(self, settings: WorldSettings) -> None:
        self.lock = threading.RLock()
        self.settings = settings
        self.rng = np.random.default_rng(settings.seed)
        self.client = p.connect(p.DIRECT)
        self.renderer = Renderer(self.client, settings.renderer)
        p.resetSimulation(p.RESET_USE_DEFORMABLE_WORLD, physicsClientId=self.client)
        p.setGravity(0.0, 0.0, -9.81, physicsClientId=self.client)
        p.setTimeStep(settings.time_step, physicsClientId=self.client)
        self.steps = 0
        self.robot = p.loadURDF(str(settings.urdf), useFixedBase=True, physicsClientId=self.client)
        self.joints = self._name_map(1)
        self.links = self._name_map(12)
        self.fingers = tuple(link for name, link in self.links.items() if "finger" in name)
        self._robot_labels = self._robot_link_labels()
        self._texture_dir = Path(tempfile.mkdtemp(prefix="sim_textures_"))
        self._aliases = ScaleAliases(self._texture_dir)
        self._build_scene()
        self.held: HeldObject | None = None
        self.lighting: np.ndarray | None = None  # the session's illumination field (sim/lighting.py)

    def _name_map(self, field: int) -> dict[str, int]:
        count = p.getNumJoints(self.robot, physicsClientId=self.client)
        return {p.getJointInfo(self.robot, j, physicsClientId=self.client)[field].decode(): j for j in range(count)}

    def _robot_link_labels(self) -> np.ndarray:
        """Label per link index + 1 (index 0 is the base): static, robot or gripper."""
        count = p.getNumJoints(self.robot, physicsClientId=self.client)
        parents = [p.getJointInfo(self.robot, j, physicsClientId=self.client)[16] for j in range(count)]
        fixed = [p.getJointInfo(self.robot, j, physicsClientId=self.client)[2] == p.JOINT_FIXED for j in range(count)]
        gripper_root = self.links[self.settings.gripper_root_link]
        labels = np.full(count + 1, Label.BACKGROUND, dtype=np.uint8)
        for j in range(count):
            chain, moving, in_gripper = j, False, False
            while chain >= 0:
                moving |= not fixed[chain]
                in_gripper |= chain == gripper_root
                chain = parents[chain]
            labels[j + 1] = Label.GRIPPER if in_gripper else (Label.ROBOT if moving else Label.BACKGROUND)
        return labels

    def _build_scene(self) -> None:
        s = self.settings
        textures = self._wall_textures()
        half = np.asarray(s.table_size) / 2
        self.table = self._box(s.table_center, half, (0.55, 0.42, 0.30))
        self.wall = self._box((-WALL_DISTANCE - 0.05, 0.0, 1.0), (0.05, 3.5, 2.0), s.background_color)
        self.side_walls = [
            self._box((0.6, side * 3.0, 1.0), (2.5, 0.05, 2.0), s.background_color) for side in (-1.0, 1.0)
        ]
        self.floor = self._box((0.6, 0.0, FLOOR_HEIGHT - 0.05), (3.0, 3.5, 0.05), (0.5, 0.5, 0.5))
        for body in [self.wall, *self.side_walls, self.floor, self.table]:
            if textures:
                texture = textures[int(self.rng.integers(len(textures)))]
                tex_id = p.loadTexture(str(texture), physicsClientId=self.client)
                p.changeVisualShape(
                    body, -1, textureUniqueId=tex_id, rgbaColor=[1, 1, 1, 1], physicsClientId=self.client
                )
        self.clutter = build_clutter(self.client, s.clutter, s.seed, FLOOR_HEIGHT, WALL_DISTANCE)
        self.distractor = Distractor(self.client, s.distractor, FLOOR_HEIGHT) if s.distractor else None

    def _wall_textures(self) -> list[Path]:
        s = self.settings
        if s.background_kind == "plain":
            return []
        if s.background_kind == "folder":
            if s.background_folder is None:
                raise ValueError("sim.background.kind is 'folder' but sim.background.folder is not set")
            return folder_textures(s.background_folder)
        return write_generated_textures(self.rng, 5, self._texture_dir)

    def _box(self, center, half_extents, color) -> int:
        collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half_extents), physicsClientId=self.client)
        visual = p.createVisualShape(
            p.GEOM_BOX, halfExtents=list(half_extents), rgbaColor=[*color, 1.0], physicsClientId=self.client
        )
        return p.createMultiBody(0.0, collision, visual, list(center), physicsClientId=self.client)

    @property
    def time_ns(self) -> int:
        return round(self.steps * self.settings.time_step * 1e9)

    @locked
    def step(self) -> None:
        p.stepSimulation(physicsClientId=self.client)
        self.steps += 1

    @locked
    def render(self) -> tuple[np.ndarray, np.ndarray]:
        """RGB image and the label image (``Label`` values) of the current state, the distractor where it
        is at this simulated time."""
        cam = self.settings.camera
        if self.distractor is not None:
            self.distractor.place(self.steps * self.settings.time_step)
        out = self.renderer.render(
            cam.width, cam.height, cam.view_matrix(), cam.projection_matrix(), self.settings.light_direction
        )
        seg = out.segmentation
        body = np.where(seg >= 0, seg & ((1 << 24) - 1), -1)
        link = np.where(seg >= 0, seg >> 24, 0)
        labels = np.zeros(seg.shape, dtype=np.uint8)
        on_robot = body == self.robot
        labels[on_robot] = self._robot_labels[link[on_robot]]
        if self.held is not None:
            labels[np.isin(body, (self.held.body, *self.held.parts))] = Label.OBJECT
        return brightened(out.rgb, self.settings.light_gain), labels

    @locked
    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Position and quaternion (x, y, z, w) of the TCP link."""
        state = p.getLinkState(self.robot, self.links[self.settings.tcp_link], physicsClientId=self.client)
        return np.array(state[4]), np.array(state[5])

    @locked
    def hand_over(self, name: str, turned: bool = False) -> HeldObject:
        """Place object ``name`` between the open jaws, as an operator holds it out to the gripper.

        ``turned``: the re-grasp between the passes, the object turned 180 degrees about the axis
        between the fingers, so the side that faced the palm now faces away from it.

        The object is scaled so its narrowest side spans ``object_grasp_width`` (and no side is
        longer than ``object_max_size``), turned so that side lies between the finger pads, moved
        along them to where they meet it broadside (sim/grip_section.py), and pinned to the TCP by a
        fixed constraint (the operator's hand, then the grip), which the fingers close on. It
        collides with the fingers only, so the arm cannot knock it loose.
        """
        if self.held is not None:
            self.remove_object()
        if is_deformable(name):
            return self._hand_over_cloth(name, turned)
        path = resolve_object(name)
        extents, centre = self._local_box(path, 1.0)
        scale = float(
            min(self.settings.object_grasp_width / extents.min(), self.settings.object_max_size / extents.max())
        )
        rotation = _grasp_rotation(extents)
        if turned:
            rotation = np.diag([-1.0, 1.0, -1.0]) @ rotation  # 180 degrees about the tool's y axis
        along_tool = np.abs(rotation) @ (extents * scale)
        offset = np.array([0.0, 0.0, max(0.0, along_tool[2] / 2 - PALM_CLEARANCE)]) - rotation @ (centre * scale)
        body = self._load(path, scale)
        p.changeDynamics(body, -1, mass=self.settings.object_mass, lateralFriction=1.0, physicsClientId=self.client)
        self._collide_with_fingers_only(body)
        quaternion = _quaternion(rotation)
        tcp = self.tcp_pose()
        self._place(body, tcp, offset, quaternion)
        offset[0] -= broadside_shift(self.client, body, tcp, PADS, along_tool[0], along_tool[1])
        self._place(body, tcp, offset, quaternion)
        constraint = self._pin(body, offset.tolist(), quaternion)
        self.held = HeldObject(name, body, scale, constraint, across=float(along_tool[1]))
        log.info("object %s handed over (scale %.3f)", name, scale)
        return self.held

    def _place(self, body: int, tcp: Pose, offset: np.ndarray, quaternion: list[float]) -> None:
        position, orientation = p.multiplyTransforms(tcp[0], tcp[1], offset, quaternion)
        p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=self.client)

    def _pin(self, body: int, offset: list[float], quaternion: list[float]) -> int:
        """Fix ``body`` to the TCP at ``offset`` and ``quaternion`` (the hand, then the grip)."""
        constraint = p.createConstraint(
            self.robot,
            self.links[self.settings.tcp_link],
            body,
            -1,
            p.JOINT_FIXED,
            [0, 0, 0],
            offset,
            [0, 0, 0],
            parentFrameOrientation=quaternion,
            physicsClientId=self.client,
        )
        p.changeConstraint(constraint, maxForce=500.0, physicsClientId=self.client)
        return constraint

    def _hand_over_cloth(self, name: str, turned: bool) -> HeldObject:
        """A cloth held by a pinch of its top edge at the TCP, the sheet hanging from it (sim/deformable.py)."""
        spec = ClothSpec()
        mesh = write_cloth(self._texture_dir / name, spec, np.random.default_rng(self.settings.seed))
        rotation = np.diag([-1.0, 1.0, -1.0]) if turned else np.eye(3)
        quaternion = _quaternion(rotation)
        pose = p.multiplyTransforms(*self.tcp_pose(), [0, 0, 0], quaternion)
        tcp_link, mass = self.links[self.settings.tcp_link], self.settings.object_mass
        cloth = hold_cloth(self.client, mesh, spec, self.robot, tcp_link, pose, mass)
        self._collide_with_fingers_only(cloth.pinch)
        constraint = self._pin(cloth.pinch, [0, 0, 0], quaternion)
        self.held = HeldObject(name, cloth.pinch, 1.0, constraint, (cloth.sheet,), across=spec.pinch)
        log.info("deformable object %s handed over", name)
        return self.held

    def light_session(self, seed: int, subject: str, change: float) -> None:
        """Light the room for one recording session of ``subject`` (``change`` 0: as rendered); the same
        session resumed sees the same light."""
        cam = self.settings.camera
        size = (cam.height, cam.width)
        self.lighting = illumination_field(session_seed(seed, subject), size, change) if change > 0 else None

    @locked
    def snapshot(self) -> WorldState:
        """What a render shows: every robot joint's position, the held object's name, scale, pose, and the time."""
        indices = list(self.joints.values())
        positions = [state[0] for state in p.getJointStates(self.robot, indices, physicsClientId=self.client)]
        held = None
        if self.held is not None:
            position, orientation = p.getBasePositionAndOrientation(self.held.body, physicsClientId=self.client)
            held = (self.held.name, self.held.scale, tuple(position), tuple(orientation))
        return WorldState(dict(zip(indices, positions, strict=True)), held, self.steps)

    @locked
    def show(self, state: WorldState) -> None:
        """Put the robot and the object where ``state`` says, at its time (a mirror world that only renders:
        its steps are the shown world's, so its distractor walks where that world's does)."""
        self.steps = state.steps
        for index, position in state.joints.items():
            p.resetJointState(self.robot, index, position, physicsClientId=self.client)
        if state.held is None:
            self.remove_object()
            return
        name, scale, position, orientation = state.held
        if is_deformable(name):
            raise ValueError(f"object {name!r} is deformable: a mirror world replays rigid objects only (use sim)")
        if self.held is None or (self.held.name, self.held.scale) != (name, scale):
            self.remove_object()
            self.held = HeldObject(name, self._load(resolve_object(name), scale), scale, None)
        p.resetBasePositionAndOrientation(self.held.body, position, orientation, physicsClientId=self.client)

    @locked
    def why_not_held(self, opening: float, stroke: float) -> HoldReport | None:
        """Why the jaws, at ``opening`` of their ``stroke`` (m), do not hold the handed-over object, as the
        simulator sees it (sim/hold_report.py): for the message of a failed grasp or a slip; None without one."""
        return hold_report(self, opening, stroke)

    @locked
    def release_object(self) -> None:
        """Let go of the object: it falls unless the jaws hold it (used to lose it on purpose)."""
        if self.held is not None and self.held.constraint is not None:
            p.removeConstraint(self.held.constraint, physicsClientId=self.client)
            self.held.constraint = None

    @locked
    def remove_object(self) -> None:
        if self.held is not None:
            self.release_object()
            for body in (self.held.body, *self.held.parts):
                p.removeBody(body, physicsClientId=self.client)
            self.held = None

    def _collide_with_fingers_only(self, body: int) -> None:
        for link in self.links.values():
            enable = 1 if link in self.fingers else 0
            p.setCollisionFilterPair(self.robot, body, link, -1, enable, physicsClientId=self.client)
        p.setCollisionFilterPair(self.robot, body, -1, -1, 0, physicsClientId=self.client)

    def _local_box(self, path: Path, scale: float) -> tuple[np.ndarray, np.ndarray]:
        """Extents and centre of the object's bounding box in its base frame.

        PyBullet's base frame is a URDF's inertial frame, which need not be its link frame (teddy's
        lies 7 cm off it): the pose the world sets and pins is the base's, so the box is measured there.
        """
        probe = self._load(path, scale)
        p.resetBasePositionAndOrientation(probe, [0, 0, 0], [0, 0, 0, 1], physicsClientId=self.client)
        low, high = (np.array(v) for v in p.getAABB(probe, -1, physicsClientId=self.client))
        p.removeBody(probe, physicsClientId=self.client)
        return high - low, (high + low) / 2

    def _load(self, path: Path, scale: float) -> int:
        """Object file ``path`` at ``scale``, visual and collision alike (through a path per scale: ScaleAliases)."""
        path = self._aliases.path(path, scale)
        if path.suffix.lower() in MESH_SUFFIXES:
            collision = p.createCollisionShape(
                p.GEOM_MESH, fileName=str(path), meshScale=[scale] * 3, physicsClientId=self.client
            )
            visual = p.createVisualShape(
                p.GEOM_MESH, fileName=str(path), meshScale=[scale] * 3, physicsClientId=self.client
            )
            return p.createMultiBody(0.1, collision, visual, [0, 0, 0], physicsClientId=self.client)
        return p.loadURDF(str(path), [0, 0, 0], globalScaling=scale, physicsClientId=self.client)

    @locked
    def close(self) -> None:
        if p.isConnected(self.client):
            with quiet_c_output():  # the EGL plugin says goodbye on stdout
                p.disconnect(self.client)
        shutil.rmtree(self._texture_dir, ignore_errors=True)


def _grasp_rotation(extents: np.ndarray) -> np.ndarray:
    """Object-to-tool rotation: narrowest side across the jaws (tool y), longest along the tool axis."""
    order = np.argsort(extents)  # narrow, middle, long
    rotation = np.zeros((3, 3))
    rotation[1, order[0]] = 1.0
    rotation[0, order[1]] = 1.0
    rotation[2, order[2]] = 1.0
    if np.linalg.det(rotation) < 0:
        rotation[0, order[1]] = -1.0
    return rotation


def _quaternion(rotation: np.ndarray) -> list[float]:
    """PyBullet's (x, y, z, w) order of a rotation matrix."""
    return pin.Quaternion(rotation).coeffs().tolist()
