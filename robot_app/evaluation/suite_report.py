"""The scene suite's report: per cell and per split (tune, test), ours against its oracle and the
best baseline, and the robot mask's IoU.

Written into the suite's output folder: ``suite.md`` (the tables, the test part against the
targets below, what failed) and ``suite.json`` (the same figures). A split's figure is the mean
over its (cell, object) pairs, so every capture counts once; a cell's is the mean over its objects.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from calibration_free.evaluation.metrics import mean_scores
from robot_app.evaluation.scoring import ObjectResult
from robot_app.evaluation.suite import Cell, Split, Suite

OURS = ("Ours", "Ours-BG", "Ours-Flow")
COLUMNS = (*OURS, "Oracle", "Oracle-BG")
BASELINES = ("CD_RGB", "CD_OF", "Obj-Agn")
ORACLE_OF = {"Ours": "Oracle", "Ours-BG": "Oracle-BG"}
# What the test part must reach (mIoU %, IoU): the method is meant to hold in a cell nobody tuned for.
TARGET_OURS, TARGET_OURS_CELL, TARGET_OURS_BG = 85.0, 75.0, 90.0
TARGET_ABOVE_BASELINE, TARGET_BELOW_ORACLE, TARGET_ROBOT_IOU = 10.0, 5.0, 0.90


@dataclass
class CellResult:
    cell: Cell
    objects: dict[str, ObjectResult] = field(default_factory=dict)  # scored objects, by name
    failed: dict[str, str] = field(default_factory=dict)  # step or object -> the error
    minutes: float = 0.0  # wall time of the cell in this run (reused steps take none)


@dataclass
class SuiteResult:
    suite: Suite
    cells: dict[str, CellResult]

    def part(self, split: Split) -> list[ObjectResult]:
        return [r for c in self.cells.values() if c.cell.split == split for r in c.objects.values()]


def figures(results: list[ObjectResult]) -> dict[str, float]:
    """mIoU % of each method that every one of ``results`` has, and the robot mask's IoU (0..1)."""
    present = [m for m in (*COLUMNS, *BASELINES) if all(m in r.scores for r in results)]
    out = {m: 100 * mean_scores(r.scores[m].postprocessed for r in results).iou for m in present}
    robot = [r.robot_mask.iou for r in results if r.robot_mask is not None]
    if robot:
        out["robot IoU"] = sum(robot) / len(robot)
    return out


def best_baseline(f: dict[str, float]) -> tuple[str, float] | None:
    """The baseline that scored highest in ``f`` (from ``figures``), and its mIoU."""
    scored = [m for m in BASELINES if m in f]
    return max(((m, f[m]) for m in scored), key=lambda item: item[1]) if scored else None


def write_suite_report(result: SuiteResult, out: Path, command: str = "") -> str:
    """``suite.md`` and ``suite.json`` into ``out``; returns the Markdown."""
    out.mkdir(parents=True, exist_ok=True)
    rows = {name: figures(list(c.objects.values())) for name, c in result.cells.items() if c.objects}
    parts = {split: figures(result.part(split)) for split in ("tune", "test") if result.part(split)}
    markdown = _markdown(result, rows, parts, command)
    (out / "suite.md").write_text(markdown)
    cells = {
        name: {"split": c.cell.split, "figures": rows.get(name, {}), "failed": c.failed, "minutes": c.minutes}
        for name, c in result.cells.items()
    }
    (out / "suite.json").write_text(json.dumps({"cells": cells, "parts": parts}, indent=1))
    return markdown


def target_lines(result: SuiteResult, rows: dict[str, dict[str, float]]) -> list[str]:
    """The test part against the targets, one ``PASS``/``FAIL`` line each."""
    test = figures(result.part("test"))
    cells = {n: rows[n] for n, c in result.cells.items() if c.cell.split == "test" and n in rows}
    checks = [
        (f"Ours >= {TARGET_OURS:.0f} overall", test["Ours"] >= TARGET_OURS, f"{test['Ours']:.1f}"),
        (f"Ours-BG >= {TARGET_OURS_BG:.0f} overall", test["Ours-BG"] >= TARGET_OURS_BG, f"{test['Ours-BG']:.1f}"),
        (
            f"Ours >= {TARGET_OURS_CELL:.0f} in every cell",
            all(r["Ours"] >= TARGET_OURS_CELL for r in cells.values()),
            _worst(cells, "Ours"),
        ),
    ]
    best = best_baseline(test)
    for form, oracle in ORACLE_OF.items():
        if best is not None:
            margin = test[form] - best[1]
            what = f"{form} >= {best[0]} (best baseline) + {TARGET_ABOVE_BASELINE:.0f}"
            checks.append((what, margin >= TARGET_ABOVE_BASELINE, f"{margin:+.1f}"))
        gap = test[oracle] - test[form]
        what = f"{form} within {TARGET_BELOW_ORACLE:.0f} of {oracle}"
        checks.append((what, gap <= TARGET_BELOW_ORACLE, f"{test[form]:.1f} against {test[oracle]:.1f}"))
    if all("robot IoU" in r for r in cells.values()):
        checks.append(
            (
                f"robot IoU >= {TARGET_ROBOT_IOU:.2f} in every cell",
                all(r["robot IoU"] >= TARGET_ROBOT_IOU for r in cells.values()),
                _worst(cells, "robot IoU", 3),
            )
        )
    return [f"- {'PASS' if ok else 'FAIL'}: {what} ({value})" for what, ok, value in checks]


def _worst(cells: dict[str, dict[str, float]], key: str, digits: int = 1) -> str:
    name = min(cells, key=lambda n: cells[n][key])
    return f"worst {name} {cells[name][key]:.{digits}f}"


def _markdown(
    result: SuiteResult, rows: dict[str, dict[str, float]], parts: dict[str, dict[str, float]], command: str
) -> str:
    lines = [f"`{command}`\n"] if command else []
    if result.suite.about:
        lines.append(f"{result.suite.about}\n")
    header = ["Cell", "Split", "Objects", *COLUMNS, "Best baseline", "Robot IoU"]
    lines += ["| " + " | ".join(header) + " |", "|---|---|---|" + "---:|" * (len(header) - 3)]
    for name, c in result.cells.items():
        if name in rows:
            lines.append(_row(name, c.cell.split, ", ".join(c.objects), rows[name]))
    for split, part in parts.items():
        lines.append(_row(f"**{split} part**", split, f"{len(result.part(split))} captures", part))
    if "test" in parts:
        lines += ["", "Test part against its targets:", "", *target_lines(result, rows)]
    failed = [f"- {name}, {what}: {error}" for name, c in result.cells.items() for what, error in c.failed.items()]
    if failed:
        lines += ["", "Not evaluated (a re-run tries again and reuses the rest):", "", *failed]
    lines += ["", "Cells:", ""]
    lines += [f"- {name} ({c.cell.split}, {c.minutes:.1f} min): {c.cell.about}" for name, c in result.cells.items()]
    return "\n".join(lines) + "\n"


def _row(name: str, split: str, objects: str, f: dict[str, float]) -> str:
    values = [f"{f[m]:.1f}" if m in f else "" for m in COLUMNS]
    top = best_baseline(f)
    best = f"{top[1]:.1f} ({top[0]})" if top else ""
    robot = f"{f['robot IoU']:.3f}" if "robot IoU" in f else ""
    return f"| {name} | {split} | {objects} | " + " | ".join([*values, best, robot]) + " |"
