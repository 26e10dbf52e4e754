"""Learning the robot from a robot-only session: robot masks, synthesis, training, a report.

This is what an operator runs once per setup (``robot-app learn-robot``). Views whose flow or jaws
showed too little motion are skipped and listed, never turned into bad training data.
"""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from tqdm import tqdm

from calibration_free.gripper_spots import NoGripperMotionError
from calibration_free.occluders import Occluder, crop_to_mask, load_occluders, split_occluders
from calibration_free.robot_samples import RobotSample, UnusableViewError, robot_sample
from calibration_free.robot_segmenter import RobotSegmenter
from calibration_free.robot_synthesis import RobotSynthesis
from calibration_free.segmentation_network import WeightsError, build_network
from calibration_free.segmentation_trainer import Trainer, TrainHistory
from calibration_free.training_backgrounds import BackgroundSource
from robot_app.config import Config
from robot_app.method_settings import (
    motion_mask_settings,
    network_spec,
    optical_flow,
    synthesis_settings,
    train_settings,
)
from robot_app.session import ROLES_JAWS, ROLES_TRIPLE, Session
from sim.occluder_renders import render_occluders
from sim.world import Label

log = logging.getLogger(__name__)


def session_robot_samples(session: Session, config: Config) -> tuple[list[RobotSample], list[str]]:
    """A robot sample per view that has its triple and its jaw frames; the reasons for the others."""
    if session.manifest["kind"] != "robot_only":
        raise ValueError(
            f"{session.directory}: a {session.manifest['kind']} session; the robot is learnt from a robot-only one"
        )
    flow, settings = optical_flow(config), motion_mask_settings(config)
    min_part_area = config.gripper_spots.min_part_area
    rng = np.random.default_rng(config.seed)
    keys = {p.key for p in session.poses}
    samples, skipped = [], []
    triples = [p for p in session.poses if not p.key.endswith("_jaws")]
    for pose in tqdm(triples, desc="robot masks", unit="view"):
        if f"{pose.key}_jaws" not in keys:
            skipped.append(f"{pose.key}: no jaw frames recorded")
            continue
        try:
            triple = tuple(session.image(pose.key, role) for role in ROLES_TRIPLE)
            jaws = tuple(session.image(f"{pose.key}_jaws", role) for role in ROLES_JAWS)
            samples.append(robot_sample(pose.key, flow, triple, jaws, settings, min_part_area, rng))  # type: ignore[arg-type]
        except (UnusableViewError, NoGripperMotionError) as exc:
            skipped.append(str(exc))
    return samples, skipped


def split_views(samples: list[RobotSample], fraction: float) -> tuple[list[RobotSample], list[RobotSample]]:
    """Disjoint training and validation views: every k-th view validates."""
    step = max(2, round(1 / fraction))
    validation = samples[::step]
    training = [s for k, s in enumerate(samples) if k % step]
    if not training or not validation:
        raise ValueError(f"{len(samples)} usable views: too few to split into training and validation")
    return training, validation


def occluders(config: Config) -> list[Occluder]:
    """From the configured folder, else the built-in renders of models that are never test objects."""
    r = config.robot_seg
    if r.occluders is not None:
        return load_occluders(Path(r.occluders))
    renders = render_occluders(r.builtin_occluders, config.seed, config.sim.renderer)
    return [crop_to_mask(image, mask) for image, mask in renders if mask.any()]


def datasets(config: Config, samples: list[RobotSample], object_class: bool) -> tuple[RobotSynthesis, RobotSynthesis]:
    r = config.robot_seg
    train_views, validation_views = split_views(samples, r.validation_fraction)
    train_occluders, validation_occluders = split_occluders(occluders(config), r.validation_fraction)
    settings = synthesis_settings(config, object_class)
    backgrounds = BackgroundSource(Path(r.backgrounds) if r.backgrounds else None)
    train = RobotSynthesis(train_views, train_occluders, backgrounds, r.train_samples, config.seed, settings)
    validation = RobotSynthesis(validation_views, validation_occluders, None, r.val_samples, config.seed + 1, settings)
    return train, validation


def train_network(
    config: Config, samples: list[RobotSample], model: Path, resume: bool, object_class: bool
) -> TrainHistory:
    r = config.robot_seg
    weights = None
    if r.encoder_weights == "imagenet":
        if r.encoder_weights_path is None:
            raise WeightsError("robot_seg.encoder_weights is imagenet but robot_seg.encoder_weights_path is not set")
        weights = Path(r.encoder_weights_path)
    spec = network_spec(config, object_class)
    train, validation = datasets(config, samples, object_class)
    trainer = Trainer(spec, build_network(spec, weights), train, validation, train_settings(config), model)
    if resume:
        trainer.resume()
        log.info("resuming %s at step %d", model, trainer.step)
    return trainer.run()


def training_report(history: TrainHistory, path: Path) -> None:
    """Loss and validation IoU against the step, as a PNG for a person to judge the training."""
    fig, (loss_ax, iou_ax) = plt.subplots(1, 2, figsize=(10, 4))
    if history.losses:
        steps, losses = zip(*history.losses, strict=True)
        loss_ax.plot(steps, losses, marker=".")
    loss_ax.set(title="training loss (weighted)", xlabel="step", yscale="log")
    if history.validation_iou:
        steps, ious = zip(*history.validation_iou, strict=True)
        iou_ax.plot(steps, ious, marker="o", color="tab:green")
    iou_ax.set(title="validation robot IoU", xlabel="step", ylim=(0, 1))
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def robot_iou(segmenter: RobotSegmenter, session: Session, every: int = 1) -> float:
    """Robot IoU (arm and gripper, pixels pooled) of ``segmenter`` on every ``every``-th pose frame of
    a session with ground truth. The held object is neither: where it hides the robot, so must the
    prediction."""
    if not session.has_labels():
        raise ValueError(f"{session.directory}: has no ground-truth labels (record it in simulation)")
    intersection = union = 0
    for pose in [p for p in session.poses if not p.key.endswith("_jaws")][::every]:
        truth = np.isin(session.labels(pose.key, "pose"), (Label.ROBOT, Label.GRIPPER))
        predicted = segmenter.robot_mask(session.image(pose.key, "pose"))
        intersection += int((truth & predicted).sum())
        union += int((truth | predicted).sum())
    return intersection / union if union else 1.0
