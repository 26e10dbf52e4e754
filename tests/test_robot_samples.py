"""Robot labels from a robot-only session: where each view moved, then what differs from the still background."""

from __future__ import annotations

import numpy as np
import pytest
from mask_scenes import textured_background

from calibration_free.evaluation.synthetic_scene import Sprite, box_sprite, render, texture
from calibration_free.flow.registry import FlowSettings, create_flow
from calibration_free.masks.gripper_spots import JawSettings
from calibration_free.masks.motion import MotionMaskSettings, motion_mask
from calibration_free.masks.still_background import StillBackgroundSettings
from calibration_free.robot_net.samples import RobotSample, background_labels, robot_sample
from robot_app.robot_only.learning import with_spots

DIS = create_flow(FlowSettings())
ARM, LINK, SPECK = (slice(25, 65), slice(60, 130)), (slice(75, 105), slice(15, 45)), (slice(92, 108), slice(130, 146))


def box(seed: int, height: int, width: int) -> Sprite:
    return box_sprite(texture(height, width, np.random.default_rng(seed)))


def robot_only_frames(
    up: int = 0,
) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """An arm and a speck moving 4 px in both intervals, a link moving only from t to t+1, and the
    open/closed frames of a finger on the arm at t; everything ``up`` px higher (another view)."""
    rng = np.random.default_rng(0)
    background = textured_background(0)
    arm, link, speck, finger = box(1, 40, 70), box(2, 30, 30), box(3, 16, 16), box(4, 20, 10)

    def frame(k: int, finger_x: int | None = None) -> np.ndarray:
        layers = [(arm, (95 + 4 * k, 45 - up)), (link, (30 + 4 * max(k, 0), 90 - up)), (speck, (138 + 4 * k, 100 - up))]
        if finger_x is not None:
            layers.append((finger, (finger_x, 45 - up)))
        return render(background, layers, rng, noise=2.0)[0]

    return (frame(-1), frame(0), frame(1)), (frame(0, 88), frame(0, 94))


def sample(up: int = 0) -> RobotSample:
    triple, jaws = robot_only_frames(up)
    rng = np.random.default_rng(0)
    return robot_sample(f"p0_v{up:04d}", (DIS, DIS), triple, jaws, MotionMaskSettings(), JawSettings(), rng)


def labelled() -> list[RobotSample]:
    """Five views, the robot higher in each, labelled against their still background."""
    return background_labels([sample(up) for up in (-20, -10, 0, 10, 20)], StillBackgroundSettings())


def covered(mask: np.ndarray, region: tuple[slice, slice]) -> float:
    return float(mask[region].mean())


def test_where_a_view_moved_is_the_union_of_the_two_directions() -> None:
    """A link moving in one interval only is in it, though the configured (intersection) mask drops it."""
    moved = sample().robot
    assert covered(moved, ARM) > 0.6 and covered(moved, LINK) > 0.6 and covered(moved, SPECK) > 0.3
    triple, _ = robot_only_frames()
    intersection = motion_mask(triple[1], DIS.pair(*triple), MotionMaskSettings()).mask
    assert covered(intersection, LINK) < 0.2


def test_background_labels_keep_the_link_and_leave_the_wall_and_what_moves_apart() -> None:
    """Against the still background the link that moved in one interval only is robot, and the wall
    the flow's masks bled into is not; nor is the speck, which moves apart from the robot (as a
    person walking past) and touches neither the robot's base, changed in most views, nor the jaws."""
    middle = labelled()[2].robot
    assert covered(middle, ARM) > 0.9 and covered(middle, LINK) > 0.9 and covered(middle, SPECK) == 0.0
    assert covered(sample().robot, SPECK) > 0.3  # the flow saw it move
    wall = np.ones_like(middle)
    for region in (ARM, LINK, SPECK):
        wall[region] = False
    assert middle[wall].mean() < 0.01 < sample().robot[wall].mean()


def test_a_view_has_no_closed_jaw_label_before_the_background_gives_it_one() -> None:
    with pytest.raises(ValueError, match="p0_v0000: no labelled closed-jaw frame"):
        sample().with_closed_jaws()  # a still frame has no flow label


def test_background_labels_label_the_closed_jaw_frame_too() -> None:
    views = labelled()
    closed = views[2].with_closed_jaws()
    assert np.array_equal(closed.image, robot_only_frames(0)[1][1]) and closed.spot == views[2].spot
    assert covered(closed.robot, ARM) > 0.9 and covered(closed.robot, LINK) > 0.9
    assert closed.closed_image is None and closed.closed_robot is None


def test_a_view_whose_jaws_did_not_move_keeps_its_label_without_a_spot() -> None:
    """Jaws seen end-on show no motion: the view's robot label stays (the robot prior needs it), its
    spot is None, and training takes only the views with a spot."""
    triple, (open_jaws, _) = robot_only_frames()
    end_on = robot_sample(
        "p0_v0001",
        (DIS, DIS),
        triple,
        (open_jaws, open_jaws),
        MotionMaskSettings(),
        JawSettings(),
        np.random.default_rng(0),
    )
    assert end_on.spot is None and covered(end_on.robot, ARM) > 0.6 and covered(end_on.robot, LINK) > 0.6
    assert [s.key for s in with_spots([end_on, sample()])] == ["p0_v0000"]
