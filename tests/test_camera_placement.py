"""A loosely placed camera: the placement turned toward its direction, and the refusal that names one that passes."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from robot_app.cli import main
from robot_app.config import Config, load_config, updated
from robot_app.planning.alternative import refusal_advice
from robot_app.planning.placement import Placement, direction_at
from robot_app.planning.planner import Planner, views_from_config

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config.yaml"
REFUSED = "[0.5,0,-0.87]"  # a camera 60 degrees below: too steep for the arm to keep 95 % of the views
SMALL = "trajectory.n_points=40"
ADVICE = re.compile(r"a camera toward (\[[-0-9.,]+\]) would pass .*--set trajectory\.camera_direction=\1")


def config_with(changes: dict) -> Config:
    return updated(load_config(CONFIG), changes)


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"trajectory": {"ellipse": {"center": [0.55, 0.1, 0.2]}}},
        {"robot": {"name": "panda"}, "motion": {"max_acceleration": [3.0] * 7, "max_jerk": [15.0] * 7}},
    ],
    ids=["default", "low ellipse", "panda"],
)
def test_the_default_direction_plans_the_configured_placement(changes: dict) -> None:
    config = config_with(changes)
    planner = Planner(config)
    e = config.trajectory.ellipse
    configured = Placement(np.array(e.center), np.array(e.axis_u), np.array(e.axis_v), planner.robot.rest)
    assert np.array_equal(planner.placement.center, configured.center)
    assert np.array_equal(planner.placement.rest, planner.robot.rest)
    expected = views_from_config(config, configured)
    assert np.array_equal(planner.views.positions, expected.positions)
    assert np.array_equal(planner.views.rotations, expected.rotations)


@pytest.mark.parametrize("azimuth, elevation", [(-45, -25), (45, -25), (-45, 25), (45, 25)])
def test_a_corner_direction_keeps_95_percent_of_the_views(azimuth: float, elevation: float) -> None:
    direction = direction_at(np.radians(azimuth), np.radians(elevation)).tolist()
    config = config_with({"trajectory": {"camera_direction": direction}})
    plan = Planner(config).plan()
    assert plan.n_views == 2 * config.trajectory.n_points
    assert 1.0 - plan.rejected_fraction() >= 0.95, [r.reason for r in plan.rejected]
    plan.check_executable(config.planner.max_unreachable_fraction)


def test_a_camera_turned_sideways_turns_the_ellipse_and_the_rest_posture_with_it() -> None:
    config = config_with({"trajectory": {"camera_direction": direction_at(np.radians(40), 0.0).tolist()}})
    planner = Planner(config)
    straight = Planner(load_config(CONFIG))
    center, configured = planner.placement.center, straight.placement.center
    assert np.degrees(np.arctan2(center[1], center[0])) == pytest.approx(40.0)
    assert center[2] == pytest.approx(configured[2])
    assert np.dot(np.cross(planner.placement.axis_u, planner.placement.axis_v), direction_at(np.radians(40), 0.0)) == (
        pytest.approx(1.0)
    )
    turned = planner.placement.rest - straight.placement.rest
    assert turned[1] == pytest.approx(np.radians(40)) and np.count_nonzero(turned) == 1


def test_a_refused_direction_is_answered_with_one_that_plans(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["plan", "--config", str(CONFIG), "--set", SMALL, "--set", f"trajectory.camera_direction={REFUSED}"])
    err = capsys.readouterr().err
    assert code == 2 and "views cannot be reached" in err
    found = ADVICE.search(err)
    assert found is not None, err
    assert found.group(1) != REFUSED
    config = load_config(CONFIG, [SMALL, f"trajectory.camera_direction={found.group(1)}"])
    Planner(config).plan().check_executable(config.planner.max_unreachable_fraction)


def test_a_moving_command_refuses_before_moving_and_names_a_direction_for_its_views(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "session"
    direction = f"trajectory.camera_direction={REFUSED}"
    code = main(
        ["record", "--config", str(CONFIG), "--out", str(out), "--poses", "10", "--set", SMALL, "--set", direction]
    )
    err = capsys.readouterr().err
    assert code == 2 and "views cannot be reached" in err and not out.exists()
    found = ADVICE.search(err)
    assert found is not None, err
    config = load_config(CONFIG, [SMALL, f"trajectory.camera_direction={found.group(1)}"])
    Planner(config).plan(views_per_pass=10).check_executable(config.planner.max_unreachable_fraction)


def test_a_refusal_says_when_no_direction_nearby_passes() -> None:
    # an ellipse far wider than the arm's reach: no camera direction can save it
    config = config_with(
        {
            "trajectory": {"n_points": 6, "second_pass": False, "ellipse": {"semi_axes": [0.9, 0.9], "n_points": 4}},
            "ik": {"restarts": 0, "max_iterations": 20},
        }
    )
    assert refusal_advice(config) == (
        "no camera direction within 45 degrees of [1.0, 0.0, 0.0] keeps 95.0% of the views: move "
        "trajectory.ellipse.center or the table"
    )
