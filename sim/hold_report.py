"""Why the simulated jaws do not hold an object, in terms of the object an operator can change.

When a grasp closes on nothing or an object slips during a pass, the capture only hears gOBJ.
The simulator knows more: the object's mass and friction, its width across the jaws against
their stroke, and where and how hard the pads touch it. A pad on a face that slopes from its
squeeze by more than the friction angle (atan of the friction coefficient) pushes the object
sideways instead of holding it; friction at the pads bears at most the friction coefficient times
the squeeze, which a real grip must set against the object's weight. Bullet combines two bodies'
friction by multiplying them, so the pads' friction counts too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

if TYPE_CHECKING:
    from sim.world import SimWorld

GRAVITY = 9.81  # m/s²
CLOSED = 0.001  # m: jaws this close to shut hold nothing between them


@dataclass(frozen=True)
class HoldReport:
    name: str
    mass: float  # kg
    friction: float  # the object's lateral friction
    pad_friction: float  # the pads' lateral friction
    across: float  # m, the object's box across the jaws
    stroke: float  # m, the jaws' largest opening
    opening: float  # m, the jaws now
    slopes: tuple[float, ...]  # rad, each pad contact's normal from the squeeze
    squeeze: float  # N, the pads' normal forces together

    @property
    def friction_angle(self) -> float:
        """rad: a pad on a face sloping more than this from its squeeze slides off it."""
        return math.atan(self.friction * self.pad_friction)

    def __str__(self) -> str:
        weight = GRAVITY * self.mass
        facts = (
            f"the {self.name} as simulated: {self.mass:.2f} kg ({weight:.1f} N), friction {self.friction:.2f} "
            f"(pads {self.pad_friction:.2f}), {_mm(self.across)} across the jaws of their {_mm(self.stroke)} "
            f"stroke; the jaws are at {_mm(self.opening)}"
        )
        return f"{facts}: {self._why(weight)}"

    def _why(self, weight: float) -> str:
        if self.opening < CLOSED:
            return "nothing of it lies between the pads' faces (hand it over so that it does)"
        if not self.slopes:
            return "the pads touch nothing of it (hand it over so that its narrow side lies between them)"
        steepest = max(self.slopes)
        if steepest > self.friction_angle:
            return (
                f"the pads touch it on a face sloping {math.degrees(steepest):.0f} deg from their squeeze, more "
                f"than the {math.degrees(self.friction_angle):.0f} deg its friction holds, so the squeeze pushes "
                "it out of the jaws (they bear on a part narrower than its box): hand it over where the pads meet "
                "flat, parallel faces, or give it more friction"
            )
        bears = self.friction * self.pad_friction * self.squeeze
        if bears < weight:
            return (
                f"friction at the pads bears {bears:.1f} N, less than its weight: a lighter object, more friction "
                "or more grip force"
            )
        return (
            f"the pads bear on it squarely and their friction bears {bears:.1f} N, more than its weight: the "
            "simulator sees no cause in the object"
        )


def hold_report(world: SimWorld, opening: float, stroke: float) -> HoldReport | None:
    """What ``world`` shows of its object and the pads on it, the jaws at ``opening`` of ``stroke`` (m);
    None once the object is gone (taken out, or removed by a test that makes it slip out)."""
    held, client = world.held, world.client
    if held is None:
        return None
    mass, friction = p.getDynamicsInfo(held.body, -1, physicsClientId=client)[:2]
    pad_friction = p.getDynamicsInfo(world.robot, world.fingers[0], physicsClientId=client)[1]
    squeeze_axis = np.array(p.getMatrixFromQuaternion(world.tcp_pose()[1])).reshape(3, 3)[:, 1]  # tool y
    contacts = [c for c in p.getContactPoints(world.robot, held.body, physicsClientId=client) if c[3] in world.fingers]
    slopes = tuple(math.acos(min(1.0, abs(float(np.dot(c[7], squeeze_axis))))) for c in contacts)
    squeeze = float(sum(c[9] for c in contacts))
    return HoldReport(held.name, mass, friction, pad_friction, held.across, stroke, opening, slopes, squeeze)


def _mm(metres: float) -> str:
    return f"{1000 * metres:.0f} mm"
