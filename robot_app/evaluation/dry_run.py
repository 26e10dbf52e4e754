"""The whole job in simulation, as ``make demo`` runs it.

Robot-only recording, robot-network training at a CPU budget (and the object-agnostic baseline),
a capture of every configured object with online segmentation, a COCO export of each, and the
scores of ours, the oracle and the baselines against PyBullet's ground truth. Each step writes
under ``dry_run.out``; a re-run reuses the steps that finished and resumes an interrupted capture,
so nothing done is lost when a later step fails.
"""

from __future__ import annotations

import json
import logging
import shutil
from collections.abc import Callable
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

from calibration_free.evaluation.metrics import mean_scores
from calibration_free.evaluation.tables import miou_table, postprocessing_table
from calibration_free.robot_net.samples import RobotSample
from calibration_free.robot_net.segmenter import RobotSegmenter
from calibration_free.robot_net.trainer import run_finished
from robot_app.capture.capture import Capture
from robot_app.capture.recorder import record_session
from robot_app.config import Config, DryRunConfig, updated
from robot_app.evaluation.scoring import ObjectResult, evaluate_capture, summary
from robot_app.export.coco import export_coco
from robot_app.planning.motion_plan import MotionPlan
from robot_app.robot_network import load_segmenter
from robot_app.robot_only.learning import train_network, training_report
from robot_app.robot_only.prior import RobotPrior
from robot_app.robot_only.spots import Spots
from robot_app.robot_only.tables import load_view_tables
from robot_app.robot_only.views import samples_line, session_robot_samples
from robot_app.segmentation.refinement import recorded_all
from robot_app.session.errors import SessionError
from robot_app.session.masks import capture_poses, refined_keys, segmented_poses
from robot_app.session.names import object_slug
from robot_app.session.store import Session

if TYPE_CHECKING:
    from robot_app.live_view.live_view import LiveView

log = logging.getLogger(__name__)
Say = Callable[[str], None]


class DryRun:
    """The dry run's steps, each reusing what an earlier run left in ``job.out``. The evaluation
    (robot_app/evaluation/evaluate.py) runs the same steps with its own job (output, objects, poses) and
    networks. ``view``: the live view every recording is shown in."""

    def __init__(
        self,
        config: Config,
        say: Say,
        job: DryRunConfig | None = None,
        model: Path | None = None,
        view: LiveView | None = None,
    ) -> None:
        self.job = job or config.dry_run
        self.out = Path(self.job.out)
        self.robot_only = self.out / "robot_only"
        self.model = model or self.out / "robot_seg.pt"
        self.obj_agn_model = self.out / "obj_agn.pt"
        overrides = {
            "capture": {"robot_session": str(self.robot_only)},
            "robot_seg": {"model": str(self.model), "obj_agn_model": str(self.obj_agn_model)},
            "recording": {"poses": self.job.poses},
        }
        if self.job.views is not None:
            overrides["trajectory"] = {"n_points": self.job.views}
        self.config = updated(config, overrides)
        self.say, self.view = say, view
        self._samples: list[RobotSample] | None = None

    def run(self) -> dict[str, ObjectResult]:
        self.prepare()
        results = {name: self.score(self.capture(name)) for name in self.job.objects}
        self._write_results(results)
        return results

    def prepare(self) -> None:
        """The robot-only session, the robot network and (when configured) the object-agnostic baseline."""
        self.record_robot_only()
        self.train_networks()

    def train_networks(self) -> None:
        self.train(self.model, self.config, "robot network")
        if self.job.obj_agn:
            budget = {"robot_seg": {"training": {"time_budget_s": self.job.obj_agn_time_budget_s}}}
            self.train(self.obj_agn_model, updated(self.config, budget), "object-agnostic baseline", object_class=True)

    def record_robot_only(self) -> None:
        if (self.robot_only / "manifest.json").is_file():
            session = Session(self.robot_only)
            expected = 2 * sum(len(p.views) for p in _plan(self.robot_only).passes)
            if len(session.poses) != expected:
                raise SessionError(
                    f"{self.robot_only}: an interrupted robot-only recording ({len(session.poses)} of {expected} "
                    "poses); delete it and run again"
                )
            self.say(f"reusing the robot-only session {self.robot_only}")
            return
        self.say(f"recording the robot-only session into {self.robot_only}")
        record_session(self.config, None, self.robot_only, lambda plan, seconds: None, view=self.view)

    def train(self, path: Path, config: Config, name: str, object_class: bool = False) -> None:
        """Train a network on the robot-only session's views with ``config`` into ``path``.

        A finished run there is reused; an interrupted one (its last periodic checkpoint) is resumed,
        never taken for a trained network.
        """
        resume = path.is_file()
        if resume and run_finished(path):
            self.say(f"reusing the trained network {path} (delete it to train again)")
            return
        if self._samples is None:
            self._samples, skipped = session_robot_samples(Session(self.robot_only), config)
            self.say(samples_line(self._samples, skipped))
        seconds = config.robot_seg.training.time_budget_s
        budget = "no time budget" if seconds is None else f"{seconds:.0f} s budget"
        self.say(f"{'resuming the interrupted' if resume else 'training the'} {name} ({budget}) into {path}")
        history = train_network(config, self._samples, path, resume=resume, object_class=object_class)
        training_report(history, path.with_suffix(".png"))
        self.say(f"{name}: validation IoU {history.validation_iou[-1][1]:.3f} at step {history.validation_iou[-1][0]}")

    def capture(self, name: str, config: Config | None = None) -> Path:
        """Capture ``name`` (with ``config``, else the job's), resuming an interrupted capture, and export it."""
        session_dir = self.out / "captures" / object_slug(name)
        resume = (session_dir / "manifest.json").is_file()
        run = not resume or not _complete(session_dir, (config or self.config).still_background.refine)
        if run:
            self.say(f"{'resuming' if resume else 'capturing'} {name} into {session_dir}")
            Capture(
                config or self.config, session_dir, None if resume else name, resume=resume, ask=None, view=self.view
            ).run()
        dataset = self.out / "datasets" / object_slug(name)
        if run and dataset.exists():
            shutil.rmtree(dataset)  # the capture ran: its masks are new, the old export is stale
        if not (dataset / "annotations.json").is_file():
            exported = export_coco(Session(session_dir), dataset)
            self.say(f"{name}: COCO dataset of {exported.images} images in {dataset}")
        return session_dir

    def score(self, session_dir: Path) -> ObjectResult:
        robot, obj_agn, spots, prior = self._scoring
        capture, robot_only = Session(session_dir), Session(self.robot_only)
        return evaluate_capture(self.config, capture, robot_only, spots, prior, robot, obj_agn)

    @cached_property
    def _scoring(self) -> tuple[RobotSegmenter, RobotSegmenter | None, Spots, RobotPrior]:
        """The trained networks, the spot table and the robot prior, read once for every object (after training)."""
        robot = load_segmenter(self.config, self.model, object_class=False)
        obj_agn = None
        if self.job.obj_agn:
            obj_agn = load_segmenter(self.config, self.obj_agn_model, object_class=True)
        return robot, obj_agn, *load_view_tables(self.robot_only, self.config)

    def _write_results(self, results: dict[str, ObjectResult]) -> None:
        text = results_markdown(results)
        (self.out / "evaluation.md").write_text(text)
        (self.out / "summary.json").write_text(json.dumps(summary(results), indent=1))
        self.say(text)


def results_markdown(results: dict[str, ObjectResult]) -> str:
    """Per-object mIoU (Table 1 shape) and vanilla vs post-processed averages (Table 3 shape)."""
    post = {name: {m: s.postprocessed for m, s in r.scores.items()} for name, r in results.items()}
    methods = list(next(iter(post.values())))
    vanilla = {m: mean_scores([r.scores[m].vanilla for r in results.values()]) for m in methods}
    processed = {m: mean_scores([r.scores[m].postprocessed for r in results.values()]) for m in methods}
    per_object = "\n".join(
        f"- {name}: "
        + ", ".join(f"{m} {100 * s.iou:.1f}/{100 * s.precision:.1f}/{100 * s.recall:.1f}" for m, s in by.items())
        for name, by in post.items()
    )
    return (
        "## Object mIoU per method (post-processed)\n\n"
        + miou_table(post)
        + "\n## mIoU / precision / recall, vanilla and post-processed (averages over objects)\n\n"
        + postprocessing_table(vanilla, processed)
        + "\n## Per object: mIoU/precision/recall %\n\n"
        + per_object
        + "\n"
    )


def _plan(session_dir: Path) -> MotionPlan:
    return MotionPlan.load(session_dir / "plan.json")


def _complete(session_dir: Path, refine: bool) -> bool:
    """Whether the capture recorded and segmented every view (and, with ``refine``, refined it)."""
    if not recorded_all(session_dir):
        return False
    session = Session(session_dir)
    poses = len(capture_poses(session))
    return len(segmented_poses(session)) == poses and (not refine or len(refined_keys(session)) == poses)
