"""The ``robot-app`` command line: one subcommand per operator task.

Every subcommand takes ``--config PATH`` and repeated ``--set dotted.key=value`` overrides; the
configuration is validated before anything moves. Expected failures (a bad configuration, an
unplannable trajectory) print one clear message and exit non-zero, without a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import shlex
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from tqdm import tqdm

from calibration_free.robot_net.network import CheckpointError, WeightsError
from drivers.errors import DeviceError
from robot_app.capture.capture import CaptureStopped
from robot_app.capture.recorder import GraspError, RecordingInterrupted
from robot_app.config import Config, ConfigError, load_config
from robot_app.execution.executor import ExecutionError
from robot_app.execution.first_motion import Confirm, MotionDeclined, ask_operator
from robot_app.logs import console_logging
from robot_app.planning.motion_plan import MotionPlan, PlanningError, PlanRefused
from robot_app.segmentation.online_worker import SegmentationError
from robot_app.session.errors import SessionError
from robot_app.session.names import object_slug
from robot_app.stop_signals import StopSignals

if TYPE_CHECKING:
    from robot_app.live_view.live_view import LiveView
    from robot_app.live_view.target import ViewTarget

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
    parser.add_argument(
        "--yes",
        action="store_true",
        help="on hardware, start moving without asking (the summary of the first motion is still printed)",
    )


def _view_target(text: str) -> ViewTarget:
    """``--view``'s value, parsed when given (rerun is imported only then)."""
    from robot_app.live_view.target import ViewTarget, ViewTargetError

    try:
        return ViewTarget.parse(text)
    except ViewTargetError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_view(parser: argparse.ArgumentParser, default: str | None = None) -> None:
    parser.add_argument(
        "--view",
        type=_view_target,
        default=default,
        metavar="spawn|serve[:PORT]|FILE.rrd",
        help="show the run live in Rerun: spawn a viewer here, serve a web viewer to a browser on the network "
        "(HTTP port, default 9090; the data on 9876), or save to FILE.rrd for replay"
        + (f" (default: {default})" if default else " (default: no view)"),
    )


@contextlib.contextmanager
def _live_view(args: argparse.Namespace, file_per_session: bool = False) -> Iterator[LiveView | None]:
    """The command's live view while it runs, when ``--view`` asks for one."""
    if args.view is None:
        yield None
        return
    from robot_app.live_view.live_view import LiveView

    with LiveView(args.view, file_per_session) as view:
        print(f"live view: {view.where()}")
        yield view


def _config(args: argparse.Namespace) -> Config:
    path = args.config if args.config is not None else (DEFAULT_CONFIG if DEFAULT_CONFIG.is_file() else None)
    overrides = list(args.overrides)
    if getattr(args, "backend", None):
        overrides.append(f"backend={args.backend}")
    if getattr(args, "poses", None) is not None:
        overrides.append(f"recording.poses={args.poses}")
    if args.command == "capture" and args.resume is not None:
        from robot_app.session.origin import resume_config

        return resume_config(args.resume, args.config, overrides)
    return load_config(path, overrides)


def cmd_plan(args: argparse.Namespace, config: Config) -> int:
    from robot_app.planning.planner import Planner

    started = time.perf_counter()
    planner = Planner(config)
    plan = planner.plan()
    elapsed = time.perf_counter() - started
    print(plan_summary(plan, elapsed))
    if args.out:
        plan.save(args.out)
        print(f"plan written to {args.out}")
    if args.plot:
        from robot_app.planning.plan_plot import plot_plan

        plot_plan(plan, planner.views, np.array(config.trajectory.camera_direction), args.plot)
        print(f"coverage plot written to {args.plot}")
    plan.check_executable(config.planner.max_unreachable_fraction)
    return 0


def _show_plan(plan: MotionPlan, seconds: float) -> None:
    print(plan_summary(plan, seconds))


def _confirm(args: argparse.Namespace, config: Config, attended: bool = False) -> Confirm | None:
    """On the real cell, and in an attended hil run that stands in for it, the operator confirms the first
    motion (or ``--yes`` does); elsewhere nobody is asked."""
    if config.backend != "hardware" and not (attended and config.backend == "hil"):
        return None
    return lambda summary: ask_operator(summary, args.yes)


def cmd_record(args: argparse.Namespace, config: Config) -> int:
    from robot_app.capture.recorder import record_session

    started = time.perf_counter()
    with _live_view(args) as view:
        record_session(config, args.object, args.out, _show_plan, _confirm(args, config), view)
    kind = f"object {args.object!r}" if args.object else "robot only"
    print(f"session ({kind}) written to {args.out} in {time.perf_counter() - started:.1f} s")
    _print_runs(args.out)
    return 0


def cmd_capture(args: argparse.Namespace, config: Config) -> int:
    with _live_view(args) as view:
        return _capture(args, config, view)


def _capture(args: argparse.Namespace, config: Config, view: LiveView | None) -> int:
    from robot_app.capture.capture import Capture

    out = args.resume or args.out or _default_session_dir(args.object)
    unattended = args.unattended or config.backend == "sim" or (args.resume is not None and _made_unattended(out))
    ask = None if unattended else input
    capture = Capture(
        config, out, args.object, args.resume is not None, ask, _confirm(args, config, attended=not unattended), view
    )
    print(plan_summary(capture.plan, sum(capture.planner.timer.seconds.values())))
    print(f"{'resuming' if args.resume else 'capturing'} {capture.object_name!r} into {out}")
    try:
        result = capture.run()
    except RecordingInterrupted as stop:
        print(f"stopped: {stop}")
        _print_kept(out, config, unattended)
        _print_runs(out)
        return 130
    except (GraspError, CaptureStopped, DeviceError, ExecutionError, SegmentationError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        _print_kept(out, config, unattended)
        return 2
    print(f"{result.recorded} poses recorded, {result.segmented} segmented, in {out}")
    _print_runs(out)
    if result.segmented == 0:  # online segmentation and refinement both off: nothing to report on yet
        print(f"robot-app segment {out} segments its poses and writes the report")
        return 0
    _report(config, out)
    return 0


def _made_unattended(session_dir: Path) -> bool:
    from robot_app.session.origin import made_unattended
    from robot_app.session.store import Session

    return made_unattended(Session(session_dir))


def _print_kept(out: Path, config: Config, unattended: bool) -> None:
    """After a capture ended early: the command that continues it (the session remembers its settings)."""
    if not (out / "manifest.json").is_file():
        return
    command = ["robot-app", "capture", "--resume", str(out)]
    print(f"continue with: {shlex.join(command)}")
    if not unattended and config.backend != "hardware":
        print(f"or let the simulator hand the object over: {shlex.join([*command, '--unattended'])}")


def _print_runs(session_dir: Path) -> None:
    """The last run's camera rate and FRI link statistics."""
    from robot_app.session.runs import describe, read_runs

    runs = read_runs(session_dir)
    for line in describe(runs[-1]) if runs else []:
        print(line)


def _default_session_dir(object_name: str | None) -> Path:
    stamp = time.strftime("%Y%m%d_%H%M%S")
    return Path("sessions") / f"{object_slug(object_name) if object_name else 'capture'}_{stamp}"


def _report(config: Config, session_dir: Path) -> None:
    """The report of the session, with the robot's offsets from ``capture.robot_session`` (the robot-only
    session its masks were made with)."""
    from robot_app.export.report import write_report
    from robot_app.export.robot_offsets import offset_summary
    from robot_app.robot_only.offsets import session_offsets
    from robot_app.session.store import Session

    session = Session(session_dir)
    offsets = session_offsets(session, Path(config.capture.robot_session), config)
    plan = MotionPlan.load(session_dir / "plan.json")
    summary = write_report(session, plan, session_dir / "report", config.metrics.annotated_fraction, offsets)
    print(f"report: {', '.join(str(f) for f in summary.files)}")
    worst = ", ".join(f"{q.item.pose.key} {100 * q.score:.0f} %" for q in summary.ranked[:3])
    print(f"worst poses by {summary.ranked[0].ranked_by}: {worst} (every pose, worst first: {summary.files[0]})")
    print(offset_summary(offsets))
    if summary.mean is not None:
        m = summary.mean
        scores = f"IoU {100 * m.iou:.1f} %, precision {100 * m.precision:.1f} %, recall {100 * m.recall:.1f} %"
        print(f"against ground truth: {scores}")


def cmd_segment(args: argparse.Namespace, config: Config) -> int:
    from robot_app.segmentation.online_worker import segment_session
    from robot_app.segmentation.refinement import recorded_all, refine_session

    bar = tqdm(desc="segmenting", unit="pose")
    count = segment_session(args.session, config, on_pose=lambda left: (bar.update(), bar.set_postfix(left=left)))
    bar.close()
    print(f"{count} poses segmented in {args.session}")
    if config.still_background.refine and recorded_all(args.session):
        print(f"{refine_session(args.session, config)} poses refined against the capture's still background")
    elif config.still_background.refine:
        print("not refined against the still background: the capture has views left (robot-app capture --resume)")
    _report(config, args.session)
    return 0


def cmd_export(args: argparse.Namespace, config: Config) -> int:
    from robot_app.export.coco import export_coco
    from robot_app.session.store import Session

    out = args.out or args.session / "coco"
    s = export_coco(Session(args.session), out)
    print(
        f"COCO dataset in {s.out}: {s.images} images, {s.object_annotations} object and {s.robot_annotations} "
        f"robot annotations; {s.skipped} poses not segmented yet were skipped"
    )
    return 0


def cmd_dry_run(args: argparse.Namespace, config: Config) -> int:
    from robot_app.evaluation.dry_run import DryRun

    started = time.perf_counter()
    with _live_view(args, file_per_session=True) as view:
        DryRun(config, print, view=view).run()
    print(f"dry run finished in {(time.perf_counter() - started) / 60:.1f} min; results in {config.dry_run.out}")
    return 0


def cmd_evaluate(args: argparse.Namespace, config: Config) -> int:
    from robot_app.evaluation.evaluate import Evaluation, evaluation_job

    if args.suite is not None:
        return _evaluate_suite(args, config)
    if args.cells is not None:
        raise ConfigError("--cells selects cells of a suite: give --suite NAME too")
    objects = _names(args.objects)
    job, config = evaluation_job(config, args.quick, objects, args.out)
    started = time.perf_counter()
    result = Evaluation(config, print, job, args.model).run(command=" ".join(["robot-app", *args.argv]))
    print(f"evaluation finished in {(time.perf_counter() - started) / 60:.1f} min; report in {job.out}")
    if result.failed:
        print(f"error: not evaluated: {', '.join(result.failed)} (a re-run retries)", file=sys.stderr)
        return 1
    return 0


def _names(listed: str | None) -> list[str] | None:
    """A comma-separated list given on the command line (--objects, --cells); None when not given."""
    return [name.strip() for name in listed.split(",") if name.strip()] if listed else None


def _evaluate_suite(args: argparse.Namespace, config: Config) -> int:
    from robot_app.evaluation.suite import load_suite
    from robot_app.evaluation.suite_report import write_suite_report
    from robot_app.evaluation.suite_run import SuiteRun

    if args.quick or args.objects or args.model:
        raise ConfigError("--suite runs each cell's own job: --quick, --objects and --model do not apply to it")
    cells = _names(args.cells)
    out = args.out or Path("out") / f"suite_{Path(args.suite).stem}"
    started = time.perf_counter()
    result = SuiteRun(config, load_suite(args.suite), out, print, cells).run()
    print(write_suite_report(result, out, " ".join(["robot-app", *args.argv])))
    print(f"suite finished in {(time.perf_counter() - started) / 60:.1f} min; report in {out / 'suite.md'}")
    failed = [f"{name} ({', '.join(c.failed)})" for name, c in result.cells.items() if c.failed]
    if failed:
        print(f"error: not evaluated: {'; '.join(failed)} (a re-run retries)", file=sys.stderr)
        return 1
    return 0


def cmd_learn_robot(args: argparse.Namespace, config: Config) -> int:
    from robot_app.capture.recorder import record_session
    from robot_app.robot_only.learning import train_network, training_report
    from robot_app.robot_only.views import samples_line, session_robot_samples
    from robot_app.session.store import Session

    record_to = args.record_to or Path(config.capture.robot_session)
    if args.session is None:
        print(f"recording the robot-only session into {record_to}")
        with _live_view(args) as view:
            record_session(config, None, record_to, _show_plan, _confirm(args, config), view)
    session = Session(args.session or record_to)
    samples, skipped = session_robot_samples(session, config)
    print(samples_line(samples, skipped))
    for reason in skipped[:10]:
        print(f"  {reason}")
    model = args.out or Path(config.robot_seg.obj_agn_model if args.obj_agn else config.robot_seg.model)
    history = train_network(config, samples, model, args.resume, args.obj_agn)
    report = args.report or model.with_suffix(".png")
    training_report(history, report)
    step, iou = history.validation_iou[-1]
    print(f"model written to {model} (step {step}, validation robot IoU {iou:.3f}); training report {report}")
    return 0


def cmd_synth(args: argparse.Namespace, config: Config) -> int:
    from robot_app.export.contact_sheet import synthesis_sheet
    from robot_app.robot_only.learning import datasets
    from robot_app.robot_only.views import session_robot_samples
    from robot_app.session.store import Session

    samples, _ = session_robot_samples(Session(args.session), config)
    train, validation = datasets(config, samples, args.obj_agn)
    synthesis_sheet(train, validation, args.preview, args.out)
    print(f"contact sheet of {args.preview} training and validation samples written to {args.out}")
    return 0


def cmd_status(args: argparse.Namespace, config: Config) -> int:
    from robot_app.session.status import session_status, status_lines

    print("\n".join(status_lines(session_status(args.session))))
    return 0


def cmd_view(args: argparse.Namespace, config: Config) -> int:
    from robot_app.live_view.replay import replay_session
    from robot_app.live_view.target import SERVE, ViewSink

    sink = ViewSink(args.view, file_per_session=False)
    try:
        replayed = replay_session(args.session, sink)
        print(f"{replayed.poses} poses ({replayed.segmented} segmented) of {args.session} replayed: {replayed.where}")
        if args.view.kind == SERVE:
            print("serving until Ctrl-C")
            threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        sink.close()
    return 0


def cmd_check(args: argparse.Namespace, config: Config) -> int:
    from robot_app.cell_check.cell_check import check_cell
    from robot_app.cell_check.check_line import Level

    lines = check_cell(config, print)
    failed = [line.subject for line in lines if line.level is Level.FAIL]
    warned = sum(line.level is Level.WARN for line in lines)
    ready = f"ready to capture ({warned} warnings)"
    print(f"{len(failed)} of {len(lines)} checks failed: {', '.join(failed)}" if failed else ready)
    return 1 if failed else 0


def cmd_calibrate_gripper(args: argparse.Namespace, config: Config) -> int:
    from robot_app.gripper_calibration import calibrate_gripper

    print("\n".join(calibrate_gripper(config, _confirm(args, config)).lines(config)))
    return 0


def cmd_config(args: argparse.Namespace, config: Config) -> int:
    from robot_app.effective_config import effective_config

    print(effective_config(config), end="")
    return 0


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
        help="object to hold (sim: mug, duck, lego, jenga, cube, sphere, "
        "random_000..random_999, cloth (deformable) or a .urdf, .obj or .stl path); omit for the robot-only recording",
    )
    record.add_argument("--out", type=Path, required=True, metavar="DIR", help="new session directory")
    record.add_argument("--poses", type=int, metavar="N", help="record only the first N views of each pass")
    _add_view(record)
    record.set_defaults(handler=cmd_record)

    learn = sub.add_parser(
        "learn-robot",
        help="learn to segment the robot: robot-only recording, synthesis, DeepLabV3+ training",
        description="Record a robot-only session (or take --session), derive robot masks from what differs "
        "from its still background and gripper spots from the jaw frames, synthesise training data on the fly "
        "and train the robot network. Writes the model and a training report (loss and validation IoU curves, PNG).",
    )
    _add_common(learn)
    _add_backend(learn)
    learn.add_argument("--session", type=Path, metavar="DIR", help="use this robot-only session instead of recording")
    learn.add_argument(
        "--record-to",
        type=Path,
        metavar="DIR",
        help="where to record the robot-only session (default: capture.robot_session, where captures take it)",
    )
    learn.add_argument("--poses", type=int, metavar="N", help="record only the first N views of each pass")
    learn.add_argument("--out", type=Path, metavar="MODEL.pt", help="model file (default: robot_seg.model)")
    learn.add_argument("--report", type=Path, metavar="PNG", help="training report (default: next to the model)")
    learn.add_argument("--resume", action="store_true", help="continue the run saved in the model file")
    learn.add_argument(
        "--obj-agn",
        action="store_true",
        help="train the object-agnostic baseline instead (occluders as a third class; robot_seg.obj_agn_model)",
    )
    _add_view(learn)
    learn.set_defaults(handler=cmd_learn_robot)

    synth = sub.add_parser(
        "synth",
        help="write a contact sheet of synthesised training samples, for a person to check",
        description="Synthesise samples from a robot-only session as training would, and write a contact sheet "
        "(images with their robot labels, the gripper spot, and validation samples).",
    )
    _add_common(synth)
    synth.add_argument("--session", type=Path, required=True, metavar="DIR", help="robot-only session")
    synth.add_argument("--preview", type=int, default=16, metavar="N", help="samples to show (default 16)")
    synth.add_argument("--out", type=Path, default=Path("out/synthesis.png"), metavar="PNG", help="contact sheet")
    synth.add_argument("--obj-agn", action="store_true", help="synthesise for the object-agnostic baseline")
    synth.set_defaults(handler=cmd_synth)

    capture = sub.add_parser(
        "capture",
        help="capture an object: hand-over, two passes with a re-grasp, online segmentation, report",
        description="Connect and enable the devices, have the object handed to the open gripper (in simulation "
        "it is placed there) and grip it until gOBJ reports it held, run the first pass, re-grasp it turned "
        "180 degrees, run the second pass and return home, while a worker process segments every pose. "
        "Ctrl-C brakes and leaves a session that --resume continues. Writes a report in SESSION/report.",
    )
    _add_common(capture)
    _add_backend(capture)
    capture.add_argument("--object", metavar="NAME", help="the object's name (the dataset's category)")
    capture.add_argument("--out", type=Path, metavar="DIR", help="new session directory (default: sessions/NAME_TIME)")
    capture.add_argument("--resume", type=Path, metavar="DIR", help="continue this session from its last complete pose")
    capture.add_argument("--poses", type=int, metavar="N", help="capture only the first N views of each pass")
    capture.add_argument(
        "--unattended",
        action="store_true",
        help="answer every prompt with 'continue' (the default in simulation, where hand-overs are simulated)",
    )
    _add_view(capture)
    capture.set_defaults(handler=cmd_capture)

    dry = sub.add_parser(
        "dry-run",
        help="the whole job in simulation: robot-only recording, training, captures, export, scores",
        description="Record the robot-only session, train the robot network (and the object-agnostic baseline) "
        "at the configured CPU budget, capture every dry_run.objects with online segmentation, export each as "
        "COCO, and score ours, the oracle and the baselines against PyBullet's ground truth. A re-run reuses "
        "the finished steps under dry_run.out and resumes an interrupted capture.",
    )
    _add_common(dry)
    _add_backend(dry)
    _add_view(dry)
    dry.set_defaults(handler=cmd_dry_run)

    evaluate = sub.add_parser(
        "evaluate",
        help="the paper's evaluation in simulation: Tables 1-3, the ablation, per-object bars, qualitative page",
        description="Run the dry run's steps for evaluation.objects (robot-only recording, the robot network or "
        "--model, Obj-Agn, the ablation's retrained networks, a capture of every object and evaluation.deformable), "
        "score ours, the oracle, CD_RGB, CD_OF and Obj-Agn on the annotated poses, re-score every ablation row, and "
        "write evaluation.md, CSV tables, summary.json, per_object.png and qualitative.png into the output folder. "
        "A re-run reuses the recordings, networks and captures found there.",
    )
    _add_common(evaluate)
    evaluate.add_argument(
        "--objects", metavar="LIST", help="comma-separated objects in place of evaluation.objects (e.g. mug,random_727)"
    )
    evaluate.add_argument("--out", type=Path, metavar="DIR", help="output folder (default: evaluation.out)")
    evaluate.add_argument(
        "--quick",
        action="store_true",
        help="smoke-test sizes (evaluation.quick: few objects and poses, small training budgets; for CI)",
    )
    evaluate.add_argument(
        "--model", type=Path, metavar="MODEL.pt", help="a trained robot network to use instead of training one"
    )
    evaluate.add_argument(
        "--suite",
        metavar="NAME",
        help="run a scene suite instead: a shipped suite's name (e.g. cells) or a suite YAML file; every cell "
        "records, trains and captures on its own into OUT/CELL, and OUT/suite.md reports per cell and per split "
        "(default OUT: out/suite_NAME)",
    )
    evaluate.add_argument("--cells", metavar="LIST", help="comma-separated cells of the suite to run (default: all)")
    evaluate.set_defaults(handler=cmd_evaluate)

    segment = sub.add_parser(
        "segment",
        help="segment a recorded session offline (every pose without masks), then write its report",
        description="Compute, for each capture pose without masks yet, the flow, motion mask, robot mask and "
        "post-processed object mask, as the online worker does; then, for a capture with every view recorded "
        "(and still_background.refine), segment every pose again against the capture's still background; "
        "then write SESSION/report.",
    )
    _add_common(segment)
    segment.add_argument("session", type=Path, metavar="SESSION", help="session directory")
    segment.set_defaults(handler=cmd_segment)

    export = sub.add_parser(
        "export",
        help="export a segmented session as a dataset (COCO instance segmentation)",
        description="Write COCO annotations (RLE masks via pycocotools) of the object and the robot, the "
        "frames and PNG masks of every segmented pose.",
    )
    _add_common(export)
    export.add_argument("session", type=Path, metavar="SESSION", help="session directory")
    export.add_argument("--format", choices=("coco",), default="coco", help="dataset format (default: coco)")
    export.add_argument("--out", type=Path, metavar="DIR", help="new output directory (default: SESSION/coco)")
    export.set_defaults(handler=cmd_export)

    status = sub.add_parser(
        "status",
        help="where a session stands: poses recorded / segmented / refined, what to run next, its last error",
        description="Read a session's files (nothing connects) and print its kind, object and backend, the poses "
        "recorded, segmented and refined of those planned, whether it can be resumed and with which command, why "
        "its last run ended early and the last warning or error of its session.log.",
    )
    _add_common(status)
    status.add_argument("session", type=Path, metavar="SESSION", help="session directory")
    status.set_defaults(handler=cmd_status)

    view = sub.add_parser(
        "view",
        help="replay a recorded session into the live view (Rerun): frames, masks, view sphere, joints, gripper",
        description="Read a session's files (nothing connects) and show them as the live view of --view showed them "
        "while it was recorded: every pose's frame with its object (green) and robot (red) masks and the gripper "
        "spot, the view sphere with the planned, visited and segmented views, joints, axis and gripper, the last "
        "run's FRI link statistics and the warnings of session.log. With serve, it serves until Ctrl-C.",
    )
    _add_common(view)
    view.add_argument("session", type=Path, metavar="SESSION", help="session directory")
    _add_view(view, default="spawn")
    view.set_defaults(handler=cmd_view)

    check = sub.add_parser(
        "check",
        help="check the cell without moving it: one line per device, the robot network, the robot-only session",
        description="Connect each device without enabling it (no motion, no homing, no gripper activation) and "
        "print one line each, OK, WARN or FAIL, with what was found and what to do: the FRI link (mode, quality, "
        "cycle, SCHED_FIFO, link statistics over 1 s), the axis drive (CiA 402 state, homing), the gripper "
        "(activation, fault, calibrated counts), the camera (frame size and rate over 1 s); then robot_seg.model "
        "and capture.robot_session (robot-only, planned as the current plan, same camera settings). Exits 1 when a "
        "line is FAIL: something a capture would stop on.",
    )
    _add_common(check)
    check.add_argument(
        "--backend",
        choices=("hil", "hardware"),
        help="hardware: the cell; hil: the real drivers against the emulated cell (default: the configuration's)",
    )
    check.set_defaults(handler=cmd_check)

    calibrate = sub.add_parser(
        "calibrate-gripper",
        help="measure the gripper's open and closed counts on the free jaws and print the settings",
        description="Activate the 2F-85 if needed (the jaws sweep), close and open the free jaws fully and print "
        "the counts they report at both ends as drivers.robotiq.open_count and closed_count (configuration lines "
        "and --set arguments). Jaws that stop on something, or hold something, are refused and nothing is "
        "measured. On hardware the operator confirms first (or --yes).",
    )
    _add_common(calibrate)
    calibrate.add_argument(
        "--backend",
        choices=("hil", "hardware"),
        help="hardware: the cell's gripper; hil: the emulated one (default: the configuration's)",
    )
    calibrate.add_argument("--yes", action="store_true", help="on hardware, move the jaws without asking")
    calibrate.set_defaults(handler=cmd_calibrate_gripper)

    config = sub.add_parser(
        "config",
        help="print the effective configuration: every key with its value, unit and meaning",
        description="Print the configuration a command with the same --config and --set would run with (the file, "
        "the overrides and every default) as YAML, each key commented with what it does and its unit. The output "
        "is itself a configuration file.",
    )
    _add_common(config)
    config.set_defaults(handler=cmd_config)
    return parser


def _print_refusal_advice(config: Config, views_per_pass: int) -> None:
    """After a plan refused for its missing views: a nearby camera direction that passes, if any."""
    from robot_app.planning.alternative import RING_DEGREES, refusal_advice

    print(f"looking for a camera direction within {RING_DEGREES[-1]:g} degrees that passes ...", file=sys.stderr)
    print(refusal_advice(config, views_per_pass), file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    args.argv = sys.argv[1:] if argv is None else argv  # the report names the command that made it
    with StopSignals(), console_logging():
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    """The command, with its expected failures as one line each (no traceback)."""
    try:
        config = _config(args)
        return args.handler(args, config)
    except PlanRefused as refused:
        print(f"error: {refused}", file=sys.stderr)
        _print_refusal_advice(config, refused.views_per_pass)
        return 2
    except MotionDeclined as declined:
        print(declined, file=sys.stderr)
        return 1
    except RecordingInterrupted as stop:
        print(f"stopped: {stop}", file=sys.stderr)
        return 130
    except (
        ConfigError,
        PlanningError,
        SessionError,
        GraspError,
        DeviceError,
        ExecutionError,
        SegmentationError,
        CaptureStopped,
        CheckpointError,
        WeightsError,
        ValueError,
    ) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
