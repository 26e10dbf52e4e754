"""The 2F-85's fault codes (gFLT) as typed errors carrying the code and the manual's meaning.

The manual groups them: 0x05 and 0x07 are minor (a request came before activation), 0x08 and
0x09 go away with their cause, and 0x0A..0x0F are major: the gripper keeps them until a rising
edge on rACT. The driver refuses commands after any of them until ``reset_fault``.
"""

from __future__ import annotations

from drivers.errors import DeviceFault

FIRST_MAJOR = 0x0A

MEANINGS = {
    0x05: "action delayed: the activation must be completed first",
    0x07: "the activation bit must be set before an action",
    0x08: "maximum operating temperature exceeded: wait for cool-down",
    0x09: "no communication for at least 1 s",
    0x0A: "under minimum operating voltage",
    0x0B: "automatic release in progress",
    0x0C: "internal fault",
    0x0D: "activation fault",
    0x0E: "over-current triggered",
    0x0F: "automatic release completed",
}


class RobotiqFault(DeviceFault):
    """A fault the gripper reports in gFLT; ``major`` faults need a rising edge on rACT to clear."""

    def __init__(self, device: str, code: int) -> None:
        self.major = code >= FIRST_MAJOR
        meaning = MEANINGS.get(code, "undocumented fault code")
        super().__init__(device, code, f"{meaning} (major: needs a reset)" if self.major else meaning)
