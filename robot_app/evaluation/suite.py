"""A scene suite: simulated cells set up differently, each with its own objects, split into the
cells tuned on and the cells only tested on.

One setting of the method chosen in one cell says little about the next cell; a suite holds the
cells a new installation may look like (camera placement, walls, light, noise, clutter, a person
passing) so that a setting is chosen on the tune part and judged on the test part. A suite is a
YAML file: the shipped ones live beside this module (``robot_app/evaluation/suites/NAME.yaml``),
any other is given by path. Each cell is the configuration with the cell's ``set`` lines applied,
in the syntax of ``--set``::

    about: what the suite is for
    cells:
      side_high:
        split: test                      # tune | test
        about: camera 30 deg to the side and higher
        objects: [teddy, pybullet_data/bunny.obj]
        set: ["sim.camera.position=[1.0, 0.6, 0.8]", "trajectory.camera_direction=[0.87, 0.5, 0.3]"]
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import yaml
from pydantic import Field, ValidationError

from calibration_free.settings import Settings
from robot_app.config import Config, ConfigError, TestObjects, load_config

SUITES = Path(__file__).with_name("suites")
Split = Literal["tune", "test"]


class SuiteError(ValueError):
    """The suite cannot be read or one of its cells is not a valid configuration; says which and where."""


class Cell(Settings):
    split: Split = Field(description="tune (settings are chosen here) | test (only measured)")
    about: str = Field("", description="how the cell differs from the default one")
    objects: TestObjects = Field(min_length=1, description="objects captured in this cell (names or paths)")
    set: list[str] = Field(default_factory=list, description="dotted.key=value lines, as --set, that make the cell")


class Suite(Settings):
    about: str = Field("", description="what the suite is for")
    set: list[str] = Field(default_factory=list, description="dotted.key=value lines every cell starts from")
    cells: dict[str, Cell] = Field(min_length=1, description="the cells by name")


def suite_path(name: str) -> Path:
    """The suite file behind ``name``: a shipped suite's name, or a path to a YAML file."""
    shipped = SUITES / f"{name}.yaml"
    if shipped.is_file():
        return shipped
    path = Path(name)
    if path.is_file():
        return path
    known = ", ".join(sorted(p.stem for p in SUITES.glob("*.yaml")))
    raise SuiteError(f"suite {name!r}: neither a shipped suite ({known}) nor a YAML file")


def load_suite(name: str) -> Suite:
    path = suite_path(name)
    try:
        return Suite.model_validate(yaml.safe_load(path.read_text()))
    except yaml.YAMLError as exc:
        raise SuiteError(f"{path}: not valid YAML: {exc}") from None
    except ValidationError as exc:
        where = "; ".join(f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in exc.errors())
        raise SuiteError(f"{path}: {where}") from None


def cell_config(config: Config, suite: Suite, name: str) -> Config:
    """``config`` with the suite's lines, then the cell's, applied and validated: a wrong key or value names
    the cell."""
    try:
        return load_config(overrides=[*suite.set, *suite.cells[name].set], base=config.model_dump())
    except ConfigError as exc:
        raise SuiteError(f"cell {name}: {exc}") from None


def selected(suite: Suite, names: list[str] | None) -> dict[str, Cell]:
    """The suite's cells, or only ``names`` of them (an unknown name is an error listing the cells)."""
    if names is None:
        return dict(suite.cells)
    unknown = [n for n in names if n not in suite.cells]
    if unknown:
        raise SuiteError(f"no cell {', '.join(unknown)} in the suite (cells: {', '.join(suite.cells)})")
    return {n: suite.cells[n] for n in names}
