"""Typed faults of every device, so the application can react to each kind without parsing text.

A fault detected by a background thread (the FRI cycle, a camera grab loop) is stored by the
device and raised at the application's next call to it; see ``Device.check``.
"""

from __future__ import annotations


class DeviceError(RuntimeError):
    """Base of all device faults; ``device`` names the device it came from."""

    def __init__(self, device: str, message: str) -> None:
        super().__init__(f"{device}: {message}")
        self.device = device


class LifecycleError(DeviceError):
    """A call in the wrong lifecycle state (e.g. a motion command before enable)."""


class LinkLost(DeviceError):
    """Communication with the device stopped (no answer, link cut, camera unplugged)."""


class CommunicationError(DeviceError):
    """Frames were garbled or unanswered (CRC errors, timeouts) beyond the retries allowed."""


class ProtocolError(DeviceError):
    """The device answered something the protocol does not allow (wrong size, id or state)."""


class LimitViolation(DeviceError):
    """A command outside the joint limits or faster than the velocity limits allow; not sent."""


class DeviceFault(DeviceError):
    """The device reports a fault of its own; ``code`` is its code and the message its meaning."""

    def __init__(self, device: str, code: int, meaning: str) -> None:
        super().__init__(device, f"fault 0x{code:02X}: {meaning}")
        self.code = code
        self.meaning = meaning


class StaleFrame(DeviceError):
    """The newest camera frame is older than the caller accepts."""
