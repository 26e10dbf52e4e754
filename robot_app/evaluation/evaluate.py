"""``robot-app evaluate``: the paper's evaluation in simulation (Tables 1-3, the ablation, figures).

The dry run's steps (robot_app/evaluation/dry_run.py) with the evaluation's job: the robot-only recording,
the robot network (or ``--model``), the object-agnostic baseline, the two networks of the
ablation's training rows (retrained with a step off), and a capture of every object (each small
one at its own size, the deformable ones apart). Then every capture is scored: all methods on the
annotated poses (Tables 1 and 3), the ablation's cells (Table 2), and a qualitative page shows a
pose of a few objects, from ours' best to its worst. Everything lands in ``evaluation.out``; a
re-run reuses the recordings, networks and captures found there (delete one to redo it) and
scores again.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calibration_free.flow.cache import CachedFlow
from calibration_free.flow.registry import create_flow
from calibration_free.robot_net.network import CheckpointError
from calibration_free.robot_net.segmenter import RobotSegmenter
from drivers.errors import DeviceError
from robot_app.capture.capture import CaptureStopped
from robot_app.capture.recorder import GraspError
from robot_app.config import Config, EvaluationConfig, updated
from robot_app.evaluation.ablation import OURS, RETRAINED, TRUTH, AblationCells, ablation_cells
from robot_app.evaluation.dry_run import DryRun, Say
from robot_app.evaluation.figures import FigureRow, figure_row, write_figure
from robot_app.evaluation.report import EvaluationResult, write_report
from robot_app.evaluation.scoring import (
    ObjectResult,
    annotated,
    method_settings,
    pose_recordings,
    predicted_robot_masks,
    score_object,
    truth_robot_masks,
    with_robot_masks,
)
from robot_app.execution.executor import ExecutionError
from robot_app.robot_network import load_segmenter
from robot_app.robot_only.prior import RobotPrior
from robot_app.robot_only.sensor_noise import noise_adapted
from robot_app.robot_only.spots import Spots
from robot_app.robot_only.still_background import capture_background, robot_only_background
from robot_app.robot_only.tables import load_view_tables
from robot_app.segmentation.online_worker import SegmentationError
from robot_app.session.errors import SessionError
from robot_app.session.store import Session


def evaluation_job(
    config: Config, quick: bool, objects: list[str] | None = None, out: Path | None = None
) -> tuple[EvaluationConfig, Config]:
    """The evaluation's settings and configuration: ``--quick`` puts its smoke-test sizes (and its
    training budget) in place, ``--objects`` and ``--out`` replace the configured ones."""
    job = config.evaluation
    if quick:
        q = job.quick
        job = job.model_copy(update=q.model_dump(exclude={"time_budget_s", "val_samples"}))
        training = {"val_samples": q.val_samples, "training": {"time_budget_s": q.time_budget_s}}
        config = updated(config, {"robot_seg": training})
    if objects is not None:
        job = job.model_copy(update={"objects": objects})
    if out is not None:
        job = job.model_copy(update={"out": str(out)})
    return EvaluationConfig.model_validate(job.model_dump()), config


CAPTURE_FAILURES = (DeviceError, GraspError, ExecutionError, SegmentationError, CaptureStopped, SessionError)


@dataclass(frozen=True)
class Networks:
    ours: RobotSegmenter
    retrained: dict[str, RobotSegmenter]  # the ablation's, by RETRAINED key
    obj_agn: RobotSegmenter | None


@dataclass(frozen=True)
class RobotOnly:
    """The robot-only session and what it tells the scoring of every capture at each view."""

    session: Session
    spots: Spots
    prior: RobotPrior
    background: np.ndarray  # its still background, uint8: what ours compares with online


class Evaluation:
    def __init__(self, config: Config, say: Say, job: EvaluationConfig, model: Path | None = None) -> None:
        if model is not None and not model.is_file():
            raise CheckpointError(f"--model {model}: no such file (omit --model to train the robot network)")
        self.job = job
        self.steps = DryRun(config, say, job, model)
        self.config = self.steps.config
        self.out = self.steps.out
        self.say = say
        self.seconds: dict[str, float] = {}
        self.figure: list[tuple[float, FigureRow]] = []  # (ours' object mIoU, the object's example)

    def run(self, command: str = "") -> EvaluationResult:
        started = time.perf_counter()
        self._prepare()
        networks, robot_only = self._networks(), self._robot_only()
        objects, ablation, failed = self._objects(self.job.objects, networks, robot_only, with_ablation=True)
        deformable, _, failed_deformable = self._objects(self.job.deformable, networks, robot_only, with_ablation=False)
        if not objects:
            raise SessionError(f"no object could be captured: {failed}")
        self.seconds["total"] = time.perf_counter() - started
        failed |= failed_deformable
        result = EvaluationResult(objects, ablation, deformable, self.seconds, command, failed)
        self.say(write_report(result, self.out))
        write_figure(self._figure_rows(), self.out / "qualitative.png")
        self.say(f"report in {self.out}: evaluation.md, table*.csv, summary.json, per_object.png, qualitative.png")
        return result

    @contextmanager
    def _timed(self, step: str) -> Iterator[None]:
        started = time.perf_counter()
        yield
        self.seconds[step] = time.perf_counter() - started

    def _prepare(self) -> None:
        """Recording and networks: ours and Obj-Agn as the dry run trains them, then the retrained ones."""
        with self._timed("robot-only recording"):
            self.steps.record_robot_only()
        with self._timed("training the robot network and Obj-Agn"):
            self.steps.train_networks()
        for key, changes in RETRAINED.items():
            with self._timed(f"training {key}"):
                config = updated(self.config, {"robot_seg": changes})
                self.steps.train(self._network_path(key), config, f"ablation network {key}")

    def _network_path(self, key: str) -> Path:
        return self.out / f"robot_seg_{key}.pt"

    def _networks(self) -> Networks:
        retrained = {key: load_segmenter(self.config, self._network_path(key), object_class=False) for key in RETRAINED}
        obj_agn = None
        if self.job.obj_agn:
            obj_agn = load_segmenter(self.config, self.steps.obj_agn_model, object_class=True)
        return Networks(load_segmenter(self.config, self.steps.model, object_class=False), retrained, obj_agn)

    def _robot_only(self) -> RobotOnly:
        path = self.steps.robot_only
        session = Session(path)
        return RobotOnly(session, *load_view_tables(path, self.config), robot_only_background(session, self.config))

    def _objects(
        self, names: list[str], networks: Networks, robot_only: RobotOnly, with_ablation: bool
    ) -> tuple[dict[str, ObjectResult], dict[str, AblationCells], dict[str, str]]:
        """Each object's result and ablation cells; an object whose capture fails is reported and
        left out, and the others go on (a re-run tries it again and reuses the rest)."""
        results, cells, failed = {}, {}, {}
        for name in names:
            try:
                results[name], object_cells = self._object(name, networks, robot_only, with_ablation)
            except CAPTURE_FAILURES as exc:
                failed[name] = f"{type(exc).__name__}: {exc}"
                self.say(f"{name}: not evaluated, the capture failed ({exc}); going on with the others")
                continue
            if object_cells is not None:
                cells[name] = object_cells
        return results, cells, failed

    def _object(
        self, name: str, networks: Networks, robot_only: RobotOnly, with_ablation: bool
    ) -> tuple[ObjectResult, AblationCells | None]:
        """Capture (or reuse) ``name`` and score it."""
        with self._timed(f"capture {name}"):
            session_dir = self.steps.capture(name, object_config(self.config, self.job, name))
        with self._timed(f"scoring {name}"):
            result, cells = self._score(Session(session_dir), networks, robot_only, with_ablation)
        self.say(result_line(result))
        return result, cells

    def _score(
        self, capture: Session, networks: Networks, robot_only: RobotOnly, with_ablation: bool
    ) -> tuple[ObjectResult, AblationCells | None]:
        """Every method on the annotated poses; with ``with_ablation`` also the ablation's cells and the
        object's example for the figure. The flow of each pose is estimated once for all of it; the
        thresholds are those the robot-only session's noise asks."""
        config = noise_adapted(self.config, robot_only.session)
        poses = annotated(capture, config.metrics.annotated_fraction)
        backgrounds = capture_background(capture, config), robot_only.background
        prior = robot_only.prior
        ours = pose_recordings(
            capture, robot_only.session, robot_only.spots, poses, networks.ours.robot_mask, backgrounds, prior
        )
        oracle = with_robot_masks(ours, truth_robot_masks(capture, poses))
        flow, settings = CachedFlow(create_flow(config.flow)), method_settings(config)
        obj_agn = networks.obj_agn.object_mask if networks.obj_agn else None
        result = score_object(capture, ours, oracle, flow, settings, obj_agn)
        if not with_ablation:
            return result, None
        recordings = {OURS: ours, TRUTH: oracle}
        for key, network in networks.retrained.items():
            masks = predicted_robot_masks(ours, poses, network.robot_mask, prior)
            recordings[key] = with_robot_masks(ours, masks)
        example = figure_row(result.name, ours[len(ours) // 2], flow, settings, networks.obj_agn)
        self.figure.append((result.scores["Ours"].postprocessed.iou, example))
        return result, ablation_cells(config, recordings, flow)

    def _figure_rows(self) -> list[FigureRow]:
        """``figure_rows`` objects spread evenly from ours' best to its worst."""
        ranked = [row for _, row in sorted(self.figure, key=lambda item: -item[0])]
        count = min(self.job.figure_rows, len(ranked))
        picks = sorted({round(k * (len(ranked) - 1) / max(1, count - 1)) for k in range(count)})
        return [ranked[k] for k in picks]


def object_config(config: Config, job: EvaluationConfig, name: str) -> Config:
    """``config`` with the object's own size where ``job`` gives one (the small objects)."""
    size = job.object_max_size.get(name)
    return config if size is None else updated(config, {"sim": {"object_max_size": size}})


def result_line(result: ObjectResult) -> str:
    scores = ", ".join(f"{m} {100 * s.postprocessed.iou:.1f}" for m, s in result.scores.items())
    return f"{result.name}: mIoU % over {result.annotated} annotated poses: {scores}"
