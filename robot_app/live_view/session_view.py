"""One session's live view: the poses the recorder hands over, the masks the worker writes, the FRI
link's statistics, drawn on a background thread (``BackgroundLogger``).

The recorder's hook (``pose``) only queues references to what it stored: encoding the frame,
reading the masks and sending happen on the view's thread, and a view that falls behind drops
poses (counted, and said at the end) instead of holding the capture up. The masks come from disk
(``MaskFollower``); the link's statistics are read from the arm once a second, until the recorder
lets the devices go (``release_devices``).
"""

from __future__ import annotations

import logging
import threading
import time
from pathlib import Path

import numpy as np
import rerun as rr

from drivers.arm import Arm
from drivers.fri.arm import FriArm
from drivers.fri.link_statistics import LinkStatistics
from drivers.fri.protocol import FriQuality
from robot_app.live_view.background_logger import BackgroundLogger
from robot_app.live_view.drawing import SessionDrawing, shown_role
from robot_app.live_view.mask_follower import MaskFollower
from robot_app.planning.motion_plan import MotionPlan
from robot_app.session.store import PoseRecord, Session

log = logging.getLogger(__name__)

THREAD_NAME = "live-view"
QUEUE_POSES = 32  # poses waiting to be drawn at most (a few seconds of a capture)
POLL_S = 0.2  # s between looks at masks.jsonl
LINK_PERIOD_S = 1.0  # s between readings of the link's statistics

LinkReading = tuple[LinkStatistics, FriQuality | None]


class SessionView:
    def __init__(self, recording: rr.RecordingStream, directory: Path, plan: MotionPlan, arm: Arm | None) -> None:
        """``arm``: read for the link's statistics (None: none drawn)."""
        self._recording = recording
        self._drawing = SessionDrawing(recording, Session(directory), plan)
        self._masks = MaskFollower(directory)
        self._arm, self._arm_lock = arm, threading.Lock()
        self._released = False  # the recorder let the devices go
        self._link_due = 0.0
        self._handed, self._dropped = 0, 0  # poses handed over, and of them dropped
        self._logger = BackgroundLogger(THREAD_NAME, QUEUE_POSES, self._poll, POLL_S)

    def pose(self, record: PoseRecord, images: dict[str, np.ndarray]) -> None:
        """A pose the recorder stored, with its frames by role. Called on the control path: never blocks."""
        image = images.get(shown_role(record))
        self._handed += 1
        if not self._logger.submit(lambda: self._drawing.pose(record, image)):
            self._dropped += 1

    def warning(self, level: int, text: str) -> None:
        """A warning of the run (any thread); never blocks."""
        self._logger.submit(lambda: self._drawing.warning(level, text))

    def release_devices(self) -> None:
        """The recording ends and the devices are about to close: queue the link's last statistics, read the arm
        no more, and say (into the session's log and the view) how many poses the view dropped."""
        with self._arm_lock:
            arm, self._arm = self._arm, None
            released, self._released = self._released, True
        if released:
            return
        reading = _link_reading(arm) if arm is not None else None
        if reading is not None:
            self._logger.submit(lambda: self._drawing.link(*reading))
        if self._dropped:
            log.warning("live view: %d of %d poses dropped (the session has them all)", self._dropped, self._handed)

    def close(self) -> None:
        """Draw what is queued and the masks written so far, and end the recording."""
        self.release_devices()
        self._logger.close()
        self._recording.disconnect()

    def _poll(self) -> None:
        for item in self._masks.new():
            self._drawing.masks(item)
        if time.monotonic() < self._link_due:
            return
        self._link_due = time.monotonic() + LINK_PERIOD_S
        with self._arm_lock:
            reading = _link_reading(self._arm) if self._arm is not None else None
        if reading is not None:
            self._drawing.link(*reading)


def _link_reading(arm: Arm) -> LinkReading | None:
    """The link's statistics and, for the FRI arm, the quality the controller judges; None without a link."""
    statistics = arm.statistics()
    if statistics is None:
        return None
    measurement = arm.measurement() if isinstance(arm, FriArm) else None
    return statistics, FriQuality(int(measurement["quality"])) if measurement is not None else None
