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
from collections.abc import Callable, Iterable
from pathlib import Path

from calibration_free.metrics import Scores, mean_scores
from calibration_free.result_tables import miou_table, postprocessing_table
from calibration_free.robot_segmenter import RobotSegmenter
from robot_app.capture import Capture
from robot_app.coco_export import export_coco
from robot_app.config import Config
from robot_app.evaluation import METHOD_KEYS, ObjectResult, evaluate_capture
from robot_app.method_settings import network_spec
from robot_app.motion_plan import MotionPlan
from robot_app.pose_masks import capture_poses, segmented_poses
from robot_app.recorder import record_session
from robot_app.robot_learning import session_robot_samples, train_network, training_report
from robot_app.session import Session, SessionError
from robot_app.spot_table import load_spots

log = logging.getLogger(__name__)
Say = Callable[[str], None]


class DryRun:
    def __init__(self, config: Config, say: Say) -> None:
        self.out = Path(config.dry_run.out)
        self.robot_only = self.out / "robot_only"
        self.model = self.out / "robot_seg.pt"
        self.obj_agn_model = self.out / "obj_agn.pt"
        overrides = {
            "capture": {"robot_session": str(self.robot_only)},
            "robot_seg": {"model": str(self.model), "obj_agn_model": str(self.obj_agn_model)},
            "recording": {"poses": config.dry_run.poses},
        }
        self.config = _updated(config, overrides)
        self.say = say

    def run(self) -> dict[str, ObjectResult]:
        self._record_robot_only()
        samples = None
        for path, object_class in ((self.model, False), (self.obj_agn_model, True)):
            if object_class and not self.config.dry_run.obj_agn:
                continue
            if path.is_file():
                self.say(f"reusing the trained network {path} (delete it to train again)")
                continue
            samples = samples or self._samples()
            self._train(samples, path, object_class)
        results = {name: self._object(name) for name in self.config.dry_run.objects}
        self._write_results(results)
        return results

    def _record_robot_only(self) -> None:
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
        record_session(self.config, None, self.robot_only, lambda plan, seconds: None)

    def _samples(self):
        samples, skipped = session_robot_samples(Session(self.robot_only), self.config)
        self.say(f"{len(samples)} views give robot masks ({len(skipped)} skipped)")
        return samples

    def _train(self, samples, path: Path, object_class: bool) -> None:
        config = self.config
        if object_class:
            budget = {"robot_seg": {"training": {"time_budget_s": config.dry_run.obj_agn_time_budget_s}}}
            config = _updated(config, budget)
        name = "object-agnostic baseline" if object_class else "robot network"
        self.say(f"training the {name} ({config.robot_seg.training.time_budget_s:.0f} s budget) into {path}")
        history = train_network(config, samples, path, resume=False, object_class=object_class)
        training_report(history, path.with_suffix(".png"))
        self.say(f"{name}: validation IoU {history.validation_iou[-1][1]:.3f} at step {history.validation_iou[-1][0]}")

    def _object(self, name: str) -> ObjectResult:
        session_dir = self.out / "captures" / name
        resume = (session_dir / "manifest.json").is_file()
        if not resume or not _complete(session_dir):
            self.say(f"{'resuming' if resume else 'capturing'} {name} into {session_dir}")
            Capture(self.config, session_dir, None if resume else name, resume=resume, ask=None).run()
        dataset = self.out / "datasets" / name
        if not (dataset / "annotations.json").is_file():
            summary = export_coco(Session(session_dir), dataset)
            self.say(f"{name}: COCO dataset of {summary.images} images in {dataset}")
        return self._score(session_dir)

    def _score(self, session_dir: Path) -> ObjectResult:
        r = self.config.robot_seg
        robot = RobotSegmenter.load(self.model, r.threads, expect=network_spec(self.config, False))
        obj_agn = None
        if self.config.dry_run.obj_agn:
            obj_agn = RobotSegmenter.load(self.obj_agn_model, r.threads, expect=network_spec(self.config, True))
        spots = load_spots(self.robot_only, self.config)
        return evaluate_capture(self.config, Session(session_dir), Session(self.robot_only), spots, robot, obj_agn)

    def _write_results(self, results: dict[str, ObjectResult]) -> None:
        text = results_markdown(results)
        (self.out / "evaluation.md").write_text(text)
        (self.out / "summary.json").write_text(json.dumps(summary(results), indent=1))
        self.say(text)


def results_markdown(results: dict[str, ObjectResult]) -> str:
    """Per-object mIoU (Table 1 shape) and vanilla vs post-processed averages (Table 3 shape)."""
    post = {name: {m: s.postprocessed for m, s in r.scores.items()} for name, r in results.items()}
    methods = list(next(iter(post.values())))
    vanilla = {m: _mean(r.scores[m].vanilla for r in results.values()) for m in methods}
    processed = {m: _mean(r.scores[m].postprocessed for r in results.values()) for m in methods}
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


def summary(results: dict[str, ObjectResult]) -> dict[str, dict[str, float]]:
    """Each method's average (post-processed) mIoU, precision and recall, by the short keys."""
    methods = list(next(iter(results.values())).scores)
    out = {}
    for method in methods:
        mean = _mean(r.scores[method].postprocessed for r in results.values())
        out[METHOD_KEYS[method]] = {"miou": mean.iou, "precision": mean.precision, "recall": mean.recall}
    return out


def _mean(scores: Iterable[Scores]) -> Scores:
    return mean_scores(list(scores))


def _percent(s: Scores) -> str:
    return f"{100 * s.iou:.1f}/{100 * s.precision:.1f}/{100 * s.recall:.1f}"


def _updated(config: Config, changes: dict) -> Config:
    def merge(base: dict, extra: dict) -> dict:
        return {k: merge(base[k], v) if isinstance(v, dict) else v for k, v in extra.items()} | {
            k: v for k, v in base.items() if k not in extra
        }

    return Config.model_validate(merge(config.model_dump(), changes))


def _plan(session_dir: Path) -> MotionPlan:
    return MotionPlan.load(session_dir / "plan.json")


def _complete(session_dir: Path) -> bool:
    session = Session(session_dir)
    expected = sum(len(p.views) for p in _plan(session_dir).passes)
    return len(capture_poses(session)) == expected and len(segmented_poses(session)) == expected
