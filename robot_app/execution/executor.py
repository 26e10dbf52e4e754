"""Streams a planned joint trajectory to the arm and the linear axis, one target per control cycle.

It knows the devices only through their interfaces and time only through a ``Clock``: with the
simulated clock each cycle advances the physics; with the wall clock it paces the real drives.
A device fault stops both devices at once and propagates; anything else (Ctrl-C, a lost object)
decelerates smoothly within the limits, then propagates. The brake is bounded in time: a device
that stops taking commands ends it early with a hold, and how it ended is kept in ``braking``
(what the operator is told after a Ctrl-C).
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from ruckig import ControlInterface, InputParameter, Result, Ruckig, Trajectory

from drivers.arm import Arm
from drivers.clock import Clock
from drivers.errors import DeviceError
from drivers.linear_axis import LinearAxis
from robot_app.planning.joint_trajectory import JointTrajectory, Limits

START_TOLERANCE = 0.01  # rad (m) between the robot and a trajectory's start
REACH_TOLERANCE = 0.02  # rad (m) between the robot at rest and the end of the trajectory it followed
BRAKE_MARGIN_S = 1.0  # s a brake may run past its planned duration (late cycles) before it holds where it is

log = logging.getLogger(__name__)


class ExecutionError(RuntimeError):
    """The motion cannot start or continue (robot not at the start of the trajectory), or it did not
    arrive (something blocked it)."""


# Called after each cycle with the trajectory time (s), and when waypoint k is passed at time t.
# They must return quickly: on hardware the stream does not wait for them.
Tick = Callable[[float], None]
Waypoint = Callable[[int, float], None]


@dataclass(frozen=True)
class Braking:
    """How a brake ended: at rest within the limits after ``seconds``, or cut short by ``fault``."""

    seconds: float  # from the first braking command to the hold, on the executor's clock
    fault: DeviceError | None = None


class MotionExecutor:
    def __init__(
        self, arm: Arm, axis: LinearAxis | None, clock: Clock, period_s: float, joint_names: Sequence[str]
    ) -> None:
        self.arm, self.axis, self.clock, self.period_s = arm, axis, clock, period_s
        names = list(joint_names)
        self.names = names
        self.arm_index = [names.index(n) for n in arm.joint_names]
        self.axis_index = names.index(axis.joint_name) if axis is not None else None
        self.n = len(names)
        self._commanded: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.braking: Braking | None = None  # how the last motion was braked; None: it was not

    def current(self) -> np.ndarray:
        """Measured joint positions in the plan's joint order."""
        q = np.zeros(self.n)
        q[self.arm_index] = self.arm.read_state().positions
        if self.axis is not None:
            q[self.axis_index] = self.axis.read_state().positions[0]
        return q

    def follow(
        self, trajectory: JointTrajectory, on_tick: Tick | None = None, on_waypoint: Waypoint | None = None
    ) -> None:
        """Stream ``trajectory`` from its start, which must be where the robot is."""
        offset = np.max(np.abs(self.current() - trajectory.positions[0]))
        if offset > START_TOLERANCE:
            raise ExecutionError(f"robot is {offset:.4f} from the trajectory's start (tolerance {START_TOLERANCE})")
        pace = _Pacer(self.clock, self.period_s)
        ticks = int(np.ceil(trajectory.duration / self.period_s))
        passed = 0
        self.braking = None
        try:
            for k in range(1, ticks + 1):
                t = min(k * self.period_s, trajectory.duration)
                q, v, a = trajectory.sample(t)
                self._send(q)
                self._commanded = (q, v, a)
                pace.wait()
                while on_waypoint is not None and passed < len(trajectory.times) and trajectory.times[passed] <= t:
                    on_waypoint(passed, float(trajectory.times[passed]))
                    passed += 1
                if on_tick is not None:
                    on_tick(t)
        except DeviceError:
            with contextlib.suppress(DeviceError):  # the original fault matters more than the stop's
                self.stop()
            raise
        except BaseException as cause:  # Ctrl-C, a lost object: the devices work, so brake smoothly
            braking = self.decelerate(trajectory.limits)
            if braking.fault is not None and not isinstance(cause, KeyboardInterrupt):
                raise braking.fault from cause  # the capture must not go on with a faulted device
            raise
        self._check_arrived(trajectory)

    def _check_arrived(self, trajectory: JointTrajectory) -> None:
        """Hold and raise when the robot came to rest short of the trajectory's end: a drive that did
        not follow, or the robot stopped by something the planner does not know of (a wall, a person):
        the next motion, planned from its end, must not start from elsewhere."""
        off = np.abs(self.current() - trajectory.positions[-1])
        if np.max(off) <= REACH_TOLERANCE:
            return
        self.stop()
        joint = int(np.argmax(off))
        raise ExecutionError(
            f"the robot stopped {off[joint]:.3f} short of the end of its motion at {self.names[joint]} (tolerance "
            f"{REACH_TOLERANCE}): something blocks it, or a drive does not follow; it holds where it is"
        )

    def decelerate(self, limits: Limits) -> Braking:
        """Brake from the last commanded state to rest within the limits, then hold.

        A device fault met on the way ends the brake with a hold; it is returned in the result (also
        kept as ``braking``), not raised, so that the caller decides which error the operator sees.
        """
        start_ns = self.clock.now_ns()
        try:
            self._brake(limits)
            self.stop()
            fault = None
        except DeviceError as error:
            fault = error
            with contextlib.suppress(DeviceError):
                self.stop()
        self.braking = Braking((self.clock.now_ns() - start_ns) / 1e9, fault)
        if fault is None:
            log.info("braked to rest in %.2f s", self.braking.seconds)
        else:
            log.error("braking cut short after %.2f s: %s", self.braking.seconds, fault)
        return self.braking

    def _brake(self, limits: Limits) -> None:
        """Stream a jerk-limited stop (Ruckig, velocity control to zero) from the last commanded state."""
        if self._commanded is None:
            return
        q, v, a = self._commanded
        inp = InputParameter(self.n)
        inp.control_interface = ControlInterface.Velocity
        inp.current_position, inp.current_velocity, inp.current_acceleration = q.tolist(), v.tolist(), a.tolist()
        inp.target_velocity = [0.0] * self.n
        inp.target_acceleration = [0.0] * self.n
        inp.max_velocity, inp.max_acceleration = limits.velocity.tolist(), limits.acceleration.tolist()
        inp.max_jerk = limits.jerk.tolist()
        braking = Trajectory(self.n)
        if Ruckig(self.n).calculate(inp, braking) not in (Result.Working, Result.Finished):
            return
        start_ns = self.clock.now_ns()
        deadline_ns = start_ns + round((braking.duration + BRAKE_MARGIN_S) * 1e9)
        for k in range(1, int(np.ceil(braking.duration / self.period_s)) + 1):
            if self.clock.now_ns() > deadline_ns:
                log.warning(
                    "brake ran %.1f s past its planned %.2f s: holding where it is", BRAKE_MARGIN_S, braking.duration
                )
                return
            position = np.clip(braking.at_time(min(k * self.period_s, braking.duration))[0], limits.lower, limits.upper)
            self._send(position)
            self.clock.sleep_until(start_ns + round(k * self.period_s * 1e9))

    def stop(self) -> None:
        """Hold both devices where they are."""
        self._commanded = None
        self.arm.stop()
        if self.axis is not None:
            self.axis.stop()

    def _send(self, q: np.ndarray) -> None:
        self.arm.command(q[self.arm_index])
        if self.axis is not None:
            self.axis.command(float(q[self.axis_index]))


class _Pacer:
    """One command per period; when the loop falls behind (a stalled machine, a slow callback)
    the schedule restarts from now instead of sending the missed commands in a burst: the motion
    then runs late, but no two commands are ever more than one period of motion apart, which is
    what the drives' step guards allow."""

    def __init__(self, clock: Clock, period_s: float) -> None:
        self.clock = clock
        self.period_ns = round(period_s * 1e9)
        self.deadline = clock.now_ns()

    def wait(self) -> None:
        self.deadline = max(self.deadline + self.period_ns, self.clock.now_ns())
        self.clock.sleep_until(self.deadline)
