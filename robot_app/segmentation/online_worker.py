"""Segmentation while the capture runs, in a process of its own.

torch must not stall the control link, so the worker is a separate (spawned) process, which the
operator's Ctrl-C does not reach (``drivers.child_process``: the capture ends it after braking).
It follows the session's ``poses.jsonl`` and segments each completed pose in order, writing its
masks next to its frames. When it falls behind, poses simply wait on disk: nothing is dropped, and the
backlog (recorded minus segmented) is shown live. On a restart it first catches up with every
pose that has no masks yet, so a resumed or interrupted session ends fully segmented.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import signal
import sys
import time
import traceback
from collections.abc import Callable
from multiprocessing.sharedctypes import Synchronized
from pathlib import Path
from typing import Any

from drivers.child_process import shield_child, start_shielded
from robot_app.config import Config
from robot_app.session.masks import capture_poses, mask_flags
from robot_app.session.store import Session

POLL_S = 0.05


class SegmentationError(RuntimeError):
    """The worker failed; the message carries its traceback's last line."""


def segment_session(
    session_dir: Path,
    config: Config,
    stop: Any | None = None,
    done: Synchronized | None = None,
    on_pose: Callable[[int], None] | None = None,
) -> int:
    """Segment every unsegmented capture pose of the session; with ``stop``, keep following new ones
    until it is set and all are done. ``on_pose(left)`` after each pose. Returns how many it did."""
    from robot_app.segmentation.pose import PoseSegmentation

    segmentation = PoseSegmentation.from_config(config)
    finished = set(mask_flags(Session(session_dir)))
    count = 0
    while True:
        session = Session(session_dir)
        todo = [p for p in capture_poses(session) if p.key not in finished]
        for position, pose in enumerate(segmentation.segment(session, todo), 1):
            finished.add(pose.key)
            count += 1
            if done is not None:
                done.value = len(finished)
            if on_pose is not None:
                on_pose(len(todo) - position)
        if not todo:
            if stop is None or stop.is_set():
                segmentation.report_fallbacks(count)
                return count
            stop.wait(POLL_S)


def _worker(session_dir: Path, config: dict, stop: Any, done: Synchronized, errors: Any) -> None:
    shield_child()
    _die_with_parent()
    try:
        segment_session(session_dir, Config.model_validate(config), stop, done)
    except BaseException as exc:  # reported to the capture, which raises it
        errors.put(f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}")


PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _die_with_parent() -> None:
    """Ask Linux to kill this worker when the capture dies (kill -9, power cut of its terminal).

    A daemon process is only stopped by a parent that exits normally; an orphaned worker would go
    on writing masks into the session while a resumed capture's own worker segments the same poses.
    """
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        if multiprocessing.parent_process() is not None and not multiprocessing.parent_process().is_alive():
            sys.exit(1)  # the capture died before the request took effect


class OnlineSegmentation:
    """The capture's handle on the worker: start, live progress, finish (raising its failure)."""

    def __init__(self, session_dir: Path, config: Config) -> None:
        context = multiprocessing.get_context("spawn")
        self._stop = context.Event()
        self._errors = context.Queue()
        self.done = context.Value("i", len(mask_flags(Session(session_dir))))
        self._started = time.monotonic()
        self._first = self.done.value
        self._process = context.Process(
            target=_worker,
            args=(session_dir, config.model_dump(mode="json"), self._stop, self.done, self._errors),
            name="online-segmentation",
            daemon=True,
        )
        start_shielded(self._process)

    def status(self, recorded: int) -> dict[str, str]:
        """For the progress bar: segmentation rate and backlog; raises the worker's failure at once."""
        self._raise_failure()
        rate = (self.done.value - self._first) / max(time.monotonic() - self._started, 1e-9)
        return {"segmented_per_s": f"{rate:.1f}", "backlog": str(max(recorded - self.done.value, 0))}

    def finish(self) -> None:
        """Let the worker segment what is left, wait for it, and raise its failure if it had one."""
        self._stop.set()
        self._process.join()
        self._raise_failure()
        if self._process.exitcode != 0:
            raise SegmentationError(f"online segmentation ended with exit code {self._process.exitcode}")

    def abort(self) -> None:
        """Stop now (Ctrl-C): what is segmented stays; ``robot-app segment`` or a resume does the rest."""
        self._stop.set()
        self._process.join(5.0)
        if self._process.is_alive():
            self._process.kill()  # it ignores SIGTERM; its mask files are written atomically

    def _raise_failure(self) -> None:
        if not self._errors.empty():
            raise SegmentationError(f"online segmentation failed: {self._errors.get()}")
