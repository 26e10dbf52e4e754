"""The ``robot-app`` command line: one subcommand per operator task.

Every subcommand takes ``--config PATH`` and repeated ``--set dotted.key=value`` overrides; the
configuration is validated before anything moves. Expected failures (a bad configuration, an
unplannable trajectory) print one clear message and exit non-zero, without a traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from drivers.errors import DeviceError
from robot_app.config import Config, ConfigError, load_config
from robot_app.executor import ExecutionError
from robot_app.motion_plan import MotionPlan, PlanningError
from robot_app.recorder import GraspError
from robot_app.session import SessionError

DEFAULT_CONFIG = Path("config.yaml")

Handler = Callable[[argparse.Namespace, Config], int]


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        metavar="PATH",
        help="configuration file (default: ./config.yaml when present, else the built-in defaults)",
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one setting by its dotted key, e.g. --set trajectory.n_points=50 (repeatable)",
    )


def _add_backend(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--backend",
        choices=("sim", "hil", "hardware"),
        help="sim: PyBullet devices; hil: the real drivers against emulated devices; hardware: the robot "
        "(default: the configuration's backend)",
    )


def _config(args: argparse.Namespace) -> Config:
    path = args.config if args.config is not None else (DEFAULT_CONFIG if DEFAULT_CONFIG.is_file() else None)
    overrides = list(args.overrides)
    if getattr(args, "backend", None):
        overrides.append(f"backend={args.backend}")
    if getattr(args, "poses", None) is not None:
        overrides.append(f"recording.poses={args.poses}")
    return load_config(path, overrides)


def cmd_plan(args: argparse.Namespace, config: Config) -> int:
    from robot_app.planner import Planner

    started = time.perf_counter()
    planner = Planner(config)
    plan = planner.plan()
    elapsed = time.perf_counter() - started
    print(plan_summary(plan, elapsed))
    if args.out:
        plan.save(args.out)
        print(f"plan written to {args.out}")
    if args.plot:
        from robot_app.plan_plot import plot_plan

        plot_plan(plan, planner.views, np.array(config.trajectory.camera_direction), args.plot)
        print(f"coverage plot written to {args.plot}")
    return 0


def cmd_record(args: argparse.Namespace, config: Config) -> int:
    from robot_app.backends import build_devices
    from robot_app.planner import Planner
    from robot_app.recorder import Recorder

    planner = Planner(config)
    plan = planner.plan(views_per_pass=config.recording.poses)
    plan.check_executable(config.planner.max_unreachable_fraction)
    print(plan_summary(plan, sum(planner.stage_seconds.values())))
    started = time.perf_counter()
    with build_devices(config) as devices:
        recorder = Recorder(config, devices, plan, planner.limits, args.out)
        recorder.start(args.object)
        try:
            recorder.prepare(args.object, lambda: _hand_over(devices, args.object))
            for index, planned in enumerate(plan.passes):
                recorder.record_pass(index, planned)
                if args.object is None:
                    recorder.record_gripper_spots(index, planned)
        finally:
            recorder.finish()
    kind = f"object {args.object!r}" if args.object else "robot only"
    print(f"session ({kind}) written to {args.out} in {time.perf_counter() - started:.1f} s")
    return 0


def _hand_over(devices, object_name: str) -> None:
    """In simulation the object appears between the jaws; on hardware the operator holds it there."""
    if devices.world is not None:
        devices.world.hand_over(object_name)
    else:
        input(f"Hold the {object_name} between the open jaws and press Enter; the gripper will close. ")


def plan_summary(plan: MotionPlan, elapsed: float) -> str:
    """What an operator checks before moving: coverage, problems by index, duration, speeds."""
    unreachable = [r for r in plan.rejected if r.reason.startswith("unreachable")]
    colliding = [r for r in plan.rejected if r.reason.startswith("in collision")]
    planned = sum(len(p.views) for p in plan.passes)
    lines = [
        f"robot {plan.robot}: {plan.n_views} views in {len(plan.passes)} passes, planned in {elapsed:.2f} s",
        f"poses planned {planned}, unreachable {len(unreachable)}, in collision {len(colliding)}",
    ]
    lines += [f"  view {r.index} (pass {r.pass_index + 1}, #{r.view_index}): {r.reason}" for r in plan.rejected]
    passes = ", ".join(f"pass {k + 1} {p.trajectory.duration:.1f} s" for k, p in enumerate(plan.passes))
    lines.append(f"duration {plan.duration:.1f} s ({passes})")
    limits = plan.passes[0].trajectory.limits.velocity
    speeds = ", ".join(
        f"{name} {peak:.2f}/{limit:.2f}"
        for name, peak, limit in zip(plan.joint_names, plan.peak_speeds(), limits, strict=True)
    )
    lines.append(f"peak joint speed / limit (rad/s, m/s for an axis): {speeds}")
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="robot-app",
        description="Self-supervised object-in-gripper segmentation: plan, record and segment capture sessions "
        "on a KUKA LBR4+ with a Robotiq 2F-85, or in PyBullet.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    plan = sub.add_parser(
        "plan",
        help="plan the view trajectory (IK + Ruckig) and print a summary",
        description="Plan the paper's view trajectory for the configured robot: IK for every view, "
        "collision checks, jerk-limited timing. Prints poses planned/unreachable/in collision, the "
        "duration and peak joint speeds.",
    )
    _add_common(plan)
    plan.add_argument("--out", type=Path, metavar="PLAN.json", help="write the time-stamped plan as JSON")
    plan.add_argument("--plot", type=Path, metavar="PLAN.png", help="save a view-sphere coverage and ellipse plot")
    plan.set_defaults(handler=cmd_plan)

    record = sub.add_parser(
        "record",
        help="run the plan and store the frames of every view (a session directory)",
        description="Run the planned trajectory and record a session: per view the flow triple "
        "(frames t-1, t, t+1), with the joint, axis and gripper state of each frame and, in simulation, "
        "the ground-truth labels. Without --object this is the robot-only recording the method "
        "learns the robot from: it also stores, per view, the still arm with the jaws open and closed.",
    )
    _add_common(record)
    _add_backend(record)
    record.add_argument(
        "--object",
        metavar="NAME",
        help="object to hold (sim: mug, duck, teddy, lego, jenga, "
        "random_000..random_999 or a .urdf/.obj path); omit for the robot-only recording",
    )
    record.add_argument("--out", type=Path, required=True, metavar="DIR", help="new session directory")
    record.add_argument("--poses", type=int, metavar="N", help="record only the first N views of each pass")
    record.set_defaults(handler=cmd_record)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args, _config(args))
    except (ConfigError, PlanningError, SessionError, GraspError, DeviceError, ExecutionError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
