"""The poses the segmentation has finished since last asked, read from the session's ``masks.jsonl``.

The online worker runs in a process of its own and writes each pose's masks, then its line
(robot_app/session/masks.py); the view follows the file instead of hearing from the worker, so
nothing in the worker or on the control path waits for the view. A pose segmented again (the
refinement against the capture's still background) comes again, with its new masks.
"""

from __future__ import annotations

from pathlib import Path

from robot_app.session.jsonl import read_jsonl
from robot_app.session.masks import MASKS_LOG, SegmentedPose, segmented_poses
from robot_app.session.store import Session


class MaskFollower:
    def __init__(self, directory: Path) -> None:
        self.path = directory / MASKS_LOG
        self._lines = 0  # lines already handed out
        self._size = 0  # bytes of the file when last read

    def new(self) -> list[SegmentedPose]:
        """The poses whose lines were appended since the last call, in the order of their lines."""
        size = self.path.stat().st_size if self.path.exists() else 0
        if size == self._size:
            return []
        self._size = size
        session = Session(self.path.parent)
        keys = read_jsonl(self.path, lambda record: str(record["key"]), "mask record")
        fresh, self._lines = keys[self._lines :], len(keys)
        segmented = {item.pose.key: item for item in segmented_poses(session)}
        return [segmented[key] for key in fresh]
