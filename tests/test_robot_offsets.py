"""A capture's robot a little elsewhere than the robot-only session's: the prior still finds it, and
each view's offset is measured and warned of past its threshold."""

from __future__ import annotations

import logging
import re
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from calibration_free.masks.motion import grown
from calibration_free.masks.reference_change import LIGHT_EXCLUSION
from robot_app.cli import main
from robot_app.config import Config, load_config
from robot_app.planning.robot_model import robot_spec
from robot_app.robot_only.offsets import measure_offsets
from robot_app.robot_only.prior import Reference, RobotPrior, ViewPrior, robot_labels
from robot_app.robot_only.reference_frames import ReferenceFrames
from robot_app.session.atomic import write_json_atomic
from robot_app.session.errors import SessionError
from robot_app.session.masks import JAWS_SUFFIX
from robot_app.session.store import Session
from robot_app.session.writer import SessionWriter
from tests.capture_rig import make_rig
from tests.robot_scene import JOINTS, robot_region, robot_view, textured, write_views
from tests.session_fixtures import write_masks

MOVED = (3, -4)  # px, where the capture's robot stands against the robot-only session's: about 10 mm
HELD = (slice(290, 340), slice(340, 380))  # an object over the lower half of the gripper block


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / (a | b).sum())


def prior(robot_only: Session, reach: float) -> RobotPrior:
    """The prior of the robot-only session's one view, labelled with its true robot."""
    label = robot_region()
    view = ViewPrior((Reference("p0_v0000", label),), label, grown(label, LIGHT_EXCLUSION + reach))
    return RobotPrior({(0, 0): view}, ReferenceFrames(robot_only), 20.0, 4.0, reach)


@pytest.fixture
def moved_robot(tmp_path):
    """The robot-only view and a capture of it with the robot moved and an object held, each in its
    own session's light: the prior's robot mask (the network claiming nothing) and the truth."""
    robot_only = write_views(tmp_path / "robot_only", "robot_only", [([0.0, 0.0, 0.0], robot_view((0, 0), 1, 0.15))])
    frame = robot_view(MOVED, 2, 0.15)
    frame[HELD] = textured(9)[HELD]
    held = np.zeros(frame.shape[:2], bool)
    held[HELD] = True
    pose = robot_only.poses[0]
    nothing = np.zeros_like(held)
    return (
        robot_only,
        lambda reach: prior(robot_only, reach).limit(nothing, pose, frame),
        robot_region(MOVED) & ~held,
        held,
    )


def test_the_prior_finds_a_robot_that_stands_a_few_pixels_elsewhere(moved_robot) -> None:
    """Measured here: IoU 0.99 against the moved robot with the reach, 0.88 compared in place."""
    _, robot_mask, truth, held = moved_robot
    shifted_onto = robot_mask(8.0)
    assert iou(shifted_onto, truth) > 0.97
    assert shifted_onto[held].mean() < 0.02  # the held object is still not robot
    assert iou(robot_mask(0.0), truth) < 0.92


def test_the_offsets_are_measured_per_view_and_warned_of_past_the_threshold(tmp_path, caplog) -> None:
    base = [0.10, 0.5, -0.3]
    label = robot_region()
    image = robot_view((0, 0), 1)
    robot_only = write_views(tmp_path / "robot_only", "robot_only", [(base, image)] * 3)
    stood = [[0.10, 0.5, -0.3], [0.112, 0.508, -0.3], [0.10, 0.5, -0.33], [0.10, 0.5, -0.3]]
    capture = write_views(tmp_path / "capture", "object", [(q, image) for q in stood])
    for view, mask in enumerate([label, robot_region((0, 2)), label]):  # the fourth view not segmented yet
        write_masks(capture, f"p0_v{view:04d}", np.zeros_like(label), mask)
    with caplog.at_level(logging.WARNING, logger="robot_app.robot_only.offsets"):
        offsets = measure_offsets(
            Session(capture.directory), robot_only, dict.fromkeys([(0, 0), (0, 1)], label), Config()
        )
    assert [o.key for o in offsets] == ["p0_v0000", "p0_v0001", "p0_v0002"]
    assert offsets[0].joint_mrad == 0 and offsets[0].axis_mm == 0 and offsets[0].disagreement == 0
    assert offsets[1].joint_mrad == pytest.approx(8.0) and offsets[1].axis_mm == pytest.approx(12.0)
    assert offsets[1].disagreement == pytest.approx(2 * 2 * 320 / label.sum(), rel=0.05)  # 2 px each side, rows 0..320
    assert offsets[2].joint_mrad == pytest.approx(30.0) and [o.exceeded for o in offsets] == [False, False, True]
    assert offsets[2].disagreement is None  # the robot-only session has no label of that view
    (warning,) = caplog.records
    assert "p0_v0002 stands 30.0 mrad (arm)" in warning.getMessage() and "no robot label" in warning.getMessage()


def test_sessions_of_other_joints_are_refused(tmp_path) -> None:
    image = robot_view((0, 0), 1)
    robot_only = write_views(tmp_path / "robot_only", "robot_only", [([0.0, 0.0, 0.0], image)])
    capture = write_views(tmp_path / "capture", "object", [([0.0, 0.0, 0.0], image)])
    capture.manifest["joint_names"] = [*JOINTS[:2], "lbr_joint_3"]
    with pytest.raises(SessionError, match="lbr_joint_3"):
        measure_offsets(capture, robot_only, {}, Config())


def test_the_report_of_a_capture_shows_its_offsets_against_its_robot_only_session(tmp_path, capsys) -> None:
    """A robot-only session recorded in PyBullet and a capture of its own frames, each segmented pose
    with the robot-only label as its robot mask: ``robot-app segment`` (nothing left to segment) writes the
    report, whose page and printed line show the offsets: view 1 of the first pass 30 mrad and 5 mm away
    (past the joint threshold), the others where the robot-only session stood."""
    overrides = [*make_rig(tmp_path), "still_background.refine=false", "metrics.annotated_fraction=1.0"]
    config = load_config(None, overrides)
    robot_only = Session(tmp_path / "robot_only")
    labels = robot_labels(robot_only, config)["open"]
    capture = _capture_of(robot_only, tmp_path / "capture", moved={"p0_v0001": (0.005, 0.03)})
    for pose in capture.poses:
        write_masks(capture, pose.key, np.zeros_like(labels[(0, 0)]), labels[(pose.pass_index, pose.view_index)])
    assert main(["segment", str(capture.directory), *(f"--set={o}" for o in overrides)]) == 0
    printed = capsys.readouterr().out
    line = next(line for line in printed.splitlines() if line.startswith("robot offsets against"))
    assert f"against {robot_only.directory}: arm offset max 30.0 / median 0.0 mrad, axis offset max 5.0" in line
    assert "robot disagreement max 0.0 / median 0.0 %" in line and line.endswith("1 of 6 poses past 20 mrad / 20 mm")
    page = (capture.directory / "report" / "index.html").read_text()
    assert re.search(r'<tr id="p0_v0001">.*<td class="past">30\.00 ⚠</td><td>5\.00</td><td>0\.00</td></tr>', page)
    assert len(re.findall(r"<td>0\.00</td><td>0\.00</td><td>0\.00</td></tr>", page)) == 5


def _capture_of(robot_only: Session, directory: Path, moved: dict[str, tuple[float, float]]) -> Session:
    """A capture session of the robot-only session's pass frames and plan; the poses in ``moved`` with the
    linear axis (m) and the first arm joint (rad) moved by the given amounts at every frame."""
    manifest = {**robot_only.manifest, "kind": "object", "object": "duck", "ground_truth": False}
    directory.mkdir()
    write_json_atomic(directory / "manifest.json", manifest)
    shutil.copy(robot_only.directory / "plan.json", directory / "plan.json")
    names = manifest["joint_names"]
    axis, arm = names.index(robot_spec("lbr4_robotiq").axis_joint), names.index("lbr_joint_1")
    writer = SessionWriter(directory)
    for pose in (p for p in robot_only.poses if not p.key.endswith(JAWS_SUFFIX)):
        axis_move, arm_move = moved.get(pose.key, (0.0, 0.0))
        frames = [replace(f, joints=_moved(f.joints, {axis: axis_move, arm: arm_move})) for f in pose.frames]
        images = {f.role: robot_only.image(pose.key, f.role) for f in pose.frames}
        writer.add(replace(pose, frames=frames), images, None)
    writer.close()
    return Session(directory)


def _moved(joints: list[float], by: dict[int, float]) -> list[float]:
    return [q + by.get(i, 0.0) for i, q in enumerate(joints)]
