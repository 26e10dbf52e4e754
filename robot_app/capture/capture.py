"""A capture session, as an operator runs it: hand over, two passes, re-grasp, segmentation, report.

The object is handed to the open gripper and gripped until gOBJ reports it held (asking again
otherwise); the first pass runs; the operator re-grasps it turned 180 degrees about the axis
between the fingers; the second pass runs; the robot returns home. A worker process segments
the poses while they are recorded. An object lost during a pass (gOBJ) brakes the robot and asks
for it again; the pass goes on from the first view not recorded. Ctrl-C brakes, keeps the object
gripped and leaves a session that ``--resume`` continues (``RecordingInterrupted`` says what the
robot and the gripper did); a resume is refused, with the reason, when the camera settings or the
plan differ from the session's. On the real cell a capture is attended (a person hands the object
over) and its first motion waits for the operator's confirmation.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from robot_app.capture.recorder import Recorder, RecordingInterrupted, check_simulated_object, why_not_held
from robot_app.capture.robot_session import camera_difference, check_robot_session
from robot_app.config import Config
from robot_app.execution.backends import build_devices
from robot_app.execution.devices import Devices
from robot_app.execution.first_motion import Confirm
from robot_app.logs import SessionLog
from robot_app.planning.motion_plan import MotionPlan
from robot_app.planning.planner import Planner
from robot_app.robot_only.sensor_noise import noise_line
from robot_app.robot_only.tables import load_view_tables
from robot_app.segmentation.online_worker import OnlineSegmentation
from robot_app.session.errors import SessionError
from robot_app.session.masks import segmented_poses
from robot_app.session.store import Session

if TYPE_CHECKING:
    from robot_app.live_view.live_view import LiveView

log = logging.getLogger(__name__)

Ask = Callable[[str], str]  # shows the operator a question, returns the answer


class ObjectLost(RuntimeError):
    """gOBJ says the gripper no longer holds the object."""


class CaptureStopped(RuntimeError):
    """The operator chose to stop; the session is resumable."""


@dataclass
class CaptureResult:
    session: Path
    recorded: int  # capture poses in the session
    segmented: int  # of them, with masks


class Operator:
    """How the capture talks to a person. ``ask`` None: unattended (simulation, dry runs), where every
    question is answered 'continue'. In a simulated cell (sim, hil) the simulator does with the object
    what the person was asked to do, once answered: attended hil runs as at the cell."""

    def __init__(self, devices: Devices, object_name: str, ask: Ask | None) -> None:
        self.devices, self.object_name, self._ask = devices, object_name, ask

    def hand_over(self, attempt: int, turned: bool) -> None:
        turn = ", turned 180 degrees about the axis between the fingers" if turned else ""
        self._request(f"Hold the {self.object_name}{turn} between the open jaws (attempt {attempt}); press Enter.")
        if self.devices.world is not None:
            self.devices.world.hand_over(self.object_name, turned=turned)

    def take_out(self) -> None:
        """Before the jaws first open: they still hold the object (a capture resumed after a stop)."""
        self._request(f"The jaws still hold the {self.object_name} (from before the stop). Hold it; press Enter.")
        self._remove()

    def take_back(self) -> None:
        """Before a re-grasp: the person takes the object out of the open jaws."""
        self._request(f"Take the {self.object_name} out of the open jaws; press Enter.")
        self._remove()

    def lost(self, where: str) -> None:
        message = f"The {self.object_name} was lost {where}. Hand it over again: Enter to continue, q to stop."
        if self._ask is None:
            log.warning("%s (simulation: continuing)", message)
        elif self._ask(message).strip().lower().startswith("q"):
            raise CaptureStopped(f"stopped by the operator after losing the object {where}")
        self._remove()

    def _request(self, message: str) -> None:
        if self._ask is None:
            log.info("%s (unattended: the simulator does it)", message)
        else:
            self._ask(message)

    def _remove(self) -> None:
        if self.devices.world is not None:
            self.devices.world.remove_object()


class Capture:
    def __init__(
        self,
        config: Config,
        out: Path,
        object_name: str | None,
        resume: bool,
        ask: Ask | None,
        confirm: Confirm | None = None,
        view: LiveView | None = None,
    ) -> None:
        """``ask`` None: unattended (simulated hand-overs; refused on hardware). ``confirm``: asked before the
        first motion (required on hardware). ``view``: the live view the capture is shown in."""
        if ask is None and config.backend == "hardware":
            raise SessionError(
                "an unattended capture needs a simulated world to hand the object over: on backend hardware a "
                "person hands it over, so run it without --unattended"
            )
        self.config, self.out, self.resume, self.ask, self.confirm = config, out, resume, ask, confirm
        self.view = view
        self.planner = Planner(config)
        self.plan = self.planner.plan(views_per_pass=config.recording.poses)
        self.plan.check_executable(config.planner.max_unreachable_fraction)
        self.object_name = self._check_resumable(object_name) if resume else _required(object_name)
        if config.backend != "hardware":
            check_simulated_object(self.object_name)
        self._check_prerequisites()

    def _check_prerequisites(self) -> None:
        """Refuse before anything moves: no robot network, no robot-only session to take spots from."""
        model = Path(self.config.robot_seg.model)
        if self.config.capture.online_segmentation and not model.is_file():
            raise SessionError(f"robot network {model} does not exist: run `robot-app learn-robot` first")
        robot_session = Path(self.config.capture.robot_session)
        check_robot_session(robot_session, self.plan, self.config)
        load_view_tables(robot_session, self.config)  # taken once, cached there for the segmentation

    def _check_resumable(self, object_name: str | None) -> str:
        session = Session(self.out)
        m = session.manifest
        if m["kind"] != "object":
            raise SessionError(f"{self.out}: a {m['kind']} session cannot be resumed as a capture")
        if object_name is not None and object_name != m["object"]:
            raise SessionError(f"{self.out}: the session captures {m['object']!r}, not {object_name!r}")
        if m["backend"] != self.config.backend:
            raise SessionError(
                f"{self.out}: the session was recorded on backend {m['backend']}, this run is on "
                f"{self.config.backend}: resume it with --backend {m['backend']} (one session, one cell)"
            )
        if (difference := camera_difference(m["camera"], self.config)) is not None:
            raise SessionError(
                f"{self.out}: camera settings differ ({difference}); resume with the session's configuration"
            )
        if MotionPlan.load(self.out / "plan.json").to_dict() != self.plan.to_dict():
            raise SessionError(
                f"{self.out}: the plan differs from the session's (trajectory, robot or motion settings changed); "
                "resume with the session's configuration"
            )
        return str(m["object"])

    def run(self, devices: Devices | None = None) -> CaptureResult:
        """Capture with the configured backend's devices, or with ``devices`` (connected by the caller)."""
        connected = build_devices(self.config) if devices is None else contextlib.nullcontext(devices)
        with SessionLog() as session_log, connected as devices:
            log.info(noise_line(self.config, Session(Path(self.config.capture.robot_session))))  # in session.log
            recorder = Recorder(self.config, devices, self.plan, self.planner, self.out, session_log, self.view)
            recorder.confirm_first_motion(self.confirm)
            recorder.resume(self.object_name) if self.resume else recorder.start(self.object_name, self.ask is None)
            worker = OnlineSegmentation(self.out, self.config) if self.config.capture.online_segmentation else None
            stopped = None
            try:
                self._passes(recorder, Operator(devices, self.object_name, self.ask), worker)
            except KeyboardInterrupt:
                stopped = recorder.stop_report(self.object_name)
                raise RecordingInterrupted(stopped) from None
            except BaseException as error:
                stopped = f"{type(error).__name__}: {error}"
                raise
            finally:
                if stopped is not None and worker is not None:
                    worker.abort()
                recorder.finish(stopped)
            if worker is not None:
                worker.finish()
        if self.config.still_background.refine:
            from robot_app.segmentation.refinement import refine_session  # torch: after the devices are let go

            refine_session(self.out, self.config)
        session = Session(self.out)
        return CaptureResult(self.out, _count(session), len(segmented_poses(session)))

    def _passes(self, recorder: Recorder, operator: Operator, worker: OnlineSegmentation | None) -> None:
        recorder.prepare(operator.take_out)
        gripped_turned: bool | None = None
        losses = 0  # in a row, with no view recorded in between
        for index, planned in enumerate(self.plan.passes):
            while (rest := self.planner.replan_pass(planned, self._done(recorder, index))) is not None:
                turned = index > 0
                if gripped_turned != turned:
                    if gripped_turned is not None:
                        recorder.move_to(rest.trajectory.positions[0])
                        self._open(recorder)
                        operator.take_back()
                    recorder.grasp(
                        lambda attempt, t=turned: operator.hand_over(attempt, t), self.config.capture.grasp_attempts
                    )
                    gripped_turned = turned
                recorded = len(self._done(recorder, index))
                try:
                    recorder.record_pass(index, rest, self._watch(recorder), self._postfix(recorder, worker))
                except ObjectLost as lost:
                    losses = losses + 1 if len(self._done(recorder, index)) == recorded else 1
                    if losses >= self.config.capture.grasp_attempts:
                        raise CaptureStopped(
                            f"the object was lost {losses} times in a row at the same view ({lost}): it cannot be "
                            "held along this path; what was recorded is kept"
                        ) from None
                    operator.lost(str(lost))
                    gripped_turned = None
                    self._open(recorder)
        recorder.move_to(self.planner.home())

    def _open(self, recorder: Recorder) -> None:
        g = self.config.gripper
        recorder.devices.gripper.open(g.speed, g.force)
        recorder.devices.gripper.wait(5.0)

    def _done(self, recorder: Recorder, index: int) -> set[int]:
        assert recorder.writer is not None
        recorder.writer.flush()
        return {p.view_index for p in Session(self.out).poses if p.pass_index == index}

    def _watch(self, recorder: Recorder) -> Callable[[float], None]:
        """Check gOBJ every ``object_check_period`` s of the pass (a Modbus read costs ~16 ms)."""
        period = self.config.capture.object_check_period
        last = [-period]

        def watch(t: float) -> None:
            if t - last[0] < period:
                return
            last[0] = t
            state = recorder.devices.gripper.read_state()
            if not state.holding:
                why = why_not_held(recorder.devices, state)
                raise ObjectLost(f"at {t:.1f} s into the pass (gripper {state.object_status.name}){why}")

        return watch

    def _postfix(self, recorder: Recorder, worker: OnlineSegmentation | None) -> Callable[[], dict[str, str]] | None:
        if worker is None:
            return None
        return lambda: worker.status(recorder.writer.written if recorder.writer else 0)


def _required(object_name: str | None) -> str:
    if not object_name:
        raise SessionError("a capture needs --object NAME (or --resume DIR to continue one)")
    return object_name


def _count(session: Session) -> int:
    return sum(not p.key.endswith("_jaws") for p in session.poses)
