"""``robot-app evaluate`` and ``robot-app dry-run`` (make demo) from nothing at toy sizes
(tests/toy_job.py): every step runs and the report is complete: recording, the four trainings,
captures, scoring, the report files, and a second run reuses everything it finds instead of
redoing it.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pybullet_data

from robot_app.evaluation.scoring import METHOD_KEYS
from robot_app.session.masks import capture_poses, refined_keys
from robot_app.session.store import Session
from tests.toy_job import run


def evaluate(out: Path) -> subprocess.CompletedProcess:
    return run("evaluate", "--out", str(out))


def test_evaluate_writes_every_table_and_reuses_its_steps(tmp_path) -> None:
    out = tmp_path / "evaluation"
    first = evaluate(out)
    assert first.returncode == 0, first.stderr[-3000:]
    for name in ("evaluation.md", "table1.csv", "table2.csv", "table3.csv", "per_object.png", "qualitative.png"):
        assert (out / name).is_file(), name
    assert f"robot-app evaluate --out {out}" in (out / "evaluation.md").read_text()  # the command that made it
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == set(METHOD_KEYS.values())
    for model in ("robot_seg.pt", "obj_agn.pt", "robot_seg_no_gripper_weight.pt", "robot_seg_no_occluder.pt"):
        assert (out / model).is_file(), model
    assert (out / "datasets" / "mug" / "annotations.json").is_file()
    second = evaluate(out)
    assert second.returncode == 0, second.stderr[-3000:]
    assert second.stdout.count("reusing the trained network") == 4
    assert "capturing mug" not in second.stdout
    assert json.loads((out / "summary.json").read_text()) == summary  # the same captures, scored again


def test_a_dry_run_captures_scores_exports_and_refines_next_time_a_capture_it_finds_unrefined(tmp_path) -> None:
    """A capture left by a run without the refinement is refined by the next run, and its dataset
    exported again with the refined masks (a stale export would keep the flow's)."""
    out = tmp_path / "dry_run"
    mug = Path(pybullet_data.getDataPath()) / "objects" / "mug.urdf"  # by path: its folders are named after the file
    first = run("dry-run", then=(f"dry_run.out={out}", f"dry_run.objects=[{mug}]", "still_background.refine=false"))
    assert first.returncode == 0, first.stderr[-3000:]
    assert set(json.loads((out / "summary.json").read_text())) == set(METHOD_KEYS.values())
    assert f"| {mug} |" in (out / "evaluation.md").read_text()  # the object as it was given
    assert (out / "datasets" / "mug" / "annotations.json").is_file()
    capture = Session(out / "captures" / "mug")
    assert not refined_keys(capture)
    second = run("dry-run", then=(f"dry_run.out={out}", f"dry_run.objects=[{mug}]"))
    assert second.returncode == 0, second.stderr[-3000:]
    assert f"resuming {mug}" in second.stdout and "capturing" not in second.stdout
    assert refined_keys(capture) == {p.key for p in capture_poses(capture)}
    assert "COCO dataset of" in second.stdout
    for pose in capture_poses(capture):
        exported = cv2.imread(str(out / "datasets" / "mug" / "masks" / f"{pose.key}_object.png"), cv2.IMREAD_GRAYSCALE)
        refined = cv2.imread(str(capture.pose_dir(pose.key) / "object_mask.png"), cv2.IMREAD_GRAYSCALE)
        assert np.array_equal(exported, refined), pose.key
