"""The shift that lays a reference frame's robot onto a frame where the robot stands a little elsewhere."""

from __future__ import annotations

import numpy as np
import pytest

from calibration_free.image_checks import ImageFormatError
from calibration_free.masks.alignment import best_shift, changed_near, shifted
from calibration_free.masks.still_background import changed
from tests.robot_scene import SIZE, robot_region, robot_view, textured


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


def test_within_the_tolerance_an_edge_a_pixel_off_is_unchanged_and_what_is_not_robot_changed() -> None:
    """The robot a pixel right of its reference, a dark bar on its arm (a sharp edge, as a finger pad's):
    pixel by pixel the bar's edges differ, within 1 px they match. Where the label's robot left, the wall
    shows, and a patch of other texture covers the gripper block: both still differ; past the label,
    everything does."""
    reference, frame = robot_view((0, 0), 2), robot_view((0, 1), 1)
    reference[100:200, 350:356] = 30
    frame[100:200, 351:357] = 30
    held = np.zeros(SIZE, bool)
    held[280:320, 370:410] = True
    frame[held] = textured(9)[held]
    bar_edges = np.zeros(SIZE, bool)
    bar_edges[100:200, [350, 356]] = True
    label = robot_region()
    assert changed(frame, reference, 20.0)[bar_edges].all()
    near = changed_near(frame, reference, label, 20.0, 1.0)
    assert not near[bar_edges].any() and near[label & robot_region((0, 1)) & ~held].mean() < 0.01
    assert near[label & ~robot_region((0, 1))].mean() > 0.8  # the wall where the robot stood
    assert near[282:318, 372:408].mean() > 0.9
    in_place = changed_near(frame, reference, label, 20.0, 0.0)
    assert np.array_equal(in_place[label], changed(frame, reference, 20.0)[label]) and in_place[~label].all()


def test_frames_of_other_sizes_are_refused() -> None:
    frame = robot_view((0, 0), 1)
    with pytest.raises(ImageFormatError, match="reference frame"):
        best_shift(frame, frame[:-2], robot_region(), 8.0)
    with pytest.raises(ImageFormatError, match="region to align"):
        best_shift(frame, frame, robot_region()[:-2], 8.0)
    with pytest.raises(ImageFormatError, match="reference frame"):
        changed_near(frame, frame[:-2], robot_region(), 20.0, 1.0)
    with pytest.raises(ImageFormatError, match="region to compare"):
        changed_near(frame, frame, robot_region()[:-2], 20.0, 1.0)
