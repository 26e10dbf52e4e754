"""What an operator looks at after a capture: every pose worst first, a contact sheet, per-pose quality, metrics.

Written under ``out``::

    index.html          every segmented pose, worst first, in one scrollable table: its tile (the frame
                        with the object mask outlined green and the robot mask red, over a light tint),
                        key, pass, view and figures (robot_app/export/report_page.py), with the
                        robot's offsets from the robot-only session (robot_app/export/robot_offsets.py)
                        where measured, under a legend
    thumbs/<key>.jpg    the tiles, ``TILE_WIDTH`` wide
    contact_sheet.png   at a glance: the ``SHEET_WORST`` worst poses, then ``SHEET_TILES`` - ``SHEET_WORST``
                        spread over the rest of the trajectory (every pose, worst first, when that is all),
                        tiles as on the page with key and score, under a legend
    quality.png         each pose's score over the trajectory and, with a plan, on the view sphere
    coverage.png        the plan's tool axes on the view sphere and its TCP positions (with a plan)
    metrics.json        with ground truth: IoU, precision, recall of each annotated pose and their mean
    metrics.md          the same as a Markdown table
    runs.md             per run of the capture (a stop and a resume make two): how it ended, the
                        camera's delivered rate and the FRI link's statistics (``session_runs``)

A pose's score (robot_app/export/pose_quality.py) is its IoU against ground truth where the session
has it (every pose of a simulated one), else the consistency of its object mask with those of the
nearest views (shown beside the IoU too). The annotated poses of the metrics are
``metrics.annotated_poses`` over the segmented capture poses in trajectory order (the paper's 15 %),
so a partly segmented session is scored on the poses it has. Scores follow
``calibration_free.evaluation.metrics`` (a flagged pose has an empty object mask and is scored as such).
"""

from __future__ import annotations

import shutil
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
from pydantic import ValidationError

from calibration_free.evaluation.metrics import Scores, annotated_poses, mean_scores
from calibration_free.evaluation.tables import markdown_table
from calibration_free.robot_net.synthesis import OBJECT, ROBOT
from robot_app.config import Config, TrajectoryConfig
from robot_app.export.contact_sheet import COLOURS, write_sheet
from robot_app.export.pose_quality import NEIGHBOURS, PoseQuality, measure, worst_first
from robot_app.export.pose_tile import caption, pose_tile
from robot_app.export.quality_plot import plot_quality
from robot_app.export.report_page import PageRow, write_page
from robot_app.export.robot_offsets import offset_columns, offset_notes, past_columns
from robot_app.planning.motion_plan import MotionPlan
from robot_app.planning.plan_plot import plot_plan
from robot_app.planning.planner import views_from_config
from robot_app.robot_only.offsets import RobotOffsets
from robot_app.session.atomic import write_json_atomic
from robot_app.session.errors import SessionError
from robot_app.session.masks import segmented_poses
from robot_app.session.runs import RunRecord, describe, read_runs
from robot_app.session.store import Session

SHEET_TILES = 16
SHEET_WORST = 8
SHEET_COLUMNS = 4
THUMBS = "thumbs"
JPEG_QUALITY = 85


class ReportError(SessionError):
    """A session a report cannot be made of; says which session and why."""


@dataclass(frozen=True)
class ReportSummary:
    """What the capture command prints after a session: the files to open, which poses they show, the scores."""

    files: list[Path]  # everything written but the thumbnails, in the order of the module doc
    ranked: list[PoseQuality]  # every segmented pose, worst first: the page's rows
    sheet_keys: list[str]  # the poses on the contact sheet, in its order
    annotated_keys: list[str]  # the poses scored in the metrics (empty without ground truth)
    mean: Scores | None  # mean over the annotated poses; None without ground truth


def write_report(
    session: Session,
    plan: MotionPlan | None,
    out: Path,
    annotated_fraction: float,
    offsets: RobotOffsets | None = None,
) -> ReportSummary:
    """Write the report files of ``session`` into ``out`` (replacing an earlier report); no plan, no coverage
    plot. ``offsets`` (robot_app/robot_only/offsets.py): the robot's per pose, as columns beside each
    pose's figures, or why they are missing, in the legend."""
    segmented = segmented_poses(session)
    if not segmented:
        raise ReportError(f"{session.directory}: no segmented poses to report on; run the segmentation first")
    qualities = measure(session, segmented, plan)
    ranked = worst_first(qualities)
    out.mkdir(parents=True, exist_ok=True)
    files = [_page(session, ranked, offsets, plan is not None, out)]
    shown = _sheet_poses(ranked, qualities)
    files.append(_contact_sheet(session, shown, len(shown) == len(ranked), out / "contact_sheet.png"))
    plot_quality(qualities, plan, out / "quality.png")
    files.append(out / "quality.png")
    if plan is not None:
        files.append(_coverage(session, plan, out / "coverage.png"))
    annotated, mean = [], None
    if session.has_labels():
        annotated = [qualities[i] for i in annotated_poses(len(qualities), annotated_fraction)]
        scores = {q.item.pose.key: q.truth for q in annotated}
        mean = mean_scores(scores.values())
        files += _write_metrics(scores, mean, annotated_fraction, out)
    if runs := read_runs(session.directory):
        files.append(_write_runs(runs, out / "runs.md"))
    keys = [q.item.pose.key for q in shown]
    return ReportSummary(files, ranked, keys, [q.item.pose.key for q in annotated], mean)


def _page(session: Session, ranked: list[PoseQuality], offsets: RobotOffsets | None, coverage: bool, out: Path) -> Path:
    """The page of every pose, worst first, its figures beside it."""
    by_key = {o.key: o for o in offsets.poses} if offsets is not None else {}
    rows = []
    for q, thumbnail in zip(ranked, _thumbnails(session, ranked, out), strict=True):
        pose, offset = q.item.pose, by_key.get(q.item.pose.key)
        columns = q.columns() | (offset_columns(offset) if offset is not None else {})
        past = past_columns(offset) if offset is not None else frozenset()
        rows.append(PageRow(pose.key, thumbnail, pose.pass_index, pose.view_index, q.item.flagged, columns, past))
    figures = ["quality.png", "coverage.png"] if coverage else ["quality.png"]
    notes = _notes(ranked) + (offset_notes(offsets) if offsets is not None else [])
    write_page(out / "index.html", _title(session), notes, figures, rows)
    return out / "index.html"


def _thumbnails(session: Session, ranked: list[PoseQuality], out: Path) -> list[str]:
    """Each pose's tile as a JPEG under ``thumbs/`` (an earlier report's removed), on threads as in
    ``pose_quality.measure``; the paths relative to ``out``."""
    shutil.rmtree(out / THUMBS, ignore_errors=True)
    (out / THUMBS).mkdir()
    paths = [f"{THUMBS}/{q.item.pose.key}.jpg" for q in ranked]
    with ThreadPoolExecutor(thread_name_prefix="report") as pool:
        list(pool.map(lambda q, path: _thumbnail(session, q, out / path), ranked, paths))
    return paths


def _thumbnail(session: Session, q: PoseQuality, path: Path) -> None:
    tile = cv2.cvtColor(pose_tile(session, q.item), cv2.COLOR_RGB2BGR)
    if not cv2.imwrite(str(path), tile, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY]):
        raise OSError(f"could not write {path}")


def _title(session: Session) -> str:
    name = session.manifest.get("object")
    return f"Session {session.directory.name}" + (f": {name}" if name else "")


def _notes(ranked: list[PoseQuality]) -> list[str]:
    """What the page's figures mean, and their means over every pose."""
    flagged = sum(q.item.flagged for q in ranked)
    mean = 100 * sum(q.score for q in ranked) / len(ranked)
    by = ranked[0].ranked_by
    notes = [f"{len(ranked)} segmented poses ({flagged} flagged), worst first by {by}; mean {by} {mean:.1f} %"]
    if by == "IoU":
        notes.append("IoU, precision, recall: the object mask against the simulator's labels of the frame")
    notes.append(
        f"consistency: mean IoU of the object mask with those of the {NEIGHBOURS} nearest views of its pass, "
        "centroids aligned; a mask that bled into the background or lost a part matches none of them"
    )
    return notes


def _sheet_poses(ranked: list[PoseQuality], qualities: list[PoseQuality]) -> list[PoseQuality]:
    """Every pose worst first when they fit; else the worst, then the rest evenly spread over the trajectory."""
    if len(ranked) <= SHEET_TILES:
        return ranked
    worst = ranked[:SHEET_WORST]
    keys = {q.item.pose.key for q in worst}
    rest = [q for q in qualities if q.item.pose.key not in keys]
    picks = np.linspace(0, len(rest) - 1, SHEET_TILES - SHEET_WORST).round().astype(int)
    return worst + [rest[i] for i in picks]


def _contact_sheet(session: Session, shown: list[PoseQuality], every: bool, path: Path) -> Path:
    rows = SHEET_WORST // SHEET_COLUMNS
    order = (
        "every pose, worst first"
        if every
        else f"rows 1-{rows}: the {SHEET_WORST} worst; then spread over the trajectory"
    )
    entries = [
        (COLOURS[OBJECT], "object mask"),
        (COLOURS[ROBOT], "robot mask"),
        (None, f"score: {shown[0].ranked_by} %; {order}; every pose worst first: index.html"),
    ]
    write_sheet([caption(pose_tile(session, q.item), _tile_text(q)) for q in shown], SHEET_COLUMNS, path, entries)
    return path


def _tile_text(q: PoseQuality) -> str:
    flag = " flagged" if q.item.flagged else ""
    return f"{q.item.pose.key} {q.ranked_by} {100 * q.score:.0f}%{flag}"


def _coverage(session: Session, plan: MotionPlan, path: Path) -> Path:
    """The plan drawn over the view trajectory of the configuration the session was recorded with (its
    trajectory alone: a session recorded under settings that have since changed still gets its report)."""
    manifest = session.directory / "manifest.json"
    try:
        config = Config(trajectory=TrajectoryConfig.model_validate(session.manifest["config"]["trajectory"]))
    except (KeyError, TypeError, ValidationError) as exc:
        raise ReportError(f"{manifest}: no valid recorded configuration to draw the coverage from ({exc})") from None
    plot_plan(plan, views_from_config(config), np.array(config.trajectory.camera_direction), path)
    return path


def _write_metrics(scores: dict[str, Scores], mean: Scores, fraction: float, out: Path) -> list[Path]:
    json_path, md_path = out / "metrics.json", out / "metrics.md"
    data = {
        "annotated_fraction": fraction,
        "poses": [{"key": key, **asdict(s)} for key, s in scores.items()],
        "mean": asdict(mean),
    }
    write_json_atomic(json_path, data)
    rows = [[key, *_percent(s)] for key, s in scores.items()]
    rows.append([f"**mean of {len(scores)}**", *_percent(mean)])
    md_path.write_text(markdown_table(["Pose", "IoU %", "Precision %", "Recall %"], rows))
    return [json_path, md_path]


def _write_runs(runs: list[RunRecord], path: Path) -> Path:
    sections = []
    for number, run in enumerate(runs, 1):
        ended = f"stopped: {run.stopped}" if run.stopped else "ran to its end"
        lines = [f"## Run {number}: {run.started} to {run.ended}, backend {run.backend}", "", f"- {ended}"]
        lines += [f"- {line}" for line in describe(run)]
        sections.append("\n".join(lines))
    path.write_text("# Runs of this session\n\n" + "\n\n".join(sections) + "\n")
    return path


def _percent(scores: Scores) -> list[str]:
    return [f"{100 * v:.2f}" for v in (scores.iou, scores.precision, scores.recall)]
