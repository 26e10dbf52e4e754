"""Per-pose quality: the consistency with the nearest views, worked by hand, with and without a plan.

A 16x16 object box cut to its left half (8x16) has IoU 1/2 with a whole one once their centroids coincide.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from robot_app.config import load_config
from robot_app.export.pose_quality import measure, worst_first
from robot_app.planning.motion_plan import MotionPlan
from robot_app.planning.planner import Planner
from robot_app.session.errors import SessionError
from robot_app.session.masks import segmented_poses
from robot_app.session.store import Session
from tests.session_fixtures import object_box, robot_box, write_masks, write_session

CUT = 2  # the view whose mask lost its right half


@pytest.fixture(scope="module")
def plan() -> MotionPlan:
    config = load_config(None, ["trajectory.n_points=6", "trajectory.second_pass=false"])
    return Planner(config).plan()


def cut_session(directory: Path, n_poses: int, flagged: tuple[int, ...] = ()) -> Session:
    """``n_poses`` views without labels, the object moving one pixel per view, view ``CUT``'s mask cut in half."""
    session = write_session(directory, n_poses, ground_truth=False)
    for view in range(n_poses):
        mask = object_box(view)
        if view == CUT:
            mask[:, 24 + view + 8 :] = False
        write_masks(session, f"p0_v{view:04d}", mask, robot_box(), flagged=view in flagged)
    return session


def test_without_a_plan_the_nearest_views_are_the_nearest_in_the_trajectory(tmp_path: Path) -> None:
    """Views 0-4, view 3 flagged (never a neighbour, consistent 0): 0 and 1 each see the cut view 2 and a whole
    one (3/4); 2 sees two whole ones, 1 and 4 (by distance 1 and 2: 3 is flagged), 1/2; 4 sees 2 and 1."""
    session = cut_session(tmp_path / "session", 5, flagged=(3,))
    qualities = measure(session, segmented_poses(session), None)
    assert [q.consistency for q in qualities] == [0.75, 0.75, 0.5, 0.0, 0.75]
    assert all(q.truth is None and q.ranked_by == "consistency" for q in qualities)
    assert [q.item.pose.key for q in worst_first(qualities)] == [
        "p0_v0003",
        "p0_v0002",
        "p0_v0000",
        "p0_v0001",
        "p0_v0004",
    ]
    assert list(qualities[0].columns()) == ["consistency %"]


def test_with_a_plan_the_nearest_views_are_the_nearest_tool_axes(tmp_path: Path, plan: MotionPlan) -> None:
    """Six views: the cut one is 1/2 consistent; a view whose two nearest tool axes include the cut one 3/4,
    the others 1."""
    session = cut_session(tmp_path / "session", 6)
    axes = np.array([np.array(v.rotation)[:, 2] for v in plan.passes[0].views])
    similarity = axes @ axes.T - 3 * np.eye(6)
    sees_cut = [CUT in np.argsort(-row)[:2] for row in similarity]
    expected = [0.5 if view == CUT else 0.75 if sees_cut[view] else 1.0 for view in range(6)]
    assert [q.consistency for q in measure(session, segmented_poses(session), plan)] == expected
    by_index = [q.consistency for q in measure(session, segmented_poses(session), None)]
    assert by_index == [0.75, 0.75, 0.5, 0.75, 1.0, 1.0] != expected  # the plan's nearest views are others


def test_ground_truth_ranks_by_iou_and_shows_the_consistency_beside_it(tmp_path: Path) -> None:
    """With labels the IoU ranks; a mask off by 8 px (IoU 1/3) goes before an exact one."""
    session = write_session(tmp_path / "session", 2)
    write_masks(session, "p0_v0000", object_box(0), robot_box())
    write_masks(session, "p0_v0001", object_box(1, shift=8), robot_box())
    ranked = worst_first(measure(session, segmented_poses(session), None))
    assert [q.item.pose.key for q in ranked] == ["p0_v0001", "p0_v0000"]
    assert ranked[0].score == pytest.approx(1 / 3) and ranked[0].ranked_by == "IoU"
    assert list(ranked[0].columns()) == ["IoU %", "precision %", "recall %", "consistency %"]


def test_poses_that_are_not_views_of_the_plan_are_named(tmp_path: Path, plan: MotionPlan) -> None:
    session = cut_session(tmp_path / "session", 8)
    with pytest.raises(SessionError, match=r"poses \['p0_v0006', 'p0_v0007'\]: not views of the plan"):
        measure(session, segmented_poses(session), plan)
