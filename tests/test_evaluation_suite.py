"""Scene suites: the shipped suite is valid in every cell, a bad suite is refused by name, and
``robot-app evaluate --suite`` runs each cell's own job, reports per cell and per split, and goes on
past a cell that fails."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from robot_app.config import load_config
from robot_app.evaluation.suite import SuiteError, cell_config, load_suite, selected
from sim.world import check_object
from tests.toy_job import ROOT, run


def test_the_shipped_suite_has_both_parts_and_every_cell_is_a_valid_configuration() -> None:
    suite = load_suite("cells")
    config = load_config(ROOT / "config.yaml")
    assert {cell.split for cell in suite.cells.values()} == {"tune", "test"}
    assert len(suite.cells) >= 6
    tuned = {name for cell in suite.cells.values() if cell.split == "tune" for name in cell.objects}
    for name, cell in suite.cells.items():
        assert cell_config(config, suite, name) != config, name  # each cell differs from the default
        for obj in cell.objects:
            check_object(obj)
        if cell.split == "test":
            assert not tuned & set(cell.objects), name  # test objects are never tuned on


def write(path: Path, suite: dict) -> str:
    path.write_text(yaml.safe_dump(suite))
    return str(path)


def test_a_wrong_key_an_unknown_cell_or_suite_and_a_missing_split_are_refused_by_name(tmp_path) -> None:
    config = load_config()
    bad = {"cells": {"dim": {"split": "test", "objects": ["mug"], "set": ["sim.sensor.nosie=3"]}}}
    suite = load_suite(write(tmp_path / "bad.yaml", bad))
    with pytest.raises(SuiteError, match=r"cell dim: .*'sim\.sensor\.nosie'"):
        cell_config(config, suite, "dim")
    with pytest.raises(SuiteError, match=r"no cell bright in the suite \(cells: dim\)"):
        selected(suite, ["bright"])
    with pytest.raises(SuiteError, match=r"suite 'nowhere': neither a shipped suite \(cells"):
        load_suite("nowhere")
    with pytest.raises(SuiteError, match=r"cells\.dim\.split: Field required"):
        load_suite(write(tmp_path / "no_split.yaml", {"cells": {"dim": {"objects": ["mug"]}}}))


def test_a_suite_runs_each_cell_reports_per_split_and_goes_on_past_a_cell_that_fails(tmp_path) -> None:
    """A cell whose views are all out of reach fails with the planner's refusal; the other is
    evaluated, and a re-run reuses it."""
    suite = {
        "about": "two toy cells",
        "set": ["evaluation.obj_agn=false"],
        "cells": {
            "noisy": {"split": "test", "objects": ["mug"], "about": "noisier", "set": ["sim.sensor.noise=5.0"]},
            "beyond": {"split": "tune", "objects": ["duck"], "set": ["trajectory.ellipse.center=[1.6, 0.0, 0.4]"]},
        },
    }
    path, out = write(tmp_path / "toy.yaml", suite), tmp_path / "suite"
    first = run("evaluate", "--suite", path, "--out", str(out))
    assert first.returncode == 1, first.stderr[-3000:]
    assert "error: not evaluated: beyond (robot-only session and networks)" in first.stderr
    report = (out / "suite.md").read_text()
    assert "| noisy | test | mug |" in report and "| **test part** | test | 1 captures |" in report
    assert "FAIL: Ours >= 85 overall" in report or "PASS: Ours >= 85 overall" in report
    assert "- beyond, robot-only session and networks: PlanningError: fewer than two views" in report
    figures = json.loads((out / "suite.json").read_text())
    noisy = figures["cells"]["noisy"]["figures"]
    assert {"Ours", "Ours-BG", "Oracle", "CD_RGB", "robot IoU"} <= set(noisy) and 0 <= noisy["robot IoU"] <= 1
    assert (out / "noisy" / "captures" / "mug" / "manifest.json").is_file()
    again = run("evaluate", "--suite", path, "--out", str(out), "--cells", "noisy")
    assert again.returncode == 0, again.stderr[-3000:]
    assert "reusing the trained network" in again.stdout and "capturing mug" not in again.stdout
    assert json.loads((out / "suite.json").read_text())["cells"]["noisy"]["figures"] == noisy
