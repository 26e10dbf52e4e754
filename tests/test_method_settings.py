"""The method's settings dataclasses (calibration_free) mirror the config sections key for key, defaults included.

calibration_free may not import the configuration, so a caller builds e.g. ``DisSettings(**config.flow.dis
.model_dump())``; this keeps the two from drifting apart.
"""

from __future__ import annotations

import inspect
from dataclasses import asdict

import pytest

from calibration_free.change_detection import CdRgbSettings
from calibration_free.dis_flow import DisSettings
from calibration_free.farneback_flow import FarnebackSettings
from calibration_free.gripper_spots import JawSettings, gripper_spot
from calibration_free.metrics import annotated_poses
from calibration_free.motion_mask import MotionMaskSettings
from calibration_free.postprocess import PostprocessSettings
from calibration_free.raft_flow import RaftSettings
from robot_app.config import Config

DEFAULTS = Config()


@pytest.mark.parametrize(
    ("settings", "section"),
    [
        (DisSettings, DEFAULTS.flow.dis),
        (RaftSettings, DEFAULTS.flow.raft),
        (FarnebackSettings, DEFAULTS.flow.farneback),
        (MotionMaskSettings, DEFAULTS.motion_mask),
        (PostprocessSettings, DEFAULTS.postprocess),
        (CdRgbSettings, DEFAULTS.baselines.cd_rgb),
        (JawSettings, DEFAULTS.gripper_spots),
    ],
)
def test_settings_equal_the_config_defaults(settings: type, section: object) -> None:
    assert asdict(settings()) == section.model_dump()
    assert settings(**section.model_dump()) == settings()


def test_plain_parameters_default_to_the_config() -> None:
    assert inspect.signature(gripper_spot).parameters["min_part_area"].default == DEFAULTS.gripper_spots.min_part_area
    assert inspect.signature(annotated_poses).parameters["fraction"].default == DEFAULTS.metrics.annotated_fraction
