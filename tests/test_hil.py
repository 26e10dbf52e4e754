"""Hardware in the loop: the real FRI, Robotiq and CANopen drivers against their emulators.

The same short session is recorded with ``backend: sim`` and ``backend: hil``; the joint paths at
the recorded frames must agree. A fault in the middle of a hil session stops it with a typed
error and leaves every pose recorded before it intact.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

from drivers.errors import LinkLost
from drivers.fri_protocol import FriQuality
from robot_app.backends import build_devices
from robot_app.config import load_config
from robot_app.planner import Planner
from robot_app.recorder import Recorder, record_session
from robot_app.session import Session
from sim.fri_emulator import FriEmulator

OVERRIDES = ["trajectory.n_points=6", "trajectory.second_pass=false", "recording.poses=3"]
ARM_TOLERANCE = 0.02  # rad; measured 0.005 (the FRI round trip and the emulated arm's tracking)
AXIS_TOLERANCE = 0.03  # m; measured 0.015 (the drive's profile move trails the streamed set-points)


def record(backend: str, out: Path) -> Session:
    config = load_config(None, [*OVERRIDES, f"backend={backend}"])
    record_session(config, "cube", out, lambda plan, seconds: None)
    return Session(out)


def test_hil_and_sim_sessions_follow_the_same_joint_path(tmp_path: Path) -> None:
    simulated, emulated = record("sim", tmp_path / "sim"), record("hil", tmp_path / "hil")
    assert emulated.manifest["backend"] == "hil" and len(emulated.poses) == len(simulated.poses) == 3
    for a, b in zip(simulated.poses, emulated.poses, strict=True):
        for fa, fb in zip(a.frames, b.frames, strict=True):
            difference = np.abs(np.array(fa.joints) - np.array(fb.joints))
            assert difference[1:].max() < ARM_TOLERANCE, (a.key, fa.role, difference)
            assert difference[0] < AXIS_TOLERANCE, (a.key, fa.role, difference)
            assert fa.gripper_status == fb.gripper_status == 2  # the cube is held throughout


def test_a_cut_fri_link_stops_the_session_and_keeps_what_was_recorded(tmp_path: Path) -> None:
    config = load_config(None, [*OVERRIDES, "backend=hil", "recording.poses=6", "trajectory.n_points=8"])
    planner = Planner(config)
    plan = planner.plan(views_per_pass=6)
    out = tmp_path / "cut"
    with build_devices(config) as devices:
        controller = next(d for d in devices.extra if isinstance(d, FriEmulator))
        assert devices.arm.settings.min_quality is FriQuality.BAD  # drivers.fri.hil_min_quality
        recorder = Recorder(config, devices, plan, planner, out)
        recorder.start("cube")
        recorder.prepare()
        recorder.grasp(lambda attempt: devices.world.hand_over("cube"), attempts=1)

        def cut_after_the_first_pose() -> None:
            deadline = time.monotonic() + 120
            while recorder.writer.written < 1 and time.monotonic() < deadline:
                time.sleep(0.01)
            controller.cut_link()

        threading.Thread(target=cut_after_the_first_pose, daemon=True).start()
        with pytest.raises(LinkLost, match="no measurement"):
            recorder.record_pass(0, plan.passes[0])
        recorder.finish()
        assert devices.arm.measurement() is not None  # the last measurement is still readable
        assert devices.arm.statistics().answered > 0
    session = Session(out)
    assert 1 <= len(session.poses) < 6
    for pose in session.poses:
        assert session.image(pose.key, "pose").shape == (414, 736, 3)
