"""The masks the segmentation writes next to a pose's frames, and reading them back.

Per pose, in ``poses/<key>/``: ``object_mask.png`` (ours, post-processed), ``object_mask_raw.png``
(before post-processing), ``robot_mask.png`` (the robot network) and ``motion_mask.png`` (the
flow), 0/255 PNG. A pose is segmented exactly when its line is in ``masks.jsonl``: the files are
written first (each via a temporary name), the line last, so a reader, an export taken during a
capture, or a resumed segmentation never sees half a pose's masks.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robot_app.session.errors import SessionError
from robot_app.session.jsonl import append_jsonl, read_jsonl
from robot_app.session.store import PoseRecord, Session, read_png, write_png_atomic

MASKS_LOG = "masks.jsonl"
OBJECT_MASK = "object_mask.png"
OBJECT_MASK_RAW = "object_mask_raw.png"
ROBOT_MASK = "robot_mask.png"
MOTION_MASK = "motion_mask.png"
JAWS_SUFFIX = "_jaws"


@dataclass(frozen=True)
class SegmentedPose:
    """A capture pose the worker has finished; flagged: too little motion, its object mask is empty."""

    pose: PoseRecord
    flagged: bool


def write_pose_masks(
    session_dir: Path,
    key: str,
    masks: dict[str, np.ndarray],
    flagged: bool,
    seconds: float,
    refined: bool = False,
    fallback: bool = False,
) -> None:
    """Write a pose's masks (name -> HxW bool), then its line in ``masks.jsonl``; ``refined``: segmented
    against the capture's still background (robot_app/segmentation/refinement.py); ``fallback``: online,
    the robot-only session's background did not match the pose, so its masks are the flow's form."""
    directory = session_dir / "poses" / key
    for name, mask in masks.items():
        write_png_atomic(directory / name, mask.astype(np.uint8) * 255)
    record = {
        "key": key,
        "flagged": flagged,
        "refined": refined,
        "fallback": fallback,
        "object_pixels": int(masks[OBJECT_MASK].sum()),
        "seconds": seconds,
    }
    append_jsonl(session_dir / MASKS_LOG, record)


def mask_flags(session: Session) -> dict[str, bool]:
    """Whether each segmented pose is flagged, by key; a later line for the same key (a re-segmented pose) wins."""
    return {key: bool(record["flagged"]) for key, record in _mask_records(session).items()}


def refined_keys(session: Session) -> set[str]:
    """The poses whose latest masks were segmented against the capture's still background."""
    return {key for key, record in _mask_records(session).items() if record["refined"]}


def _mask_records(session: Session) -> dict[str, dict]:
    """Each segmented pose's latest line of ``masks.jsonl``, by key."""
    lines = read_jsonl(session.directory / MASKS_LOG, _mask_record, "mask record")
    return dict(lines)


def _mask_record(data: dict) -> tuple[str, dict]:
    return str(data["key"]), {"flagged": bool(data["flagged"]), "refined": bool(data.get("refined", False))}


def capture_poses(session: Session) -> list[PoseRecord]:
    """The poses that carry a flow triple, in trajectory order; jaw frames belong to robot learning."""
    return sorted((p for p in session.poses if not p.key.endswith(JAWS_SUFFIX)), key=lambda p: p.index)


def segmented_poses(session: Session) -> list[SegmentedPose]:
    """Capture poses the worker has finished, in trajectory order."""
    flags = mask_flags(session)
    return [SegmentedPose(p, flags[p.key]) for p in capture_poses(session) if p.key in flags]


def read_mask(session: Session, key: str, name: str, size: tuple[int, int]) -> np.ndarray:
    """A worker mask as HxW bool, refused unless it is a single-channel image of the frame's size (H, W)."""
    path = session.pose_dir(key) / name
    image = read_png(path, rgb=False)
    if image.ndim != 2 or image.shape != size:
        raise SessionError(f"{path}: a mask must be a {size[0]}x{size[1]} single-channel image, got {image.shape}")
    return image > 0


def object_mask(session: Session, item: SegmentedPose, size: tuple[int, int]) -> np.ndarray:
    """The pose's object mask, empty when flagged: the flag is the worker's verdict, so the export, the
    contact sheet and the scores all follow it even where a mask file disagrees."""
    mask = read_mask(session, item.pose.key, OBJECT_MASK, size)
    return np.zeros_like(mask) if item.flagged else mask
