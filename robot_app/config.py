"""The one validated configuration schema, and loading it from YAML with dotted overrides.

Every setting's default, type, range and unit (its description) is written here or, for the
method's and the drivers' settings, in the settings class of the method or driver it belongs to,
which this schema holds as its section: ``config.flow`` is the flow's ``FlowSettings``,
``config.drivers.robotiq`` the driver's ``RobotiqSettings``. A file sets only what differs from
these defaults. Every error names the offending key and where it came from (the file or the
``--set`` override), so an operator can fix it without reading code.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import AfterValidator, BaseModel, Field, ValidationError, model_validator

from calibration_free.flow.registry import FlowSettings
from calibration_free.masks.change_detection import CdRgbSettings
from calibration_free.masks.gripper_spots import JawSettings
from calibration_free.masks.guided_filter import GuidedFilterSettings
from calibration_free.masks.motion import MotionMaskSettings
from calibration_free.masks.postprocess import PostprocessSettings
from calibration_free.masks.sensor_noise import NOISE_FACTOR
from calibration_free.masks.still_background import StillBackgroundSettings
from calibration_free.robot_net.synthesis_settings import SynthesisSettings
from calibration_free.robot_net.training_settings import TrainSettings
from calibration_free.settings import Settings
from drivers.canopen.axis import CanopenAxisSettings
from drivers.fri.settings import FriSettings, QualityName
from drivers.robotiq.settings import RobotiqSettings
from drivers.uvc_camera import UvcCameraSettings

Vec3 = tuple[float, float, float]
PositiveFloat = Annotated[float, Field(gt=0)]


class ConfigError(ValueError):
    """A configuration that cannot be used; the message names each bad key and its source."""


class TableConfig(Settings):
    """Obstacle for collision checks (and the table in simulation)."""

    center: Vec3 = Field((0.75, 0.0, -0.03), description="m, centre of the table box")
    size: tuple[PositiveFloat, PositiveFloat, PositiveFloat] = Field(
        (0.7, 1.2, 0.06), description="m, full extent x, y, z"
    )


class SceneConfig(Settings):
    table: TableConfig = TableConfig()


class RobotConfig(Settings):
    name: Literal["lbr4_robotiq", "panda"] = Field(
        "lbr4_robotiq",
        description="lbr4_robotiq (shipped URDF: linear axis + LBR4+ + 2F-85) | panda (example-robot-data)",
    )


class EllipseConfig(Settings):
    """TCP positions, looped, roughly parallel to the image plane."""

    n_points: int = Field(20, ge=3, description="n_e, points equally spaced by arc length")
    center: Vec3 = Field((0.70, 0.0, 0.40), description="m, centre of the ellipse")
    semi_axes: tuple[PositiveFloat, PositiveFloat] = Field((0.10, 0.06), description="m, along axis_u and axis_v")
    axis_u: Vec3 = Field((0.0, 1.0, 0.0), description="unitless, first in-plane axis of the ellipse")
    axis_v: Vec3 = Field((0.0, 0.0, 1.0), description="unitless, second in-plane axis (orthogonalised against axis_u)")


class TrajectoryConfig(Settings):
    """The paper's view trajectory (section 3.4, appendix Fibonacci)."""

    n_points: int = Field(301, gt=0, description="Fibonacci lattice points N per pass")
    camera_direction: Vec3 = Field(
        (1.0, 0.0, 0.0), description="unitless, rough direction from the ellipse centre to the camera; no calibration"
    )
    up: Vec3 = Field((0.0, 0.0, 1.0), description="unitless, up vector for building rotations from forward vectors")
    second_pass: bool = Field(True, description="repeat every view with the gripper turned 180 deg about the tool axis")
    axis_home: float = Field(0.0, description="m, linear-axis position the per-pose swing is centred on")
    axis_offset: float = Field(
        0.17,
        ge=0.0,
        description="m, amplitude of the linear-axis swing (period 4 poses) that keeps the whole robot moving; "
        "the two positions must not let the 24 cm carriage overlap itself",
    )
    ellipse: EllipseConfig = EllipseConfig()


class IkConfig(Settings):
    """Damped least squares on Pinocchio's Jacobian."""

    max_iterations: int = Field(100, gt=0, description="iterations per start")
    position_tolerance: PositiveFloat = Field(1e-4, description="m")
    rotation_tolerance: PositiveFloat = Field(1e-3, description="rad")
    damping: PositiveFloat = Field(1e-6, description="unitless, damping floor (added to the squared error)")
    posture_tolerance: PositiveFloat = Field(
        2e-3, description="rad, step size below which the pull toward the rest posture has settled"
    )
    rest_gain: float = Field(
        0.3, ge=0.0, le=1.0, description="unitless, fraction of the distance to the rest posture pulled per step"
    )
    axis_weight: PositiveFloat = Field(
        1000.0, description="unitless, cost of moving the linear axis relative to an arm joint"
    )
    limit_margin: float = Field(0.02, ge=0.0, description="rad (m for the axis), distance kept from every joint limit")
    restarts: int = Field(8, ge=0, description="further starts (rest posture, then perturbed rests) when one fails")


class PlannerConfig(Settings):
    axis_slack: float = Field(
        0.1, ge=0.0, description="m, how far IK may move the linear axis from its per-pose offset position"
    )
    check_collisions: bool = Field(
        True, description="self and table collisions, at every view and densely along the motion"
    )
    on_unreachable: Literal["skip", "refuse"] = Field(
        "skip", description="skip | refuse: what an unreachable or colliding view does to the plan"
    )
    max_unreachable_fraction: float = Field(
        0.05, ge=0.0, le=1.0, description="fraction of skipped views above which no command moves the robot"
    )


class MotionConfig(Settings):
    """Jerk-limited timing (Ruckig); lists are per planning joint, axis first."""

    speed_factor: float = Field(0.6, gt=0.0, le=1.0, description="fraction applied to every limit below")
    max_velocity: list[PositiveFloat] | None = Field(
        None, description="rad/s (m/s for the axis); null = the URDF's limits"
    )
    max_acceleration: list[PositiveFloat] = Field(
        [2.0, 3.0, 3.0, 3.5, 3.5, 5.0, 5.0, 5.0], description="rad/s^2 (m/s^2 for the axis)"
    )
    max_jerk: list[PositiveFloat] = Field(
        [10.0, 15.0, 15.0, 18.0, 18.0, 25.0, 25.0, 25.0], description="rad/s^3 (m/s^3 for the axis)"
    )
    waypoint_velocity_fraction: float = Field(
        0.6, ge=0.0, le=1.0, description="fraction of the velocity limit a view may be passed at"
    )

    @model_validator(mode="after")
    def _limits_have_one_length(self) -> MotionConfig:
        """The limit lists describe the same joints, so they must be equally long."""
        lengths = {"max_acceleration": len(self.max_acceleration), "max_jerk": len(self.max_jerk)}
        if self.max_velocity is not None:
            lengths["max_velocity"] = len(self.max_velocity)
        if len(set(lengths.values())) > 1:
            detail = ", ".join(f"{k} has {n}" for k, n in lengths.items())
            raise ValueError(f"limit lists differ in length: {detail}")
        return self


class CameraConfig(Settings):
    width: int = Field(736, ge=16, description="px, image width the method works at")
    height: int = Field(414, ge=16, description="px, image height")
    fps: PositiveFloat = Field(30.0, description="frames/s, nominal camera rate")


class DriversConfig(Settings):
    """The real cell's devices (backend hardware; hil runs FRI, Robotiq and CANopen against emulators)."""

    fri: FriSettings = FriSettings()
    robotiq: RobotiqSettings = RobotiqSettings()
    axis: CanopenAxisSettings = CanopenAxisSettings()
    camera: UvcCameraSettings = UvcCameraSettings()


class HilConfig(Settings):
    """Backend hil: the real drivers against emulated devices that share this machine's cores."""

    fri_link_loss_cycles: int = Field(
        1000, ge=1, description="drivers.fri.link_loss_cycles in hil runs (4 s): the emulated controller shares the GIL"
    )
    fri_min_quality: QualityName = Field(
        "bad", description="drivers.fri.min_quality in hil runs: stalls on shared cores miss cycles"
    )
    fri_start_quality: QualityName = Field(
        "ok",
        description="quality the emulated KRL program waits for before friStart (a loaded machine may not give "
        "perfect for a whole second)",
    )
    fri_handshake_timeout: PositiveFloat = Field(
        10.0,
        description="s, drivers.fri.handshake_timeout in hil runs: on loaded cores the emulated controller's quality "
        "may take several of its 2.5 s windows to reach fri_start_quality",
    )


class SimCameraConfig(Settings):
    """Where the simulated camera stands; the method never sees these numbers."""

    position: Vec3 = Field((1.22, 0.0, 0.52), description="m")
    look_at: Vec3 = Field((0.70, 0.0, 0.40), description="m")
    fov_deg: float = Field(50.0, gt=1.0, lt=179.0, description="deg, vertical field of view")
    near: PositiveFloat = Field(0.05, description="m, near clipping plane")
    far: PositiveFloat = Field(6.0, description="m, far clipping plane")
    position_jitter: float = Field(
        0.0, ge=0.0, description="m, standard deviation of a random shift of the position (seeded)"
    )
    look_at_jitter: float = Field(
        0.0, ge=0.0, description="m, standard deviation of a random shift of the look-at point (seeded)"
    )


class SimBackgroundConfig(Settings):
    kind: Literal["plain", "folder", "generated"] = Field(
        "generated", description="plain | folder (image files as wall textures) | generated (seeded textures)"
    )
    folder: str | None = Field(None, description="directory of .png/.jpg wall textures, for kind: folder")
    color: Vec3 = Field((0.75, 0.75, 0.72), description="RGB 0..1, wall colour for kind: plain")


class SensorConfig(Settings):
    """What a real camera adds: every session under its own light, noisy pixels."""

    noise: float = Field(2.0, ge=0.0, description="grey levels, standard deviation of the sensor noise per pixel")
    illumination_change: float = Field(
        0.1,
        ge=0.0,
        lt=1.0,
        description="fraction, how much the room light differs (smoothly over the image) per session",
    )


class ClutterConfig(Settings):
    """Static pieces standing behind the robot, as in a cell that is not an empty room (sim/clutter.py)."""

    count: int = Field(
        0,
        ge=0,
        le=60,
        description="pieces: boxes, cylinders and spheres of random size and colour (seeded by seed) on the floor "
        "between the back wall and the robot base, at least 0.2 m behind it, within 1.4 m of it along y; "
        "background in the labels, no collision shape; 0 = none",
    )


class DistractorConfig(Settings):
    """A person walking to and fro behind the robot, where simulated time says (sim/distractor.py)."""

    enabled: bool = Field(False, description="a 1.7 m person of primitives passes behind the robot (background)")
    speed: PositiveFloat = Field(1.0, description="m/s, walking speed along y")
    distance: float = Field(
        0.36,
        ge=0.33,
        le=0.39,
        description="m behind the robot base the person walks: its 0.41 m wide body clear of the carriage (0.12 m "
        "behind the base) and of the back wall (0.6 m)",
    )
    span: PositiveFloat = Field(
        1.3, description="m, walks y from -span to +span and back, at -span at simulated time 0"
    )


class SimConfig(Settings):
    """The PyBullet stand-in for the hardware (backend sim, and the world behind hil)."""

    renderer: Literal["auto", "egl", "tiny"] = Field(
        "auto", description="auto (EGL when its plugin loads, else TinyRenderer) | egl | tiny"
    )
    realtime: bool = Field(False, description="pace simulated time to the wall clock (dry runs an operator watches)")
    time_step: float = Field(
        0.004, ge=0.0005, le=0.02, description="s, physics step = control cycle; simulated time advances in lockstep"
    )
    light_direction: Vec3 = Field(
        (0.6, -0.4, 1.0), description="unitless, direction toward the light (shading and shadows, either renderer)"
    )
    light_gain: PositiveFloat = Field(
        1.0,
        le=4.0,
        description="unitless, how brightly the cell is lit: every render times this (0.6 a dim cell, 1.3 a bright "
        "one; saturates at 255)",
    )
    camera: SimCameraConfig = SimCameraConfig()
    background: SimBackgroundConfig = SimBackgroundConfig()
    sensor: SensorConfig = SensorConfig()
    clutter: ClutterConfig = ClutterConfig()
    distractor: DistractorConfig = DistractorConfig()
    object_grasp_width: float = Field(
        0.065, gt=0.0, lt=0.085, description="m, objects are scaled so their grasped width is this (stroke 0.085)"
    )
    object_max_size: PositiveFloat = Field(0.18, description="m, and so that no side is longer than this")
    object_mass: PositiveFloat = Field(0.15, description="kg, mass given to every simulated object")


class GripperConfig(Settings):
    """How the capture grasps the object."""

    speed: float = Field(0.1, ge=0.02, le=0.15, description="m/s, jaw speed")
    force: float = Field(60.0, ge=20.0, le=235.0, description="N, grip force")


class RecordingConfig(Settings):
    frame_gap: int = Field(8, ge=1, description="frames between t-1, t and t+1 of a pose's flow triple")
    jaw_closed_opening: float = Field(
        0.04,
        ge=0.0,
        le=0.085,
        description="m, how far the jaws close for the gripper-spot frames (robot-only sessions)",
    )
    max_frame_age: PositiveFloat = Field(0.1, description="s, a camera frame older than this when needed is an error")
    poses: int | None = Field(None, ge=1, description="record only the first N views of each pass; null = all")


class StillBackgroundConfig(StillBackgroundSettings):
    """Per pixel, the median of a session's frames where the flow saw it still."""

    views: int = Field(40, ge=3, description="poses of a session its still background is taken from")
    online: bool = Field(
        True,
        description="online masks against the robot-only session's background (Ours); false: the flow's (Ours-Flow)",
    )
    refine: bool = Field(
        True, description="a finished capture re-segments every pose against its background (the dataset's masks)"
    )


class RobotPriorConfig(Settings):
    """The robot-only session's labels and frames at the same view decide the robot."""

    margin: float = Field(
        4.0, ge=0.0, description="px at 736x414, how far past the robot seen in those labels the network may add robot"
    )
    change_threshold: float = Field(
        20.0,
        gt=0.0,
        description="grey levels, inside a label a pixel differing more from both robot-only frames is not robot; "
        f"raised to {NOISE_FACTOR:g} x sqrt 2 x the measured sensor noise (frame against frame) where the camera is "
        "noisier",
    )
    reach: float = Field(
        8.0,
        ge=0.0,
        description="px at 736x414, how far each robot-only frame and its label may be shifted onto the capture's "
        "robot, which stands a few mm elsewhere at the same view; 0 = compared where they are",
    )
    tolerance: float = Field(
        1.0,
        ge=0.0,
        description="px at 736x414, once shifted, a pixel matching its robot-only frame this near it is robot: what "
        "one shift leaves a pixel off (a link turned otherwise) matches; 0 = pixel by pixel",
    )
    warn_joint_offset: float = Field(
        0.02,
        gt=0.0,
        description="rad, an arm joint farther than this from the robot-only session's at a view's frame is warned of",
    )
    warn_axis_offset: float = Field(
        0.02,
        gt=0.0,
        description="m, the linear axis farther than this from the robot-only session's at a view's frame is warned of",
    )


class BaselinesConfig(Settings):
    """The paper's baselines (section 4.3)."""

    cd_rgb: CdRgbSettings = CdRgbSettings()


class MetricsConfig(Settings):
    annotated_fraction: float = Field(
        0.15, gt=0.0, le=1.0, description="fraction of poses with ground truth, the same poses for every object"
    )


class RobotSegConfig(Settings):
    """The robot network (paper section 3.2, appendix "Training Details")."""

    model: str = Field(
        "models/robot_seg.pt", description="path, the trained robot network (written by learn-robot, read by capture)"
    )
    obj_agn_model: str = Field(
        "models/obj_agn.pt", description="path, the object-agnostic baseline network (learn-robot --obj-agn)"
    )
    encoder: str = Field("mobilenet_v2", description="segmentation-models-pytorch encoder of the DeepLabV3+")
    encoder_weights: Literal["imagenet"] | None = Field(
        None, description="null (train from scratch) | imagenet (read from encoder_weights_path; never downloaded)"
    )
    encoder_weights_path: str | None = Field(
        None, description="path of the ImageNet state dict of the encoder, for encoder_weights: imagenet"
    )
    input_size: tuple[int, int] = Field(
        (160, 288), description="px (H, W) the network sees; frames are resized to it and masks scaled back"
    )
    threads: int = Field(
        1, ge=1, description="torch threads for inference (the network runs beside the flow: 1 is faster on 2 cores)"
    )
    torchscript: bool = Field(False, description="trace the network with TorchScript for inference")
    guided_filter: GuidedFilterSettings = GuidedFilterSettings()
    backgrounds: str | None = Field(
        None, description="folder of background images (e.g. MS COCO train2017); null = generated ones"
    )
    occluders: str | None = Field(
        None, description="folder of RGBA PNG occluder crops; null = renders of pybullet_data random_900..999"
    )
    builtin_occluders: int = Field(100, ge=2, description="count of built-in occluder renders")
    train_samples: int = Field(45000, gt=0, description="synthetic training samples per epoch")
    val_samples: int = Field(
        300, gt=0, description="synthetic validation samples (each costs ~0.1 s of CPU per validation)"
    )
    validation_fraction: float = Field(
        0.1, gt=0.0, lt=1.0, description="fraction of views and of occluders held out for validation"
    )
    synthesis: SynthesisSettings = SynthesisSettings()
    training: TrainSettings = TrainSettings()


class CaptureConfig(Settings):
    """robot-app capture: an object handed over, turned through every view."""

    robot_session: str = Field(
        "sessions/robot_only",
        description="path, the robot-only session (same plan, camera unmoved) whose gripper spots are used",
    )
    grasp_attempts: int = Field(
        3, ge=1, description="hand-overs tried before giving up: closing on nothing, or losing it again at one view"
    )
    object_check_period: PositiveFloat = Field(
        0.25, description="s between checks, during a pass, that the object is still held (gOBJ)"
    )
    online_segmentation: bool = Field(
        True, description="segment in a worker process while capturing (else: robot-app segment later)"
    )


class DryRunConfig(Settings):
    """robot-app dry-run: the whole job in simulation."""

    out: str = Field("out/dry_run", description="path; a re-run reuses the finished steps found there")
    objects: list[str] = Field(
        default_factory=lambda: ["mug", "duck", "lego"],
        min_length=1,
        description="objects captured and scored (pybullet_data names, random_NNN, or paths)",
    )
    views: int | None = Field(
        60, ge=1, description="trajectory.n_points of every session of the job (null = as configured)"
    )
    poses: int | None = Field(None, ge=1, description="record only the first N views of each pass (null = all)")
    obj_agn: bool = Field(True, description="also train the object-agnostic baseline network and score it")
    obj_agn_time_budget_s: PositiveFloat = Field(300.0, description="s of training for that baseline")


def _test_objects(names: list[str]) -> list[str]:
    """random_900..999 are rendered as the robot network's training occluders: scoring on them would test on
    training data."""
    reserved = [n for n in names if re.fullmatch(r"random_9\d\d", n)]
    if reserved:
        raise ValueError(f"{', '.join(reserved)}: random_900..999 are the training occluders, never test objects")
    return names


TestObjects = Annotated[list[str], AfterValidator(_test_objects)]
EVALUATION_OBJECTS = [  # teddy, torus and soccerball are test objects of the scene suite (evaluation/suites/cells.yaml)
    *("mug", "duck", "lego", "jenga"),  # household models
    *("cube", "sphere"),  # small (object_max_size)
    *("random_167", "random_110"),  # thin rods (the second dark, like the walls' shadows)
    *("random_891", "random_698", "random_161", "random_788"),  # robot-coloured: arm blue (2), joint grey, black
    *("random_042", "random_333"),  # two more shapes
]


class EvaluationQuickConfig(Settings):
    """What ``--quick`` puts in place of the evaluation's sizes: a smoke run of every step, not a measurement."""

    out: str = Field("out/evaluation_quick", description="path")
    objects: TestObjects = Field(
        default_factory=lambda: ["mug", "random_891", "random_167"], min_length=1, description="names"
    )
    deformable: TestObjects = Field(default_factory=list, description="names")
    views: int = Field(12, ge=1, description="trajectory.n_points of every session")
    time_budget_s: PositiveFloat = Field(
        45.0, description="s of training per robot network (ours and each ablation network)"
    )
    obj_agn_time_budget_s: PositiveFloat = Field(30.0, description="s of training for the object-agnostic baseline")
    val_samples: int = Field(24, gt=0, description="synthetic validation samples per network (robot_seg.val_samples)")


class EvaluationConfig(DryRunConfig):
    """robot-app evaluate: the dry run's job and the paper's Tables 1-3, the ablation, figures (simulation)."""

    out: str = Field(
        "out/evaluation", description="path; a re-run reuses the recordings, networks and captures found there"
    )
    objects: TestObjects = Field(
        default_factory=lambda: list(EVALUATION_OBJECTS),
        min_length=1,
        description="names (random_900..999 refused: training occluders)",
    )
    deformable: TestObjects = Field(
        default_factory=lambda: ["cloth"], description="deformable objects, captured and tabulated apart; [] = none"
    )
    object_max_size: dict[str, PositiveFloat] = Field(
        default_factory=lambda: {"cube": 0.035, "sphere": 0.035},
        description="m per object, in place of sim.object_max_size (the small ones)",
    )
    figure_rows: int = Field(4, ge=1, description="objects (rows) on the qualitative page, from best to worst of ours")
    quick: EvaluationQuickConfig = EvaluationQuickConfig()


class Config(Settings):
    """Units are SI (m, rad, s) unless a description says otherwise; vectors are in the robot base frame
    (x toward the camera, z up, y to the left)."""

    backend: Literal["sim", "hil", "hardware"] = Field(
        "sim", description="sim | hil (real drivers against emulators) | hardware"
    )
    seed: int = Field(0, description="integer seed for everything random (sim scene, sampling, training order)")
    robot: RobotConfig = RobotConfig()
    scene: SceneConfig = SceneConfig()
    trajectory: TrajectoryConfig = TrajectoryConfig()
    ik: IkConfig = IkConfig()
    planner: PlannerConfig = PlannerConfig()
    motion: MotionConfig = MotionConfig()
    camera: CameraConfig = CameraConfig()
    drivers: DriversConfig = DriversConfig()
    hil: HilConfig = HilConfig()
    flow: FlowSettings = FlowSettings()
    motion_mask: MotionMaskSettings = MotionMaskSettings()
    still_background: StillBackgroundConfig = StillBackgroundConfig()
    gripper_spots: JawSettings = JawSettings()
    robot_prior: RobotPriorConfig = RobotPriorConfig()
    postprocess: PostprocessSettings = PostprocessSettings()
    baselines: BaselinesConfig = BaselinesConfig()
    metrics: MetricsConfig = MetricsConfig()
    sim: SimConfig = SimConfig()
    gripper: GripperConfig = GripperConfig()
    recording: RecordingConfig = RecordingConfig()
    capture: CaptureConfig = CaptureConfig()
    dry_run: DryRunConfig = DryRunConfig()
    evaluation: EvaluationConfig = EvaluationConfig()
    robot_seg: RobotSegConfig = RobotSegConfig()


def load_config(
    path: str | Path | None = None, overrides: list[str] = (), base: dict[str, Any] | None = None
) -> Config:
    """Read ``path`` (or ``base``, a stored configuration, or the defaults when both are None), apply
    ``key=value`` overrides, validate all of it."""
    source = str(path) if path is not None else "<stored configuration>" if base is not None else "<defaults>"
    raw = _read_yaml(Path(path)) if path is not None else copy.deepcopy(base) if base is not None else {}
    override_keys = {}
    for item in overrides:
        key, value = _parse_override(item)
        _set_dotted(raw, key, value, item)
        override_keys[key] = item
    try:
        return Config.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(_describe(exc, source, override_keys)) from None


def updated(config: Config, changes: dict[str, Any]) -> Config:
    """``config`` with the nested ``changes`` (sections as dicts) put in, validated again: a job's own settings."""

    def merge(base: dict, extra: dict) -> dict:
        return {
            k: merge(base[k], v) if isinstance(v, dict) and isinstance(base.get(k), dict) else v
            for k, v in extra.items()
        } | {k: v for k, v in base.items() if k not in extra}

    return Config.model_validate(merge(config.model_dump(), changes))


def _read_yaml(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise ConfigError(f"{path}: no such configuration file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of sections, got {type(data).__name__}")
    return data


def _parse_override(item: str) -> tuple[str, Any]:
    key, sep, text = item.partition("=")
    if not sep or not key.strip():
        raise ConfigError(f"--set {item!r}: expected dotted.key=value")
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"--set {item!r}: value is not valid YAML: {exc}") from None
    return key.strip(), value


def _set_dotted(raw: dict[str, Any], key: str, value: Any, item: str) -> None:
    """Place ``value`` at ``key``; the path must exist in the schema, so typos fail here, by name."""
    parts = key.split(".")
    model: type[BaseModel] = Config
    node = raw
    for depth, part in enumerate(parts):
        field = model.model_fields.get(part)
        if field is None:
            where = ".".join(parts[:depth]) or "the top level"
            raise ConfigError(f"--set {item}: unknown key {'.'.join(parts[: depth + 1])!r} (no {part!r} in {where})")
        if depth == len(parts) - 1:
            node[part] = value
            return
        sub = field.annotation
        if not (isinstance(sub, type) and issubclass(sub, BaseModel)):
            raise ConfigError(f"--set {item}: {'.'.join(parts[: depth + 1])!r} is a value, not a section")
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise ConfigError(f"--set {item}: {'.'.join(parts[: depth + 1])!r} in the file is not a section")
        node, model = child, sub


def _describe(exc: ValidationError, source: str, override_keys: dict[str, str]) -> str:
    lines = []
    for error in exc.errors():
        key = ".".join(str(p) for p in error["loc"]) or "<top level>"
        origin = next((f"--set {item}" for k, item in override_keys.items() if key.startswith(k)), source)
        shown = error.get("input")
        got = "" if error["type"] == "missing" or isinstance(shown, dict) else f" (got {shown!r})"
        lines.append(f"{origin}: {key}: {error['msg']}{got}")
    return "invalid configuration:\n  " + "\n  ".join(lines)
