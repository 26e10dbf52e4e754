"""The linear-axis interface: one joint, homed, position-streamed like the arm."""

from __future__ import annotations

from abc import ABC, abstractmethod

from drivers.device import Device
from drivers.joint_guard import JointLimits
from drivers.joint_state import JointState


class LinearAxis(Device, ABC):
    limits: JointLimits  # one joint, m

    @property
    def joint_name(self) -> str:
        return self.limits.names[0]

    @abstractmethod
    def home(self) -> None:
        """Find the reference position; required once before the first move."""

    @abstractmethod
    def read_state(self) -> JointState:
        """Measured position and velocity (one element each)."""

    @abstractmethod
    def command(self, position: float) -> None:
        """Next position target of the stream, m; guarded by ``limits`` before it is sent."""

    @abstractmethod
    def stop(self) -> None:
        """Decelerate and hold."""
