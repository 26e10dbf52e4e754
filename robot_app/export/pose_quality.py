"""How good each segmented pose's object mask is, so that the report can put the worst first.

With ground truth (a simulated session labels every frame): IoU, precision and recall against the
pose's label image (``calibration_free.evaluation.metrics``), and the IoU ranks. Without it, the
*consistency* ranks: the mean IoU of the pose's object mask with those of its ``NEIGHBOURS``
nearest views in the same pass that are not flagged (by tool axis, from the plan; without a plan,
by trajectory index), each moved so that the masks' centroids coincide. Views close on the view
sphere see nearly the same silhouette, so a mask that bled into the background or lost a part
matches none of its neighbours. A flagged pose exports no object mask and is consistent 0.
The masks are compared at most ``COMPARE_WIDTH`` wide: the figure is a proxy, not a measurement.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import cv2
import numpy as np

from calibration_free.evaluation.metrics import Scores, frame_scores
from drivers.camera import Label
from robot_app.planning.motion_plan import MotionPlan
from robot_app.session.errors import SessionError
from robot_app.session.masks import SegmentedPose, object_mask
from robot_app.session.store import Session

NEIGHBOURS = 2
COMPARE_WIDTH = 184  # px


@dataclass(frozen=True)
class PoseQuality:
    """One segmented pose's figures (fractions, 0..1); ``score`` ranks it, lower is worse."""

    item: SegmentedPose
    consistency: float
    truth: Scores | None  # None without ground truth

    @property
    def ranked_by(self) -> str:
        """What ``score`` is: ``IoU`` against ground truth, else the ``consistency``."""
        return "IoU" if self.truth is not None else "consistency"

    @property
    def score(self) -> float:
        return self.truth.iou if self.truth is not None else self.consistency

    def columns(self) -> dict[str, float]:
        """The figures in percent, the ranking one first, as the report's table shows them."""
        consistency = {"consistency %": 100 * self.consistency}
        if self.truth is None:
            return consistency
        t = self.truth
        return {"IoU %": 100 * t.iou, "precision %": 100 * t.precision, "recall %": 100 * t.recall, **consistency}


def measure(session: Session, segmented: list[SegmentedPose], plan: MotionPlan | None) -> list[PoseQuality]:
    """The quality of each pose of ``segmented`` (in trajectory order, not empty), in the same order;
    every frame has the first one's size (one camera per session). Poses are read on threads (PNG
    decoding releases the GIL): reading the masks is most of the time."""
    size = session.image(segmented[0].pose.key, "pose").shape[:2]
    with ThreadPoolExecutor(thread_name_prefix="report") as pool:
        figures = list(pool.map(lambda item: _figures(session, item, size), segmented))
    centred, truths = zip(*figures, strict=True)
    consistency = _consistency(segmented, list(centred), _neighbours(segmented, plan))
    return [PoseQuality(*fields) for fields in zip(segmented, consistency, truths, strict=True)]


def worst_first(qualities: list[PoseQuality]) -> list[PoseQuality]:
    """Lowest score first; equal scores in trajectory order."""
    return sorted(qualities, key=lambda q: (q.score, q.item.pose.index))


def _figures(session: Session, item: SegmentedPose, size: tuple[int, int]) -> tuple[np.ndarray, Scores | None]:
    """The pose's object mask, shrunk and centred, and its scores against ground truth (None without)."""
    mask = object_mask(session, item, size)
    truth = None
    if session.has_labels():
        truth = frame_scores(mask, session.labels(item.pose.key, "pose") == Label.OBJECT)
    return _centred(mask), truth


def _centred(mask: np.ndarray) -> np.ndarray:
    """``mask`` at most ``COMPARE_WIDTH`` wide, on a canvas twice its size with its centroid at the middle."""
    height, width = mask.shape
    if width > COMPARE_WIDTH:
        height, width = round(height * COMPARE_WIDTH / width), COMPARE_WIDTH
        mask = cv2.resize(mask.astype(np.uint8) * 255, (width, height), interpolation=cv2.INTER_AREA) > 127
    canvas = np.zeros((2 * height, 2 * width), bool)
    rows, cols = np.nonzero(mask)
    if len(rows):
        top, left = height - int(rows.mean()), width - int(cols.mean())
        canvas[top : top + height, left : left + width] = mask
    return canvas


def _neighbours(segmented: list[SegmentedPose], plan: MotionPlan | None) -> list[list[int]]:
    """For each pose, the positions in ``segmented`` of its ``NEIGHBOURS`` nearest views in its pass that
    are not flagged: by tool axis with a plan, else by trajectory index."""
    if plan is None:
        index = np.array([float(item.pose.index) for item in segmented])
        similarity = -np.abs(index[:, None] - index[None, :])
    else:
        axes = {v.index: np.array(v.rotation)[:, 2] for p in plan.passes for v in p.views}
        if missing := [item.pose.key for item in segmented if item.pose.index not in axes]:
            raise SessionError(f"poses {missing[:3]}{'...' if len(missing) > 3 else ''}: not views of the plan")
        directions = np.array([axes[item.pose.index] for item in segmented])
        similarity = directions @ directions.T
    passes = np.array([item.pose.pass_index for item in segmented])
    flagged = np.array([item.flagged for item in segmented])
    similarity[(passes[:, None] != passes[None, :]) | flagged[None, :] | np.eye(len(segmented), dtype=bool)] = -np.inf
    order = np.argsort(-similarity, axis=1, kind="stable")[:, :NEIGHBOURS]
    return [[int(j) for j in row if np.isfinite(similarity[i, j])] for i, row in enumerate(order)]


def _consistency(segmented: list[SegmentedPose], centred: list[np.ndarray], near: list[list[int]]) -> list[float]:
    """Mean IoU with the neighbours' centred masks (1 without neighbours: nothing to disagree with)."""
    values = []
    for item, mask, others in zip(segmented, centred, near, strict=True):
        ious = [frame_scores(mask, centred[j]).iou for j in others]
        values.append(0.0 if item.flagged else float(np.mean(ious)) if ious else 1.0)
    return values
