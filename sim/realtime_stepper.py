"""Advances a world in wall-clock time from a thread of its own (hardware-in-the-loop).

With the real drivers, time is the wall clock: the emulated devices must move while nobody
sleeps on a simulated clock. The stepper keeps simulated time level with the wall clock, one
``time_step`` at a time; the emulators only command and read their simulated devices. It is a
device of the rig: connected first (the world starts moving), disconnected last.
"""

from __future__ import annotations

import threading
import time

from drivers.device import Device
from sim.world import SimWorld


class RealTimeStepper(Device):
    def __init__(self, world: SimWorld) -> None:
        super().__init__("sim stepper")
        self.world = world
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="sim-stepper", daemon=True)
        self.late_steps = 0  # steps taken behind schedule (the machine stalled)

    def _on_connect(self) -> None:
        self._thread.start()

    def _on_disconnect(self) -> None:
        self._stop.set()
        self._thread.join()

    def _run(self) -> None:
        start_wall = time.monotonic_ns()
        start_sim = self.world.time_ns
        step_ns = round(self.world.settings.time_step * 1e9)
        while not self._stop.is_set():
            due = start_wall + (self.world.time_ns - start_sim) + step_ns
            wait = (due - time.monotonic_ns()) / 1e9
            if wait > 0:
                self._stop.wait(wait)
            elif wait < -step_ns / 1e9:
                self.late_steps += 1
            self.world.step()
