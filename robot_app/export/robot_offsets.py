"""The robot's offsets (robot_app/robot_only/offsets.py) as the report shows them: three columns per pose,
the cells past a warning threshold marked, and one line over the session.

A pose whose robot stands far from where the robot-only session's stood is where the robot prior
may take the robot for the object, or the object for the robot: the columns say which poses to
look at first when the worst poses show the fingers in the object mask.
"""

from __future__ import annotations

import numpy as np

from robot_app.robot_only.offsets import PoseOffset, RobotOffsets

FIGURES = (("arm offset", "mrad"), ("axis offset", "mm"), ("robot disagreement", "%"))  # the columns: name, unit
JOINT, AXIS, DISAGREEMENT = (f"{name} {unit}" for name, unit in FIGURES)
MARK = "⚠"  # after a value past its threshold


def offset_columns(offset: PoseOffset) -> dict[str, float]:
    """The pose's offsets as the page's table shows them (no disagreement at a view without a robot label)."""
    columns = {JOINT: offset.joint_mrad, AXIS: offset.axis_mm}
    return columns if offset.disagreement is None else columns | {DISAGREEMENT: 100 * offset.disagreement}


def past_columns(offset: PoseOffset) -> frozenset[str]:
    """The columns of ``offset_columns`` whose value is past its warning threshold."""
    return frozenset(name for name, past in ((JOINT, offset.joint_past), (AXIS, offset.axis_past)) if past)


def offset_notes(offsets: RobotOffsets) -> list[str]:
    """What the columns mean, for the page's legend, and the session's line."""
    if offsets.missing is not None:
        return [offset_summary(offsets)]
    return [
        f"{JOINT}, {AXIS}: how far the largest arm joint and the linear axis stood at frame t from where the "
        f"robot-only session {offsets.robot_session} stood at the same view; {DISAGREEMENT}: pixels in just one "
        "of the pose's robot mask and that session's robot label (jaws open), per label pixel; "
        f"{MARK} past robot_prior.warn_joint_offset ({1000 * offsets.warn_joint_offset:g} mrad) or "
        f"warn_axis_offset ({1000 * offsets.warn_axis_offset:g} mm): the robot prior may mistake the robot there",
        offset_summary(offsets),
    ]


def offset_summary(offsets: RobotOffsets) -> str:
    """One line over the session: max and median of each figure, how many poses are past a threshold."""
    if offsets.missing is not None:
        return f"robot offsets not measured: {offsets.missing}"
    if not offsets.poses:
        return f"robot offsets: no segmented pose shares a view with the robot-only session {offsets.robot_session}"
    columns = [offset_columns(o) for o in offsets.poses]
    figures = []
    for name, unit in FIGURES:
        if values := [c[f"{name} {unit}"] for c in columns if f"{name} {unit}" in c]:
            figures.append(f"{name} max {max(values):.1f} / median {np.median(values):.1f} {unit}")
    past = sum(o.exceeded for o in offsets.poses)
    limits = f"{1000 * offsets.warn_joint_offset:g} mrad / {1000 * offsets.warn_axis_offset:g} mm"
    return (
        f"robot offsets against {offsets.robot_session}: {', '.join(figures)}; "
        f"{past} of {len(offsets.poses)} poses past {limits}"
    )
