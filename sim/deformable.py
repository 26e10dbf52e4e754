"""A deformable object to hand to the gripper: a cloth, held by a pinch of its top edge.

PyBullet simulates the cloth as a mass-spring soft body, which needs its deformable world
(``SimWorld`` always runs it; rigid bodies move in it bit for bit as in the plain world). A sheet
has no thickness for the jaws to close on, so gOBJ would report nothing held: the cloth is held as
a hand holds a towel, by a small fold of its top edge (the *pinch*, a rigid box the jaws close on),
with the sheet anchored around the pinch and hanging free. Pinch and sheet are both the held
object in the ground truth. The sheet carries a seeded woven pattern, so the flow has texture to
follow on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

DEFORMABLE = ("cloth",)
TEXTURE_SIZE = 256  # px


@dataclass(frozen=True)
class ClothSpec:
    width: float = 0.16  # m, along the held edge
    length: float = 0.12  # m, hanging from it
    cells: int = 12  # grid cells along each side of the sheet
    mass: float = 0.04  # kg
    pinch: float = 0.02  # m, side of the fold between the jaws
    anchor_radius: float = 0.02  # m, nodes of the top edge this close to the pinch are held


@dataclass(frozen=True)
class HeldCloth:
    pinch: int  # body the jaws close on (pinned to the TCP like a rigid object)
    sheet: int  # the soft body


def is_deformable(name: str) -> bool:
    return name in DEFORMABLE


def write_cloth(directory: Path, spec: ClothSpec, rng: np.random.Generator) -> Path:
    """The sheet as an OBJ grid with its material and texture beside it (PyBullet reads files);
    returns the OBJ's path."""
    directory.mkdir(parents=True, exist_ok=True)
    texture = directory / "cloth.png"
    if not cv2.imwrite(str(texture), cv2.cvtColor(woven_pattern(rng), cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {texture}")
    (directory / "cloth.mtl").write_text("newmtl cloth\nKd 1 1 1\nmap_Kd cloth.png\n")
    path = directory / "cloth.obj"
    path.write_text(grid_obj(spec))
    return path


def grid_obj(spec: ClothSpec) -> str:
    """OBJ text of the sheet in its x-z plane: top edge on the x axis centred at 0, laid out toward +z."""
    n = spec.cells + 1
    u, v = (grid.ravel() for grid in np.meshgrid(np.linspace(0.0, 1.0, n), np.linspace(0.0, 1.0, n)))
    lines = ["mtllib cloth.mtl", "o cloth"]
    lines += [f"v {(a - 0.5) * spec.width:.5f} 0 {b * spec.length:.5f}" for a, b in zip(u, v, strict=True)]
    lines += [f"vt {a:.5f} {1 - b:.5f}" for a, b in zip(u, v, strict=True)]
    lines.append("usemtl cloth")
    for row in range(spec.cells):
        for col in range(spec.cells):
            k = row * n + col + 1  # OBJ indices start at 1
            for a, b, c in ((k, k + n, k + 1), (k + 1, k + n, k + n + 1)):
                lines.append(f"f {a}/{a} {b}/{b} {c}/{c}")
    return "\n".join(lines) + "\n"


def woven_pattern(rng: np.random.Generator) -> np.ndarray:
    """A towel-like RGB texture: two seeded colours in a check of stripes, with fine thread noise."""
    size = TEXTURE_SIZE
    colours = rng.uniform(40, 230, (2, 3)).astype(np.float32)
    period = int(rng.integers(16, 40))
    bands = (np.arange(size) // period) % 2
    check = (bands[:, None] ^ bands[None, :]).astype(np.float32)
    image = colours[0] * (1 - check[..., None]) + colours[1] * check[..., None]
    threads = cv2.GaussianBlur(rng.normal(0, 25, (size, size)).astype(np.float32), (0, 0), 1.0)
    return np.clip(image + threads[..., None], 0, 255).astype(np.uint8)


def hold_cloth(
    client: int, mesh: Path, spec: ClothSpec, robot: int, tcp_link: int, pose: tuple, pinch_mass: float
) -> HeldCloth:
    """The pinch at ``pose`` (position, quaternion: the TCP's) and the sheet laid out from it in the
    pose's x-z plane, away from the palm, anchored around the pinch to the TCP link.

    The sheet passes through the robot and the pinch: a soft body squeezed between rigid bodies
    explodes within a second (measured: the jaws are thrown open). The pinch needs a held object's
    mass; a light one lets the jaws sink into it.
    """
    half = [spec.pinch / 2] * 3
    pinch = p.createMultiBody(
        pinch_mass,
        p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client),
        p.createVisualShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client),
        pose[0],
        pose[1],
        physicsClientId=client,
    )
    texture = p.loadTexture(str(mesh.with_suffix(".png")), physicsClientId=client)
    p.changeVisualShape(pinch, -1, textureUniqueId=texture, rgbaColor=[1, 1, 1, 1], physicsClientId=client)
    sheet = p.loadSoftBody(
        str(mesh),
        basePosition=pose[0],
        baseOrientation=pose[1],
        mass=spec.mass,
        useMassSpring=1,
        useBendingSprings=1,
        springElasticStiffness=40.0,
        springDampingStiffness=0.1,
        springDampingAllDirections=1,
        useSelfCollision=0,
        frictionCoeff=0.5,
        useFaceContact=1,
        physicsClientId=client,
    )
    if sheet < 0:
        raise RuntimeError(f"PyBullet could not load the cloth {mesh} as a soft body")
    p.changeVisualShape(sheet, -1, flags=p.VISUAL_SHAPE_DOUBLE_SIDED, physicsClientId=client)
    for body, link in [(pinch, -1), *((robot, j) for j in range(-1, p.getNumJoints(robot, physicsClientId=client)))]:
        p.setCollisionFilterPair(body, sheet, link, -1, 0, physicsClientId=client)
    _anchor(client, sheet, spec, robot, tcp_link, np.asarray(pose[0]))
    return HeldCloth(pinch, sheet)


def _anchor(client: int, sheet: int, spec: ClothSpec, robot: int, tcp_link: int, centre: np.ndarray) -> None:
    nodes = np.asarray(p.getMeshData(sheet, -1, flags=p.MESH_DATA_SIMULATION_MESH, physicsClientId=client)[1])
    near = np.flatnonzero(np.linalg.norm(nodes - centre, axis=1) <= spec.anchor_radius)
    if near.size == 0:
        raise RuntimeError("no cloth node lies at the pinch to hold it by")
    for node in near:
        p.createSoftBodyAnchor(sheet, int(node), robot, tcp_link, physicsClientId=client)
