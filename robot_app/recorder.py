"""Recording a session: run the plan and store, per view, the frames the method needs.

Object sessions store the flow triple (frames t-1, t, t+1, ``recording.frame_gap`` camera frames
apart) of every view. Robot-only sessions (no object) store the same triples, then visit every
view again, stopping there, and store the still arm with the jaws open and closed (the gripper
spots). Each frame is stored with the joint, axis and gripper state at its timestamp.
"""

from __future__ import annotations

import datetime
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from drivers.camera import Frame
from robot_app.backends import Devices
from robot_app.config import Config
from robot_app.executor import MotionExecutor
from robot_app.joint_trajectory import Limits
from robot_app.motion_plan import MotionPlan, PlannedPass, PlannedView
from robot_app.session import FORMAT, ROLES_TRIPLE, FrameRecord, PoseRecord, SessionError, pose_key, write_json_atomic
from robot_app.session_writer import SessionWriter
from robot_app.state_history import StateHistory

log = logging.getLogger(__name__)


class GraspError(RuntimeError):
    """The gripper holds no object after closing on it."""


@dataclass
class _Wanted:
    time: float  # s in the pass's trajectory
    view: PlannedView
    role: str


class Recorder:
    def __init__(self, config: Config, devices: Devices, plan: MotionPlan, limits: Limits, out: Path) -> None:
        self.config, self.devices, self.plan, self.limits, self.out = config, devices, plan, limits, out
        self.executor = MotionExecutor(
            devices.arm, devices.axis, devices.clock, devices.control_period, plan.joint_names
        )
        self.history = StateHistory()
        self.writer: SessionWriter | None = None
        self.gap_s = config.recording.frame_gap / config.camera.fps

    def start(self, object_name: str | None) -> None:
        """Create the session directory (refusing a non-empty one) with its manifest and plan."""
        if self.out.exists() and any(self.out.iterdir()):
            raise SessionError(f"{self.out}: exists and is not empty; choose a new --out directory")
        self.out.mkdir(parents=True, exist_ok=True)
        self.plan.save(self.out / "plan.json")
        write_json_atomic(self.out / "manifest.json", self._manifest(object_name))
        self.writer = SessionWriter(self.out)

    def _manifest(self, object_name: str | None) -> dict:
        c = self.config
        return {
            "format": FORMAT,
            "kind": "object" if object_name else "robot_only",
            "object": object_name,
            "backend": c.backend,
            "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "camera": {"width": c.camera.width, "height": c.camera.height, "fps": c.camera.fps},
            "frame_gap": c.recording.frame_gap,
            "joint_names": self.plan.joint_names,
            "ground_truth": self.devices.world is not None,
            "config": c.model_dump(mode="json"),
        }

    def prepare(self, object_name: str | None, hand_over: Callable[[], None]) -> None:
        """Enable, home and activate; open the jaws; with an object, have it handed over and grip it."""
        d, g = self.devices, self.config.gripper
        d.enable()
        if d.axis is not None:
            d.axis.home()
        d.gripper.activate()
        self.executor.move_to(self.plan.passes[0].trajectory.positions[0], self.limits)
        d.gripper.open(g.speed, g.force)
        d.gripper.wait(5.0)
        if object_name is None:
            return
        hand_over()
        d.gripper.close(g.speed, g.force)
        state = d.gripper.wait(5.0)
        if not state.holding:
            raise GraspError(
                f"no object held after closing (jaws at {1000 * state.opening:.1f} mm, {state.object_status.name})"
            )

    def record_pass(self, index: int, planned: PlannedPass) -> None:
        """Follow one pass without stopping and store every view's flow triple."""
        self.executor.move_to(planned.trajectory.positions[0], self.limits)
        wanted = sorted(
            (
                _Wanted(v.time + k * self.gap_s, v, role)
                for v in planned.views
                for k, role in zip((-1, 0, 1), ROLES_TRIPLE, strict=True)
            ),
            key=lambda w: w.time,
        )
        pending: dict[int, dict[str, tuple[Frame, FrameRecord]]] = {}
        bar = tqdm(total=len(planned.views), desc=f"pass {index + 1}/{len(self.plan.passes)}", unit="view")

        def tick(t: float) -> None:
            self.history.add(*self._reading())
            while wanted and wanted[0].time <= t:
                w = wanted.pop(0)
                frames = pending.setdefault(w.view.index, {})
                frames[w.role] = self._grab(w.role)
                if len(frames) == len(ROLES_TRIPLE):
                    self._store(index, w.view, pending.pop(w.view.index))
                    bar.update()
                    bar.set_postfix(view=w.view.view_index)

        try:
            self.executor.follow(planned.trajectory, on_tick=tick)
        finally:
            bar.close()
        if pending:
            raise SessionError(f"pass {index + 1}: {len(pending)} views ended without all their frames")

    def record_gripper_spots(self, index: int, planned: PlannedPass) -> None:
        """Visit each view at rest and store the still arm with the jaws open, then closed."""
        g = self.config.gripper
        gripper = self.devices.gripper
        for view in tqdm(planned.views, desc=f"gripper spots {index + 1}/{len(self.plan.passes)}", unit="view"):
            self.executor.move_to(np.array(view.q), self.limits)
            opened = self._grab_still("jaws_open")
            gripper.go_to(self.config.recording.jaw_closed_opening, g.speed, g.force)
            gripper.wait(5.0)
            closed = self._grab_still("jaws_closed")
            self._store(index, view, {"jaws_open": opened, "jaws_closed": closed}, suffix="_jaws")
            gripper.open(g.speed, g.force)
            gripper.wait(5.0)

    def finish(self) -> None:
        if self.writer is not None:
            self.writer.close()

    def _reading(self) -> tuple[int, np.ndarray]:
        q = self.executor.current()
        return self.devices.arm.read_state().timestamp_ns, q

    def _grab(self, role: str) -> tuple[Frame, FrameRecord]:
        frame = self.devices.camera.latest(self.config.recording.max_frame_age)
        gripper = self.devices.gripper.read_state()
        joints = self.history.at(frame.timestamp_ns)
        record = FrameRecord(
            role=role,
            frame_index=frame.index,
            timestamp_ns=frame.timestamp_ns,
            joints=[float(x) for x in joints],
            gripper_opening=float(gripper.opening),
            gripper_status=int(gripper.object_status),
        )
        return frame, record

    def _grab_still(self, role: str) -> tuple[Frame, FrameRecord]:
        """A frame captured after the arm came to rest: wait one frame period for a fresh one."""
        clock = self.devices.clock
        clock.sleep_until(clock.now_ns() + round(1e9 / self.config.camera.fps))
        self.history.add(*self._reading())
        return self._grab(role)

    def _store(
        self, index: int, view: PlannedView, frames: dict[str, tuple[Frame, FrameRecord]], suffix: str = ""
    ) -> None:
        assert self.writer is not None
        record = PoseRecord(
            key=pose_key(index, view.view_index) + suffix,
            pass_index=index,
            view_index=view.view_index,
            index=view.index,
            time=view.time,
            frames=[r for _, r in frames.values()],
        )
        images = {role: f.image for role, (f, _) in frames.items()}
        labels = {role: f.labels for role, (f, _) in frames.items() if f.labels is not None}
        self.writer.add(record, images, labels or None)


def record_session(
    config: Config, object_name: str | None, out: Path, report_plan: Callable[[MotionPlan, float], None]
) -> None:
    """Plan, connect the configured backend, and record a whole session into ``out``."""
    from robot_app.backends import build_devices
    from robot_app.planner import Planner

    planner = Planner(config)
    plan = planner.plan(views_per_pass=config.recording.poses)
    plan.check_executable(config.planner.max_unreachable_fraction)
    report_plan(plan, sum(planner.stage_seconds.values()))
    with build_devices(config) as devices:
        recorder = Recorder(config, devices, plan, planner.limits, out)
        recorder.start(object_name)
        try:
            recorder.prepare(object_name, lambda: hand_over(devices, object_name))
            for index, planned in enumerate(plan.passes):
                recorder.record_pass(index, planned)
                if object_name is None:
                    recorder.record_gripper_spots(index, planned)
        finally:
            recorder.finish()


def hand_over(devices: Devices, object_name: str | None) -> None:
    """In simulation the object appears between the jaws; on hardware the operator holds it there."""
    if devices.world is not None:
        devices.world.hand_over(object_name)
    else:
        input(f"Hold the {object_name} between the open jaws and press Enter; the gripper will close. ")
