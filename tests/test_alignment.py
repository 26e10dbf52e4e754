"""The shift that lays a reference frame's robot onto a frame where the robot stands a little elsewhere."""

from __future__ import annotations

import numpy as np
import pytest

from calibration_free.image_checks import ImageFormatError
from calibration_free.masks.alignment import best_shift, shifted
from tests.robot_scene import SIZE, robot_region, robot_view


@pytest.mark.parametrize("shift", [(0, 0), (3, -4), (-5, 2), (1, 7)])
def test_the_robot_is_found_where_it_moved(shift) -> None:
    found = best_shift(robot_view(shift, 1), robot_view((0, 0), 2), robot_region(), 8.0)
    assert found == shift


def test_the_search_stays_within_its_reach() -> None:
    found = best_shift(robot_view((0, 9), 1), robot_view((0, 0), 2), robot_region(), 4.0)
    assert max(abs(found[0]), abs(found[1])) <= 4 and found != (0, 0)
    assert best_shift(robot_view((3, 3), 1), robot_view((0, 0), 2), robot_region(), 0.0) == (0, 0)
    assert best_shift(robot_view((3, 3), 1), robot_view((0, 0), 2), np.zeros(SIZE, bool), 8.0) == (0, 0)


def test_a_shifted_mask_moves_whole_and_stays_a_mask() -> None:
    """The arm hangs from the top border: what comes in there continues it (3 rows of the 60 px arm)."""
    moved = shifted(robot_region(), (3, -4))
    assert moved.dtype == bool and moved.sum() == robot_region().sum() + 3 * 60
    assert moved[243:323, 296:416].all() and not moved[243:323, 416].any() and not moved[242, 296]


def test_frames_of_other_sizes_are_refused() -> None:
    frame = robot_view((0, 0), 1)
    with pytest.raises(ImageFormatError, match="reference frame"):
        best_shift(frame, frame[:-2], robot_region(), 8.0)
    with pytest.raises(ImageFormatError, match="region to align"):
        best_shift(frame, frame, robot_region()[:-2], 8.0)
