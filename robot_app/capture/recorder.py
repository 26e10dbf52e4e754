"""Recording a session: run the plan and store, per view, the frames the method needs.

Object sessions store the flow triple (frames t-1, t, t+1, ``recording.frame_gap`` camera frames
apart) of every view. Robot-only sessions (no object) store the same triples, then visit every
view again, stopping there, and store the still arm with the jaws open and closed (the gripper
spots). Each frame is stored with the joint, axis and gripper state at its timestamp. Every
move between passes is planned and collision-checked like the passes themselves.

On the real cell the first motion waits for the operator's confirmation (``first_motion``). The
session keeps its log (``logs.SessionLog``) and, per run, how the devices' links did
(``session_runs``); after a stop, ``stop_report`` says what really happened.
"""

from __future__ import annotations

import datetime
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm import tqdm

from drivers.camera import Frame
from drivers.errors import DeviceError
from drivers.gripper import GripperState
from robot_app.capture.frame_rate_monitor import FrameRateMonitor
from robot_app.capture.state_history import StateHistory
from robot_app.config import Config
from robot_app.execution.devices import Devices
from robot_app.execution.executor import MotionExecutor
from robot_app.execution.first_motion import Confirm, MotionDeclined, first_motion_summary
from robot_app.logs import SessionLog
from robot_app.planning.motion_plan import MotionPlan, PlannedPass, PlannedView
from robot_app.planning.planner import Planner
from robot_app.session.atomic import write_json_atomic
from robot_app.session.errors import SessionError
from robot_app.session.origin import origin
from robot_app.session.runs import CameraRate, RunRecord, append_run
from robot_app.session.store import (
    FORMAT,
    ROLES_TRIPLE,
    FrameRecord,
    PoseRecord,
    Session,
    pose_key,
)
from robot_app.session.writer import SessionWriter

if TYPE_CHECKING:
    from robot_app.live_view.live_view import LiveView
    from robot_app.live_view.session_view import SessionView

log = logging.getLogger(__name__)

Watch = Callable[[float], None]  # called every cycle of a pass with the trajectory time; may raise to stop it


class GraspError(RuntimeError):
    """The gripper holds no object after closing on it."""


class RecordingInterrupted(RuntimeError):
    """Ctrl-C or SIGTERM stopped the recording; the message says what the robot and the gripper did."""


@dataclass
class _Wanted:
    time: float  # s in the pass's trajectory
    view: PlannedView
    role: str


class Recorder:
    def __init__(
        self,
        config: Config,
        devices: Devices,
        plan: MotionPlan,
        planner: Planner,
        out: Path,
        session_log: SessionLog | None = None,
        view: LiveView | None = None,
    ) -> None:
        """``session_log``: the log that goes into the session's folder once it exists (``start``/``resume``);
        ``view``: the live view that is shown each stored pose."""
        self.config, self.devices, self.plan, self.planner, self.out = config, devices, plan, planner, out
        self.session_log = session_log
        self.view = view
        self.session_view: SessionView | None = None
        self.executor = MotionExecutor(
            devices.arm, devices.axis, devices.clock, devices.control_period, plan.joint_names
        )
        self.history = StateHistory()
        self.writer: SessionWriter | None = None
        self.gap_s = config.recording.frame_gap / config.camera.fps
        self.frames = FrameRateMonitor(config.camera.fps)
        self._started = _now()

    def confirm_first_motion(self, confirm: Confirm | None) -> None:
        """Show what the preparation will move and go on only if ``confirm`` says yes; nothing is enabled yet.

        On ``backend: hardware`` a confirmation is required (a script passes one that answers yes);
        a refusal raises ``MotionDeclined`` with every device still disabled.
        """
        if confirm is None:
            if self.config.backend == "hardware":
                raise SessionError("on the real cell the first motion needs the operator's confirmation")
            return
        if not confirm(first_motion_summary(self.config, self.devices, self.executor, self.plan, self.planner)):
            raise MotionDeclined("cancelled before the first motion: nothing was enabled and nothing moved")

    def start(self, object_name: str | None, unattended: bool = True) -> None:
        """Create the session directory with its manifest, plan and log. A non-empty directory is refused,
        except a session of the same object that recorded nothing (a failed hand-over): this one takes it over."""
        if self.out.exists() and any(self.out.iterdir()):
            if not _took_nothing(self.out, object_name):
                raise SessionError(f"{self.out}: exists and is not empty; choose a new --out directory")
            log.info("%s recorded no pose: this capture takes it over", self.out)
        self._light(object_name)
        self.out.mkdir(parents=True, exist_ok=True)
        self.plan.save(self.out / "plan.json")
        write_json_atomic(self.out / "manifest.json", self._manifest(object_name, unattended))
        self._open(f"session started ({object_name or 'robot only'}, backend {self.config.backend})")

    def resume(self, object_name: str) -> None:
        """Append to the session already in ``out`` (checked by the caller): poses go on where it stopped."""
        self._light(object_name)
        self._open(f"session resumed ({object_name}, backend {self.config.backend})")

    def _open(self, what: str) -> None:
        if self.session_log is not None:
            self.session_log.write_to(self.out)
        log.info("%s in %s", what, self.out)
        self.writer = SessionWriter(self.out)
        if self.view is not None:
            self.session_view = self.view.session(self.out, self.plan, self.devices.arm)

    def _light(self, object_name: str | None) -> None:
        """In simulation, the room's light of this session (the same again when it is resumed)."""
        if self.devices.world is not None:
            subject = object_name or "robot only"
            self.devices.world.light_session(self.config.seed, subject, self.config.sim.sensor.illumination_change)

    def _manifest(self, object_name: str | None, unattended: bool) -> dict[str, Any]:
        c = self.config
        return {
            "format": FORMAT,
            "kind": "object" if object_name else "robot_only",
            "object": object_name,
            "backend": c.backend,
            "created": _now(),
            "camera": camera_settings(c),
            "frame_gap": c.recording.frame_gap,
            "joint_names": self.plan.joint_names,
            "ground_truth": self.devices.world is not None,
            "config": c.model_dump(mode="json"),
            "origin": origin(unattended),
        }

    def prepare(self, take_out: Callable[[], None] | None = None) -> None:
        """Enable, home and activate, go to the first view's start, open the jaws.

        Jaws that hold something already (a session resumed after a stop: the object was kept
        gripped) open only once ``take_out`` returned, a person holding the object; without it the
        recording is refused, the object still gripped.
        """
        d, g = self.devices, self.config.gripper
        d.enable()
        if d.axis is not None:
            d.axis.home()
        d.gripper.activate()
        self.move_to(self.plan.passes[0].trajectory.positions[0])
        if d.gripper.read_state().holding:
            if take_out is None:
                raise GraspError("the jaws hold something: take it out by hand before recording (they stay closed)")
            take_out()
        d.gripper.open(g.speed, g.force)
        d.gripper.wait(5.0)

    def grasp(self, hand_over: Callable[[int], None], attempts: int) -> None:
        """Have the object handed over and close on it, until gOBJ reports it held; ``hand_over(k)``
        presents (or asks for) attempt k."""
        g, gripper = self.config.gripper, self.devices.gripper
        for attempt in range(1, attempts + 1):
            gripper.open(g.speed, g.force)
            gripper.wait(5.0)
            hand_over(attempt)
            gripper.close(g.speed, g.force)
            state = gripper.wait(5.0)
            if state.holding:
                return
            log.warning("attempt %d: nothing held (jaws at %.1f mm); try again", attempt, 1000 * state.opening)
        why = why_not_held(self.devices, state)
        raise GraspError(f"no object held after {attempts} hand-overs (jaws close on nothing){why}")

    def move_to(self, target: np.ndarray) -> None:
        """A collision-checked rest-to-rest move from where the robot is."""
        start = self.executor.current()
        if not np.allclose(start, target, atol=1e-6):
            self.executor.follow(self.planner.move(start, target))

    def record_pass(
        self,
        index: int,
        planned: PlannedPass,
        watch: Watch | None = None,
        postfix: Callable[[], dict[str, Any]] | None = None,
    ) -> None:
        """Follow one pass without stopping and store every view's flow triple as it completes."""
        self.move_to(planned.trajectory.positions[0])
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
            if watch is not None:
                watch(t)
            while wanted and wanted[0].time <= t:
                w = wanted.pop(0)
                frames = pending.setdefault(w.view.index, {})
                frames[w.role] = self._grab(w.role)
                if len(frames) == len(ROLES_TRIPLE):
                    self._store(index, w.view, pending.pop(w.view.index))
                    bar.update()
                    bar.set_postfix(view=w.view.view_index, **(postfix() if postfix else {}))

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
            self.move_to(np.array(view.q))
            opened = self._grab_still("jaws_open")
            gripper.go_to(self.config.recording.jaw_closed_opening, g.speed, g.force)
            gripper.wait(5.0)
            closed = self._grab_still("jaws_closed")
            self._store(index, view, {"jaws_open": opened, "jaws_closed": closed}, suffix="_jaws")
            gripper.open(g.speed, g.force)
            gripper.wait(5.0)

    def finish(self, stopped: str | None = None) -> None:
        """Write what is queued, then this run's record (``stopped``: why it ended early)."""
        try:
            if self.writer is not None:
                self.writer.close()
        finally:
            if self.session_view is not None:
                self.session_view.release_devices()
            if self.writer is not None:
                self._record_run(stopped)

    def _record_run(self, stopped: str | None) -> None:
        camera = CameraRate(self.config.camera.fps, self.frames.delivered_fps, self.frames.dropped)
        run = RunRecord(self._started, _now(), self.config.backend, stopped, camera, self.devices.arm.statistics())
        append_run(self.out, run)
        log.info("run ended%s", f": {stopped}" if stopped else "")

    def stop_report(self, object_name: str | None) -> str:
        """What the robot and the gripper did after a stop, as they report it (read before the devices close)."""
        braking = self.executor.braking
        if braking is None:
            robot = "the arm and the axis were at rest (no motion in progress)"
        elif braking.fault is None:
            robot = f"the robot braked to rest within its limits in {braking.seconds:.1f} s"
        else:
            robot = f"braking was cut short ({braking.fault}); the devices stop on their own on a lost link"
        try:
            held = self.devices.gripper.read_state().holding
            gripper = f"the gripper holds the {object_name or 'object'}" if held else "the gripper holds nothing"
        except DeviceError as fault:
            gripper = f"the gripper's state is unknown ({fault})"
        return f"{robot}; {gripper}"

    def _reading(self) -> tuple[int, np.ndarray]:
        q = self.executor.current()
        return self.devices.arm.read_state().timestamp_ns, q

    def _grab(self, role: str) -> tuple[Frame, FrameRecord]:
        frame = self.devices.camera.latest(self.config.recording.max_frame_age)
        self.frames.observe(frame)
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
        if self.session_view is not None:
            self.session_view.pose(record, images)


def why_not_held(devices: Devices, state: GripperState) -> str:
    """In simulation, why the jaws do not hold the object, in the object's terms; the real cell cannot tell."""
    report = None if devices.world is None else devices.world.why_not_held(state.opening, devices.gripper.stroke)
    return "" if report is None else f"; {report}"


def check_simulated_object(name: str) -> None:
    """The simulator hands over only objects it knows: a misspelt name is refused before the robot moves."""
    from sim.object_catalog import UnknownObject
    from sim.world import check_object

    try:
        check_object(name)
    except UnknownObject as exc:
        raise SessionError(f"{exc}; the simulated cell cannot hand it over") from None


def _took_nothing(out: Path, object_name: str | None) -> bool:
    """Whether ``out`` is a capture of ``object_name`` that recorded no pose (its files say only how it began)."""
    if object_name is None or not (out / "manifest.json").is_file():
        return False
    session = Session(out)
    return session.manifest.get("object") == object_name and not session.poses


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def camera_settings(config: Config) -> dict[str, float]:
    """What a session's frames depend on, compared when a session is resumed."""
    return {"width": config.camera.width, "height": config.camera.height, "fps": config.camera.fps}


def record_session(
    config: Config,
    object_name: str | None,
    out: Path,
    report_plan: Callable[[MotionPlan, float], None],
    confirm: Confirm | None = None,
    view: LiveView | None = None,
) -> None:
    """Plan, connect the configured backend, and record a whole session into ``out``.

    ``confirm`` is asked before the first motion (required on hardware); ``view`` shows it live. Ctrl-C raises
    ``RecordingInterrupted`` saying what the robot did, once the devices are shut down.
    """
    from robot_app.execution.backends import build_devices

    if object_name is not None and config.backend != "hardware":
        check_simulated_object(object_name)
    planner = Planner(config)
    plan = planner.plan(views_per_pass=config.recording.poses)
    plan.check_executable(config.planner.max_unreachable_fraction)
    report_plan(plan, sum(planner.timer.seconds.values()))
    with SessionLog() as session_log, build_devices(config) as devices:
        recorder = Recorder(config, devices, plan, planner, out, session_log, view)
        recorder.confirm_first_motion(confirm)
        recorder.start(object_name)
        stopped = None
        try:
            _record_all(recorder, devices, object_name)
        except KeyboardInterrupt:
            stopped = recorder.stop_report(object_name)
            raise RecordingInterrupted(stopped) from None
        except BaseException as error:
            stopped = f"{type(error).__name__}: {error}"
            raise
        finally:
            recorder.finish(stopped)


def _record_all(recorder: Recorder, devices: Devices, object_name: str | None) -> None:
    recorder.prepare(lambda: take_out(devices))
    if object_name is not None:
        recorder.grasp(lambda attempt: hand_over(devices, object_name, turned=False), attempts=1)
    for index, planned in enumerate(recorder.plan.passes):
        recorder.record_pass(index, planned)
        if object_name is None:
            recorder.record_gripper_spots(index, planned)


def take_out(devices: Devices) -> None:
    """In simulation the held object vanishes; on hardware the operator holds it before the jaws open."""
    if devices.world is not None:
        devices.world.remove_object()
        return
    input("The jaws hold something. Hold it, then press Enter: the jaws open. ")


def hand_over(devices: Devices, object_name: str, turned: bool) -> None:
    """In simulation the object appears between the jaws; on hardware the operator holds it there."""
    if devices.world is not None:
        devices.world.hand_over(object_name, turned=turned)
        return
    how = " turned 180 degrees about the axis between the fingers (its far side now toward the palm)" if turned else ""
    input(f"Hold the {object_name}{how} between the open jaws and press Enter; the gripper will close. ")
