"""A picture of per-pose quality: over the trajectory, and (with a plan) where each view lies on the view sphere.

Bad poses that bunch together in the trajectory or on the sphere point at a cause in the views
(the object turned edge-on, the gripper in front of it, a dark side), scattered ones at single frames.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from robot_app.export.pose_quality import PoseQuality
from robot_app.planning.motion_plan import MotionPlan

PASS_COLOURS = ["tab:blue", "tab:green"]


def plot_quality(qualities: list[PoseQuality], plan: MotionPlan | None, path: Path) -> None:
    """Save each pose's score over its trajectory index (``qualities`` in trajectory order), flagged poses
    marked, the consistency beside it where the score is ground truth's IoU; with a plan, the scores on
    the view sphere at the views' tool axes."""
    measure = qualities[0].ranked_by
    fig = plt.figure(figsize=(12 if plan else 7, 5))
    axes = fig.add_subplot(1, 2 if plan else 1, 1)
    index = np.array([q.item.pose.index for q in qualities])
    passes = np.array([q.item.pose.pass_index for q in qualities])
    score = np.array([100 * q.score for q in qualities])
    for k in np.unique(passes):
        axes.scatter(index[passes == k], score[passes == k], s=14, color=PASS_COLOURS[k % 2], label=f"pass {k + 1}")
    if qualities[0].truth is not None:
        consistency = [100 * q.consistency for q in qualities]
        axes.plot(index, consistency, color="grey", linewidth=0.8, label="consistency")
    flagged = np.array([q.item.flagged for q in qualities])
    if flagged.any():
        axes.scatter(index[flagged], score[flagged], s=40, color="red", marker="x", label="flagged")
    axes.set(xlabel="trajectory index", ylabel=f"{measure} %", ylim=(-3, 103), title=f"{measure} per pose")
    axes.legend(loc="lower left", fontsize=8)
    if plan:
        _sphere(fig, qualities, measure, plan)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _sphere(fig: plt.Figure, qualities: list[PoseQuality], measure: str, plan: MotionPlan) -> None:
    """The scores at the tool axes of the planned views the poses were taken at (the second pass a
    little outward, as in the coverage plot)."""
    axis = {v.index: np.array(v.rotation)[:, 2] * (1.0 + 0.04 * k) for k, p in enumerate(plan.passes) for v in p.views}
    shown = [q for q in qualities if q.item.pose.index in axis]
    sphere = fig.add_subplot(1, 2, 2, projection="3d")
    points = np.array([axis[q.item.pose.index] for q in shown]).reshape(-1, 3)
    drawn = sphere.scatter(*points.T, c=[100 * q.score for q in shown], cmap="RdYlGn", vmin=0, vmax=100, s=18)
    fig.colorbar(drawn, ax=sphere, shrink=0.7, label=f"{measure} %")
    sphere.set_title(f"{measure} at the tool axes on the view sphere")
    sphere.set_box_aspect((1, 1, 1))
