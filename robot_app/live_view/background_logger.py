"""Work for the view, done on a thread of its own and never waited for: a full queue drops the job.

The capture hands its jobs over from the control path (the executor's cycle calls the recorder),
so handing over must cost nothing and never block: a viewer that falls behind (a slow network, a
loaded machine) loses poses, the capture none. The thread also runs a periodic job (what is read
rather than handed over: masks from disk, the link's statistics). A job that fails is logged and
skipped: the view never stops a capture.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable

log = logging.getLogger(__name__)

Job = Callable[[], None]


class BackgroundLogger:
    def __init__(self, name: str, capacity: int, periodic: Job, period_s: float) -> None:
        """``capacity``: jobs waiting at most; ``periodic`` runs every ``period_s`` s and once more at ``close``."""
        self.name = name
        self.dropped = 0  # jobs refused because the queue was full
        self._jobs: queue.Queue[Job | None] = queue.Queue(capacity)
        self._periodic, self._period_s = periodic, period_s
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, job: Job) -> bool:
        """Queue ``job``; False (and counted in ``dropped``) when the queue is full. Never blocks."""
        try:
            self._jobs.put_nowait(job)
        except queue.Full:
            self.dropped += 1
            return False
        return True

    def close(self) -> None:
        """Run what is queued and the periodic job a last time, then end the thread."""
        self._jobs.put(None)
        self._thread.join()

    def _run(self) -> None:
        due = time.monotonic() + self._period_s
        while True:
            try:
                job = self._jobs.get(timeout=max(due - time.monotonic(), 0.0))
            except queue.Empty:
                job = _nothing
            if job is None:
                break
            self._safely(job)
            if time.monotonic() >= due:
                self._safely(self._periodic)
                due = time.monotonic() + self._period_s
        self._safely(self._periodic)

    def _safely(self, job: Job) -> None:
        try:
            job()
        except Exception as error:
            log.warning("%s: a view update failed and was skipped: %s", self.name, error)
            log.debug("the failed view update", exc_info=True)


def _nothing() -> None:
    """What the thread does when no job came in time: only the periodic one, which is due."""
