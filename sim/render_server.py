"""Rendering for hardware-in-the-loop runs, in a process of its own.

A PyBullet render is one long C call that holds Python's GIL (25-30 ms with EGL, far longer with
TinyRenderer). In-process, it would freeze the emulated controller's thread for that long and the
real FRI link would see its robot fall silent. So a mirror world, built from the same settings
(and therefore the same seeded scene), lives in another process: it is given the main world's
state (joint positions, the held object's pose, its time) and renders it, while the emulators run on.
The operator's Ctrl-C does not reach it (``drivers.child_process``); it ends when told to, or
when the application's end of the pipe closes.
"""

from __future__ import annotations

import multiprocessing
from multiprocessing.connection import Connection

import numpy as np

from drivers.child_process import shield_child, start_shielded
from drivers.device import Device
from drivers.errors import LinkLost
from sim.world import SimWorld, WorldSettings, WorldState

TIMEOUT_S = 30.0  # a render that takes longer means the process is gone


def _serve(settings: WorldSettings, connection: Connection) -> None:
    shield_child()
    world = SimWorld(settings)
    try:
        connection.send("ready")
        while (state := connection.recv()) is not None:
            world.show(state)
            connection.send(world.render())
    except (EOFError, BrokenPipeError):
        return  # the application is gone: nothing to render for
    finally:
        world.close()


class RenderServer(Device):
    def __init__(self, settings: WorldSettings) -> None:
        super().__init__("render server")
        self.settings = settings
        self._connection: Connection | None = None
        self._process: multiprocessing.Process | None = None

    def _on_connect(self) -> None:
        ours, theirs = multiprocessing.get_context("spawn").Pipe()
        self._process = multiprocessing.get_context("spawn").Process(
            target=_serve, args=(self.settings, theirs), name="render-server", daemon=True
        )
        start_shielded(self._process)
        self._connection = ours
        if not ours.poll(TIMEOUT_S) or ours.recv() != "ready":
            raise LinkLost(self.name, "the render process did not start")

    def render(self, state: WorldState) -> tuple[np.ndarray, np.ndarray]:
        """RGB and labels of ``state``; waiting here releases the GIL, so the emulators keep running."""
        if self._connection is None:
            raise LinkLost(self.name, "not connected")
        self._connection.send(state)
        if not self._connection.poll(TIMEOUT_S):
            raise LinkLost(self.name, f"no render within {TIMEOUT_S} s")
        return self._connection.recv()

    def _on_disconnect(self) -> None:
        if self._connection is not None:
            self._connection.send(None)
            self._connection.close()
        if self._process is not None:
            self._process.join(10.0)
            if self._process.is_alive():
                self._process.kill()
        self._connection = self._process = None
