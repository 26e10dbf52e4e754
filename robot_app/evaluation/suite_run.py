"""``robot-app evaluate --suite NAME``: the dry run's job in every cell of a scene suite.

Each cell is a cell of its own, as a new installation would be: its own robot-only session, its
own robot network and Obj-Agn trained on it, its own captures, scored against PyBullet's ground
truth (robot_app/evaluation/dry_run.py). Everything of a cell lands in ``OUT/CELL``, so a re-run
reuses what a cell finished and a cell that fails does not cost the others; the suite's report
(robot_app/evaluation/suite_report.py) goes to ``OUT``.
"""

from __future__ import annotations

import time
from pathlib import Path

from robot_app.config import Config, DryRunConfig
from robot_app.evaluation.dry_run import DryRun, Say, results_markdown
from robot_app.evaluation.evaluate import CAPTURE_FAILURES, object_config, result_line
from robot_app.evaluation.suite import Suite, cell_config, selected
from robot_app.evaluation.suite_report import CellResult, SuiteResult
from robot_app.planning.motion_plan import PlanningError
from sim.world import check_object

CELL_FAILURES = (*CAPTURE_FAILURES, PlanningError)  # a cell's camera may leave views unreachable: a finding


class SuiteRun:
    """The cells of ``suite`` (``names`` of them, or all) with ``config`` under each cell's lines."""

    def __init__(self, config: Config, suite: Suite, out: Path, say: Say, names: list[str] | None = None) -> None:
        self.cells = selected(suite, names)
        self.configs = {name: cell_config(config, suite, name) for name in self.cells}  # every cell checked first
        for cell in self.cells.values():
            for name in cell.objects:
                check_object(name)
        self.suite, self.out, self.say = suite, out, say

    def run(self) -> SuiteResult:
        results = {}
        for name, cell in self.cells.items():
            self.say(f"== cell {name} ({cell.split}): {cell.about or 'as configured'}")
            started = time.perf_counter()
            results[name] = self._cell(name)
            results[name].minutes = (time.perf_counter() - started) / 60
        return SuiteResult(self.suite, results)

    def _cell(self, name: str) -> CellResult:
        """The cell's job; a step that fails is reported with the cell, and the suite goes on."""
        cell, config = self.cells[name], self.configs[name]
        steps = DryRun(config, self.say, self._job(name, config))
        result = CellResult(cell)
        try:
            steps.prepare()
        except CELL_FAILURES as exc:
            result.failed["robot-only session and networks"] = f"{type(exc).__name__}: {exc}"
            self.say(f"cell {name}: not evaluated ({exc}); going on with the next cell")
            return result
        for obj in cell.objects:
            try:
                session_dir = steps.capture(obj, object_config(steps.config, steps.config.evaluation, obj))
            except CELL_FAILURES as exc:
                result.failed[obj] = f"{type(exc).__name__}: {exc}"
                self.say(f"cell {name}, {obj}: not evaluated, the capture failed ({exc}); going on")
                continue
            result.objects[obj] = steps.score(session_dir)
            self.say(f"cell {name}, {result_line(result.objects[obj])}")
        if result.objects:
            (steps.out / "evaluation.md").write_text(results_markdown(result.objects))
        return result

    def _job(self, name: str, config: Config) -> DryRunConfig:
        """The evaluation's sizes (views, poses, Obj-Agn) with the cell's objects, into ``OUT/name``."""
        job = config.evaluation
        return DryRunConfig(
            out=str(self.out / name),
            objects=self.cells[name].objects,
            views=job.views,
            poses=job.poses,
            obj_agn=job.obj_agn,
            obj_agn_time_budget_s=job.obj_agn_time_budget_s,
        )
