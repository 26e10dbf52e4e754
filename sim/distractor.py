"""A person walking to and fro behind the robot: the motion in a real cell's background.

Optical flow sees every moving thing, not only the robot and the object; on a real cell people
pass behind the arm while it records. The distractor is a body of a few primitives (legs, torso,
arms, head) that walks along y at a fixed distance behind the robot base, turning at either end of
its walk and swinging its legs and arms as it goes. Where it is follows from simulated time alone
(``place``, called before every render), so a frame at a given time shows it at one place, in a
resumed session and in the hil render server's mirror world alike. It is visual only (no
collision shape), so it touches nothing and the physics is bit for bit that of a cell without it;
the label image shows it as background.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

STRIDE = 1.4  # m walked per full cycle of the legs (two steps)
LEG_SWING = 0.35  # rad, the legs' amplitude about the hips
ARM_SWING = 0.25  # rad, the arms', against the legs
HIP_HEIGHT, HIP_SIDE, LEG_LENGTH, LEG_RADIUS = 0.85, 0.09, 0.85, 0.065  # m
SHOULDER_HEIGHT, SHOULDER_SIDE, ARM_LENGTH, ARM_RADIUS = 1.38, 0.17, 0.62, 0.035  # m
TORSO_HALF = (0.11, 0.13, 0.29)  # m, half its depth (along its walk), width, height
HEAD_RADIUS = 0.11  # m; the top of the head stands 1.70 m above the floor
HALF_WIDTH = SHOULDER_SIDE + ARM_RADIUS  # m, half the body across its walk (along x, behind the robot)
SHIRT, TROUSERS, SKIN = (0.20, 0.35, 0.60), (0.15, 0.15, 0.18), (0.85, 0.65, 0.52)  # RGB 0..1


@dataclass(frozen=True)
class Walk:
    speed: float  # m/s along y
    distance: float  # m behind the robot base: it walks along x = -distance
    span: float  # m, it walks y from -span to +span and back, starting at -span at time 0


def walked(walk: Walk, time_s: float) -> tuple[float, float]:
    """Its y (m) and heading (+1 toward +y, -1 back) at ``time_s``: to and fro at constant speed."""
    along = (walk.speed * time_s) % (4 * walk.span)
    if along < 2 * walk.span:
        return -walk.span + along, 1.0
    return 3 * walk.span - along, -1.0


class Distractor:
    """The person's bodies in one client: a trunk (torso and head) and a leg and an arm on each side."""

    def __init__(self, client: int, walk: Walk, floor_height: float) -> None:
        self.client = client
        self.walk = walk
        self.floor_height = floor_height
        self.trunk = self._trunk()
        self.limbs = [  # (body, pivot in the person's frame, swing per gait phase)
            (self._limb(LEG_LENGTH, LEG_RADIUS, TROUSERS), (0.0, side * HIP_SIDE, HIP_HEIGHT), side * LEG_SWING)
            for side in (1.0, -1.0)
        ] + [
            (self._limb(ARM_LENGTH, ARM_RADIUS, SHIRT), (0.0, side * SHOULDER_SIDE, SHOULDER_HEIGHT), -side * ARM_SWING)
            for side in (1.0, -1.0)
        ]

    @property
    def bodies(self) -> tuple[int, ...]:
        return (self.trunk, *(body for body, _, _ in self.limbs))

    def place(self, time_s: float) -> None:
        """Put the person where it is at simulated ``time_s``: on its walk, facing its way, limbs swung."""
        y, heading = walked(self.walk, time_s)
        origin = [-self.walk.distance, y, self.floor_height]
        facing = p.getQuaternionFromEuler([0.0, 0.0, heading * np.pi / 2])
        phase = np.sin(2 * np.pi * self.walk.speed * time_s / STRIDE)
        p.resetBasePositionAndOrientation(self.trunk, origin, facing, physicsClientId=self.client)
        for body, pivot, swing in self.limbs:
            at, _ = p.multiplyTransforms(origin, facing, pivot, [0, 0, 0, 1])
            swung = p.getQuaternionFromEuler([0.0, swing * phase, 0.0])
            _, turned = p.multiplyTransforms([0, 0, 0], facing, [0, 0, 0], swung)
            p.resetBasePositionAndOrientation(body, at, turned, physicsClientId=self.client)

    def _trunk(self) -> int:
        """Torso and head, one visual-only body whose frame stands on the floor between the feet."""
        torso_z = HIP_HEIGHT + TORSO_HALF[2]
        visual = p.createVisualShapeArray(
            shapeTypes=[p.GEOM_BOX, p.GEOM_SPHERE],
            halfExtents=[list(TORSO_HALF), [0.0, 0.0, 0.0]],
            radii=[0.0, HEAD_RADIUS],
            rgbaColors=[[*SHIRT, 1.0], [*SKIN, 1.0]],
            visualFramePositions=[[0.0, 0.0, torso_z], [0.0, 0.0, torso_z + TORSO_HALF[2] + 0.05 + HEAD_RADIUS]],
            physicsClientId=self.client,
        )
        return p.createMultiBody(0.0, -1, visual, [0.0, 0.0, self.floor_height], physicsClientId=self.client)

    def _limb(self, length: float, radius: float, color: tuple[float, float, float]) -> int:
        """A capsule hanging from its pivot (the body's frame), visual only."""
        visual = p.createVisualShape(
            p.GEOM_CAPSULE,
            radius=radius,
            length=length - 2 * radius,
            rgbaColor=[*color, 1.0],
            visualFramePosition=[0.0, 0.0, -length / 2],
            physicsClientId=self.client,
        )
        return p.createMultiBody(0.0, -1, visual, [0.0, 0.0, self.floor_height], physicsClientId=self.client)
