"""Objects to hand to the gripper: pybullet_data models by name, or any URDF or mesh by path.

Names: the household models below, and ``random_000`` .. ``random_999`` for pybullet_data's
random_urdfs; ``pybullet_data/PATH`` for any URDF or mesh shipped with pybullet_data (e.g.
``pybullet_data/bunny.obj``), wherever it is installed. Every object is scaled to fit the 85 mm
gripper when loaded (see SimWorld). The deformable ``cloth`` is not a file but built when handed
over (sim/deformable.py).
"""

from __future__ import annotations

from pathlib import Path

import pybullet_data

DATA = Path(pybullet_data.getDataPath())
NAMED = {
    "mug": "objects/mug.urdf",
    "duck": "duck_vhacd.urdf",
    "teddy": "teddy_vhacd.urdf",
    "lego": "lego/lego.urdf",
    "jenga": "jenga/jenga.urdf",
    "soccerball": "soccerball.urdf",
    "cube": "cube_small.urdf",
    "sphere": "sphere_small.urdf",
    "torus": "torus/torus_textured.obj",
}
MESH_SUFFIXES = (".obj", ".stl")
PREFIX = "pybullet_data/"


class UnknownObject(ValueError):
    """The name is neither a known model nor an existing URDF or mesh file."""


def resolve_object(name: str) -> Path:
    """The URDF or mesh file behind an object name or path."""
    if name in NAMED:
        return DATA / NAMED[name]
    if name.startswith("random_"):
        number = name.removeprefix("random_")
        path = DATA / "random_urdfs" / number / f"{number}.urdf"
        if number.isdigit() and len(number) == 3 and path.is_file():
            return path
        raise UnknownObject(f"object {name!r}: random objects are random_000 .. random_999")
    path = DATA / name.removeprefix(PREFIX) if name.startswith(PREFIX) else Path(name)
    if path.is_file() and path.suffix.lower() in (".urdf", *MESH_SUFFIXES):
        return path
    known = ", ".join(sorted(NAMED))
    raise UnknownObject(
        f"object {name!r}: not a known model ({known}, random_NNN) nor a .urdf/.obj/.stl file "
        f"(pybullet_data/PATH: one in {DATA})"
    )
