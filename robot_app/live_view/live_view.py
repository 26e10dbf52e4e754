"""A command's live view (``--view``): one recording per session it records, on one target, with the
run's warnings.

The recorder opens the session's view once the session's folder exists (``session``) and hands it
each pose; the command closes the view when it ends (``with``), after the segmentation's last
masks, so those are in it too. A later session of the same command (a dry run's captures) ends
the one before.
"""

from __future__ import annotations

import logging
from pathlib import Path
from types import TracebackType

import rerun as rr

from drivers.arm import Arm
from robot_app.live_view.layout import APPLICATION_ID, blueprint
from robot_app.live_view.session_view import THREAD_NAME, SessionView
from robot_app.live_view.target import ViewSink, ViewTarget
from robot_app.planning.motion_plan import MotionPlan

log = logging.getLogger(__name__)


class LiveView:
    def __init__(self, target: ViewTarget, file_per_session: bool = False) -> None:
        """``file_per_session``: the command records several sessions (an .rrd file per session)."""
        self.target, self.file_per_session = target, file_per_session
        self._sink: ViewSink | None = None
        self._current: SessionView | None = None
        self._warnings = _Warnings(self)

    def __enter__(self) -> LiveView:
        self._sink = ViewSink(self.target, self.file_per_session)
        logging.getLogger().addHandler(self._warnings)
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.close()

    def where(self) -> str:
        """What the operator opens to see the view."""
        assert self._sink is not None, "a LiveView is used inside its with block"
        return self._sink.where()

    def session(self, directory: Path, plan: MotionPlan, arm: Arm | None) -> SessionView:
        """The view of the session in ``directory`` (its manifest written), which follows ``plan``."""
        assert self._sink is not None, "a LiveView is used inside its with block"
        self._end_session()
        recording = rr.RecordingStream(APPLICATION_ID)
        where = self._sink.connect(recording, directory.name, blueprint())
        recording.send_recording_name(directory.name)
        self._current = SessionView(recording, directory, plan, arm)
        log.info("live view of %s: %s", directory, where)
        return self._current

    def warning(self, level: int, text: str) -> None:
        if self._current is not None:
            self._current.warning(level, text)

    def close(self) -> None:
        logging.getLogger().removeHandler(self._warnings)
        self._end_session()
        if self._sink is not None:
            self._sink.close()
            self._sink = None

    def _end_session(self) -> None:
        current, self._current = self._current, None
        if current is not None:
            current.close()


class _Warnings(logging.Handler):
    """The run's warnings and errors, into the view of the session being recorded (not the view's own)."""

    def __init__(self, view: LiveView) -> None:
        super().__init__(logging.WARNING)
        self.view = view

    def emit(self, record: logging.LogRecord) -> None:
        if record.threadName != THREAD_NAME:
            self.view.warning(record.levelno, record.getMessage())
