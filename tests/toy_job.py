"""The evaluation's job at toy sizes, run as an operator runs it: ``python -m robot_app.cli`` in a
subprocess. 160x120 frames, 5 views and networks trained for seconds make the numbers
meaningless; what the tests using it check is the job itself."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOY = [
    "camera.width=160",
    "camera.height=120",
    *(
        f"{job}.{key}"
        for job in ("evaluation", "dry_run")
        for key in ("views=5", "objects=[mug]", "obj_agn_time_budget_s=3")
    ),
    "evaluation.deformable=[]",
    "robot_seg.training.time_budget_s=3",
    "robot_seg.input_size=[64, 112]",
    "robot_seg.threads=1",
    "robot_seg.builtin_occluders=6",
    "robot_seg.train_samples=64",
    "robot_seg.val_samples=4",
]


def run(*arguments: str, then: tuple[str, ...] = ()) -> subprocess.CompletedProcess:
    """The command with the toy sizes, then the overrides ``then`` (which win over them)."""
    sets = [arg for item in [*TOY, *then] for arg in ("--set", item)]
    command = [sys.executable, "-m", "robot_app.cli", *arguments, *sets]
    return subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=900)
