"""The session report: the page of every pose worst first, the outlines and legends, the figures, and
metrics checked against a hand computation."""

from __future__ import annotations

import json
import re
from pathlib import Path

import cv2
import numpy as np
import pytest

from calibration_free.evaluation.metrics import Scores
from calibration_free.robot_net.synthesis import OBJECT, ROBOT
from robot_app.config import Config, load_config
from robot_app.export.contact_sheet import COLOURS, LEGEND_LINE, TILE_WIDTH
from robot_app.export.pose_tile import pose_tile
from robot_app.export.report import ReportError, write_report
from robot_app.export.robot_offsets import offset_summary
from robot_app.planning.motion_plan import MotionPlan
from robot_app.planning.planner import Planner
from robot_app.robot_only.offsets import PoseOffset, RobotOffsets, session_offsets
from robot_app.session.atomic import write_json_atomic
from robot_app.session.masks import segmented_poses
from robot_app.session.store import Session
from tests.session_fixtures import HEIGHT, WIDTH, object_box, robot_box, write_masks, write_session

TILE_HEIGHT = HEIGHT * TILE_WIDTH // WIDTH  # 276: the sheet scales each frame to the tile width
LEGEND_HEIGHT = 3 * LEGEND_LINE + 8  # object, robot, what the scores are


@pytest.fixture(scope="module")
def planned() -> tuple[Config, MotionPlan]:
    config = load_config(None, ["trajectory.n_points=6", "trajectory.second_pass=false"])
    return config, Planner(config).plan()


def page_keys(out: Path) -> list[str]:
    """The poses of the page's table, in its order."""
    return re.findall(r'<tr id="([^"]+)">', (out / "index.html").read_text())


def image_shape(path: Path) -> tuple[int, ...]:
    image = cv2.imread(str(path))
    assert image is not None, f"{path} is not an image"
    return image.shape


def test_report_with_plan_and_ground_truth(tmp_path: Path, planned: tuple[Config, MotionPlan]) -> None:
    """Exact mask: IoU 1; mask shifted by half its width: 8x16 of 16x16 hit, IoU 1/3; flagged: all 0."""
    config, plan = planned
    session = write_session(tmp_path / "session", 3, config=config)
    write_masks(session, "p0_v0000", object_box(0), robot_box())
    write_masks(session, "p0_v0001", object_box(1, shift=8), robot_box())
    write_masks(session, "p0_v0002", object_box(2), robot_box(), flagged=True)  # scored as empty all the same
    out = tmp_path / "report"
    summary = write_report(session, plan, out, annotated_fraction=1.0)
    names = ["index.html", "contact_sheet.png", "quality.png", "coverage.png", "metrics.json", "metrics.md"]
    assert summary.files == [out / name for name in names]
    assert image_shape(out / "contact_sheet.png") == (LEGEND_HEIGHT + TILE_HEIGHT, 4 * TILE_WIDTH, 3)
    assert len(image_shape(out / "coverage.png")) == len(image_shape(out / "quality.png")) == 3
    assert summary.sheet_keys == page_keys(out) == ["p0_v0002", "p0_v0001", "p0_v0000"]  # worst first
    assert summary.annotated_keys == ["p0_v0000", "p0_v0001", "p0_v0002"]
    assert summary.mean == Scores(iou=pytest.approx(4 / 9), precision=pytest.approx(0.5), recall=pytest.approx(0.5))
    metrics = json.loads((out / "metrics.json").read_text())
    assert [(p["key"], p["iou"], p["precision"], p["recall"]) for p in metrics["poses"]] == [
        ("p0_v0000", 1.0, 1.0, 1.0),
        ("p0_v0001", pytest.approx(1 / 3), 0.5, 0.5),
        ("p0_v0002", 0.0, 0.0, 0.0),
    ]
    assert metrics["mean"]["iou"] == pytest.approx(4 / 9) and metrics["annotated_fraction"] == 1.0
    table = (out / "metrics.md").read_text().splitlines()
    assert table[0] == "| Pose | IoU % | Precision % | Recall % |"
    assert table[3] == "| p0_v0001 | 33.33 | 50.00 | 50.00 |" and table[-1].startswith("| **mean of 3** | 44.44 |")


def test_sheet_shows_the_worst_then_the_rest_spread_and_the_page_every_pose(tmp_path: Path) -> None:
    """40 poses, every other one segmented, three of the 20 off by 12, 8, 4 px (IoU 1/7, 1/3, 3/5): the page
    has all 20 worst first; the sheet the 8 worst, then 8 of the other 12 spread; 15 % annotated is 3 of 20."""
    session = write_session(tmp_path / "session", 40)
    shifts = {4: 12, 10: 8, 16: 4}
    for view in range(0, 40, 2):
        write_masks(session, f"p0_v{view:04d}", object_box(view, shift=shifts.get(view, 0)), robot_box())
    summary = write_report(session, None, tmp_path / "report", annotated_fraction=0.15)
    wrong = ["p0_v0004", "p0_v0010", "p0_v0016"]
    right = [f"p0_v{view:04d}" for view in range(0, 40, 2) if view not in shifts]
    assert page_keys(tmp_path / "report") == [q.item.pose.key for q in summary.ranked] == wrong + right
    assert [q.score for q in summary.ranked[:3]] == [pytest.approx(1 / 7), pytest.approx(1 / 3), 0.6]
    assert summary.sheet_keys[:8] == wrong + right[:5]
    rest = [f"p0_v{view:04d}" for view in (14, 20, 22, 26, 28, 32, 34, 38)]  # 0, 2, 3, 5, 6, 8, 9, 11 of 12
    assert summary.sheet_keys[8:] == rest
    assert summary.annotated_keys == ["p0_v0006", "p0_v0020", "p0_v0032"]  # segmented poses 3, 10, 16
    assert summary.mean == Scores(1.0, 1.0, 1.0)
    sheet = (LEGEND_HEIGHT + 4 * TILE_HEIGHT, 4 * TILE_WIDTH)
    assert image_shape(tmp_path / "report" / "contact_sheet.png")[:2] == sheet
    assert len(list((tmp_path / "report" / "thumbs").glob("*.jpg"))) == 20


def test_without_ground_truth_or_plan_the_consistency_ranks(tmp_path: Path) -> None:
    """No labels: the page ranks by the consistency with the nearest views (here by trajectory index): the
    flagged pose (0) first, then the mask cut in half (1/2 against both neighbours), then the two whole
    ones (3/4: one whole neighbour, the cut one); no metrics, no coverage."""
    session = write_session(tmp_path / "session", 4, ground_truth=False)
    cut = object_box(2)
    cut[:, 34:] = False
    for view, mask in enumerate([object_box(0), object_box(1), cut, object_box(3)]):
        write_masks(session, f"p0_v{view:04d}", mask, robot_box(), flagged=view == 3)
    out = tmp_path / "report"
    summary = write_report(session, None, out, annotated_fraction=0.15)
    assert summary.mean is None and summary.annotated_keys == []
    assert summary.files == [out / "index.html", out / "contact_sheet.png", out / "quality.png"]
    assert sorted(p.name for p in out.iterdir()) == ["contact_sheet.png", "index.html", "quality.png", "thumbs"]
    assert page_keys(out) == summary.sheet_keys == ["p0_v0003", "p0_v0002", "p0_v0000", "p0_v0001"]
    assert [q.consistency for q in summary.ranked] == [0.0, 0.5, 0.75, 0.75]
    page = (out / "index.html").read_text()
    assert "<th>consistency %</th>" in page and "IoU %" not in page
    assert '<td style="background: hsl(60, 70%, 80%)">50.00</td>' in page  # the ranking column, shaded


def test_outlines_are_drawn_in_the_mask_colours_and_the_legends_name_them(tmp_path: Path) -> None:
    """On the tile, the sheet (lossless) and the page's thumbnail (JPEG, near): the edges of the object box
    (scaled: rows 46-137, columns 138-229) are object green, of the robot box (rows 173-275, columns
    0-114) robot red; inside them only a light tint; the sheet's and the page's legends show both colours."""
    session = write_session(tmp_path / "session", 1)
    write_masks(session, "p0_v0000", object_box(0), robot_box())
    out = tmp_path / "report"
    write_report(session, None, out, annotated_fraction=0.15)
    tile = pose_tile(session, segmented_poses(session)[0])
    sheet = cv2.cvtColor(cv2.imread(str(out / "contact_sheet.png")), cv2.COLOR_BGR2RGB)
    thumbnail = cv2.cvtColor(cv2.imread(str(out / "thumbs" / "p0_v0000.jpg")), cv2.COLOR_BGR2RGB)
    edges = {OBJECT: [(46, 184), (137, 184), (90, 138), (90, 229)], ROBOT: [(173, 57), (220, 114)]}
    for value, where in edges.items():
        for row, column in where:
            assert tuple(tile[row, column]) == COLOURS[value]
            assert tuple(sheet[LEGEND_HEIGHT + row, column]) == COLOURS[value]
            assert np.abs(thumbnail[row, column].astype(int) - COLOURS[value]).max() < 60
    assert tuple(tile[90, 184]) not in COLOURS.values() and tuple(tile[230, 57]) not in COLOURS.values()
    strokes = [tuple(sheet[LEGEND_LINE * row - 6, 24]) for row in (1, 2)]
    assert strokes == [COLOURS[OBJECT], COLOURS[ROBOT]] and tuple(sheet[4, 4]) == (255, 255, 255)
    page = (out / "index.html").read_text()
    assert "<h2>Legend</h2>" in page
    assert 'border-color: rgb(40, 220, 60)"></span> object mask' in page
    assert 'border-color: rgb(230, 40, 40)"></span> robot mask' in page


def test_the_robot_offsets_show_per_pose_and_past_the_thresholds_are_marked(tmp_path: Path) -> None:
    """Three columns per pose that has offsets (blank where it has none), each value past its threshold
    marked, and the session's line in the legend: max / median of 4, 25, 2 mrad, 1.5, 3, 21 mm, 2, 10 %."""
    session = write_session(tmp_path / "session", 4)
    for view in range(4):
        write_masks(session, f"p0_v{view:04d}", object_box(view), robot_box())
    measured = [
        PoseOffset("p0_v0000", 4.0, 1.5, 0.02, False, False),
        PoseOffset("p0_v0001", 25.0, 3.0, 0.1, True, False),
        PoseOffset("p0_v0002", 2.0, 21.0, None, False, True),  # a view without a robot label
    ]
    out = tmp_path / "report"
    write_report(session, None, out, 0.15, RobotOffsets(tmp_path / "robot_only", measured, 0.02, 0.02))
    page = (out / "index.html").read_text()
    assert "<th>arm offset mrad</th><th>axis offset mm</th><th>robot disagreement %</th>" in page
    assert re.search(r'<tr id="p0_v0000">.*<td>4\.00</td><td>1\.50</td><td>2\.00</td></tr>', page)
    assert re.search(r'<tr id="p0_v0001">.*<td class="past">25\.00 ⚠</td><td>3\.00</td><td>10\.00</td></tr>', page)
    assert re.search(r'<tr id="p0_v0002">.*<td>2\.00</td><td class="past">21\.00 ⚠</td><td></td></tr>', page)
    assert re.search(r'<tr id="p0_v0003">.*<td></td><td></td><td></td></tr>', page)
    line = (
        f"robot offsets against {tmp_path / 'robot_only'}: arm offset max 25.0 / median 4.0 mrad, axis offset "
        "max 21.0 / median 3.0 mm, robot disagreement max 10.0 / median 6.0 %; 2 of 3 poses past 20 mrad / 20 mm"
    )
    assert f"<li>{line}</li>" in page and "warn_joint_offset (20 mrad)" in page


def test_without_its_robot_only_session_the_report_says_so(tmp_path: Path) -> None:
    session = write_session(tmp_path / "session", 1)
    write_masks(session, "p0_v0000", object_box(0), robot_box())
    offsets = session_offsets(session, tmp_path / "copied_elsewhere", Config())
    write_report(session, None, tmp_path / "report", 0.15, offsets)
    line = (
        f"robot offsets not measured: the robot-only session {tmp_path / 'copied_elsewhere'} "
        "(capture.robot_session) is missing"
    )
    assert offset_summary(offsets) == line and f"<li>{line}</li>" in (tmp_path / "report" / "index.html").read_text()
    assert "offset mrad" not in (tmp_path / "report" / "index.html").read_text()


def test_a_session_without_masks_is_refused(tmp_path: Path) -> None:
    session = write_session(tmp_path / "session", 2)
    with pytest.raises(ReportError, match=r"session: no segmented poses to report on"):
        write_report(session, None, tmp_path / "report", annotated_fraction=0.15)


def test_an_invalid_recorded_configuration_is_named(tmp_path: Path, planned: tuple[Config, MotionPlan]) -> None:
    session = write_session(tmp_path / "session", 1)
    write_masks(session, "p0_v0000", object_box(0), robot_box())
    session.manifest["config"] = {"trajectory": {"n_points": 0}}
    write_json_atomic(session.directory / "manifest.json", session.manifest)
    with pytest.raises(ReportError, match=r"manifest.json: no valid recorded configuration"):
        write_report(Session(session.directory), planned[1], tmp_path / "report", annotated_fraction=0.15)
