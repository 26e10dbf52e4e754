"""Rendering RGB and segmentation images in a PyBullet DIRECT client.

The EGL plugin renders with OpenGL (Mesa llvmpipe here, or a GPU); it must be loaded before any
body exists, so the world picks its renderer first. When the plugin does not load, PyBullet's
TinyRenderer (CPU) is used; the log says which one is active. The EGL renderer keeps one visual
mesh per file name, whatever scale the file is loaded at again: the world loads each scale of an
object under a name of its own (sim/scale_aliases.py).
"""

from __future__ import annotations

import logging
import pkgutil
from dataclasses import dataclass

import numpy as np
import pybullet as p

from sim.quiet import quiet_c_output

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Rendered:
    rgb: np.ndarray  # HxWx3 uint8
    segmentation: np.ndarray  # HxW int32: object id + ((link index + 1) << 24), -1 for nothing


class Renderer:
    """The renderer of one client: EGL when wanted and available, else TinyRenderer."""

    def __init__(self, client: int, choice: str) -> None:
        self.client = client
        self.name = "tiny"
        if choice in ("auto", "egl"):
            self.name = "egl" if self._load_egl() else "tiny"
            if choice == "egl" and self.name != "egl":
                raise RuntimeError("sim.renderer is 'egl' but PyBullet's EGL renderer plugin did not load")
        log.info("PyBullet renderer: %s", "EGL (OpenGL)" if self.name == "egl" else "TinyRenderer (CPU)")
        self._mode = p.ER_BULLET_HARDWARE_OPENGL if self.name == "egl" else p.ER_TINY_RENDERER

    def _load_egl(self) -> bool:
        loader = pkgutil.get_loader("eglRenderer")
        if loader is None:
            return False
        with quiet_c_output():
            plugin = p.loadPlugin(loader.get_filename(), "_eglRendererPlugin", physicsClientId=self.client)
        return plugin >= 0

    def render(
        self,
        width: int,
        height: int,
        view: list[float],
        projection: list[float],
        light_direction: tuple[float, float, float],
    ) -> Rendered:
        with quiet_c_output():  # the OpenGL driver prints banners on some renders
            _, _, rgba, _, seg = p.getCameraImage(
                width,
                height,
                view,
                projection,
                lightDirection=list(light_direction),
                shadow=1,
                renderer=self._mode,
                flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
                physicsClientId=self.client,
            )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
        return Rendered(np.ascontiguousarray(rgb), np.asarray(seg, dtype=np.int32).reshape(height, width))
