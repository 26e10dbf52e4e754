"""The camera interface: the newest frame with its capture time, refused when too old."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from drivers.device import Device


@dataclass(frozen=True)
class Frame:
    image: np.ndarray  # HxWx3 uint8 RGB
    timestamp_ns: int  # monotonic time of capture (simulated time in sim)
    index: int  # frame counter of the stream
    labels: np.ndarray | None = None  # HxW uint8 ground truth, simulation only


class Camera(Device, ABC):
    width: int
    height: int
    fps: float

    @abstractmethod
    def latest(self, max_age_s: float) -> Frame:
        """The newest frame; ``StaleFrame`` if it is older than ``max_age_s``."""
