"""Throughput of the online segmentation, and of a whole simulated capture.

Prints `name: value unit` lines: online_fps_736x414 (poses per second through reading the triple,
DIS flow forward and backward, motion mask, robot network, the change against the robot-only
session's still background, object mask with post-processing, and writing the masks, on 2 cores,
the stages overlapped as the worker runs them) with each stage's own milliseconds (overlapped
stages add up to more than a pose's time), and capture_fps_sim (frames stored per wall second by a
simulated capture with the worker running beside it, its refinement against the still background
included; refine_ms_per_pose is that refinement's share). Target: >= 10 poses/s at 736x414 on 2
CPU cores (the paper reports about 5 fps on a GPU).

The live view (``--view FILE.rrd``) must not change these: online_fps_736x414_view is the same
measurement while a live view draws, on its thread in the same process, what a capture of those
poses shows it (every pose, every mask as it is written; in a capture the segmentation has a
process of its own, so the two share the cores but not the interpreter); fri_missed_hil and
fri_latency_p99_hil are the FRI link's missed cycles and p99 latency over a capture on the
emulated cell (backend hil), without and with the view (``_view``).
"""

from __future__ import annotations

import contextlib
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import torch  # noqa: E402

from calibration_free.robot_net.network import build_network, save_checkpoint  # noqa: E402
from robot_app.capture.capture import Capture  # noqa: E402
from robot_app.capture.recorder import record_session  # noqa: E402
from robot_app.config import Config, load_config, updated  # noqa: E402
from robot_app.live_view.live_view import LiveView  # noqa: E402
from robot_app.live_view.target import ViewTarget  # noqa: E402
from robot_app.planning.motion_plan import MotionPlan  # noqa: E402
from robot_app.robot_network import network_spec  # noqa: E402
from robot_app.segmentation.pose import PoseSegmentation  # noqa: E402
from robot_app.segmentation.refinement import refine_session  # noqa: E402
from robot_app.session.masks import MASKS_LOG, capture_poses  # noqa: E402
from robot_app.session.runs import read_runs  # noqa: E402
from robot_app.session.store import Session  # noqa: E402

VIEWS = 30


def rig(root: Path) -> Config:
    """A robot-only session, a robot network of the configured size (its weights do not change its speed)."""
    config = load_config("config.yaml", ["trajectory.second_pass=false", f"recording.poses={VIEWS}"])
    record_session(config, None, root / "robot_only", lambda plan, seconds: None)
    spec = network_spec(config, object_class=False)
    save_checkpoint(root / "robot.pt", spec, build_network(spec))
    overrides = [f"capture.robot_session={root / 'robot_only'}", f"robot_seg.model={root / 'robot.pt'}"]
    return load_config("config.yaml", ["trajectory.second_pass=false", f"recording.poses={VIEWS}", *overrides])


def online_throughput(config: Config, session: Session) -> tuple[float, dict[str, float]]:
    segmentation = PoseSegmentation.from_config(config)
    poses = capture_poses(session)
    list(segmentation.segment(session, poses[:1]))  # warm-up: first inference allocates
    segmentation.timer.reset()
    started = time.perf_counter()
    list(segmentation.segment(session, poses[1:]))
    elapsed = time.perf_counter() - started
    per_stage = {k: 1000 * v / (len(poses) - 1) for k, v in segmentation.timer.seconds.items()}
    return (len(poses) - 1) / elapsed, per_stage


def viewed(rrd: Path | None) -> contextlib.AbstractContextManager[LiveView | None]:
    """A live view into ``rrd``, or none."""
    return LiveView(ViewTarget.parse(str(rrd))) if rrd is not None else contextlib.nullcontext()


def online_throughput_viewed(config: Config, session: Session, rrd: Path) -> float:
    """``online_throughput`` on a copy of the session without masks, while a live view draws what a capture of
    its poses shows it: each pose (frame, joints, gripper), handed over at the start, and each mask written."""
    copy = session.directory.with_name(f"{session.directory.name}_viewed")
    shutil.copytree(session.directory, copy, ignore=shutil.ignore_patterns(MASKS_LOG, "*mask*.png", "report"))
    copied = Session(copy)
    frames = {p.key: {"pose": copied.image(p.key, "pose")} for p in copied.poses}
    with LiveView(ViewTarget.parse(str(rrd))) as view:
        shown = view.session(copy, MotionPlan.load(copy / "plan.json"), None)
        for pose in copied.poses:
            shown.pose(pose, frames[pose.key])
        return online_throughput(config, copied)[0]


def hil_link(config: Config, out: Path, rrd: Path | None) -> tuple[int, float]:
    """Missed cycles and p99 latency (ms) of the FRI link over a capture on the emulated cell."""
    hil = updated(config, {"backend": "hil", "still_background": {"refine": False}})
    with viewed(rrd) as view:
        Capture(hil, out, "mug", resume=False, ask=None, view=view).run()
    fri = read_runs(out)[-1].fri
    assert fri is not None
    return fri.missed, fri.latency_p99_ms


def main() -> None:
    torch.set_num_threads(2)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        config = rig(root)
        started = time.perf_counter()
        online = updated(config, {"still_background": {"refine": False}})
        result = Capture(online, root / "mug", "mug", resume=False, ask=None).run()
        refining = time.perf_counter()
        refine_session(root / "mug", config)
        capture_s = time.perf_counter() - started
        print(f"capture_fps_sim: {3 * result.recorded / capture_s:.2f} frames/s")
        print(f"capture_poses_per_s_sim: {result.recorded / capture_s:.2f} poses/s")
        print(f"refine_ms_per_pose: {1000 * (time.perf_counter() - refining) / result.recorded:.1f} ms")
        offline = load_config(
            "config.yaml", [f"capture.robot_session={root / 'robot_only'}", f"robot_seg.model={root / 'robot.pt'}"]
        )
        fps, stages = online_throughput(offline, Session(root / "mug"))
        print(f"online_fps_736x414: {fps:.2f} poses/s")
        for stage, ms in stages.items():
            print(f"online_ms_{stage}: {ms:.1f} ms")
        fps_viewed = online_throughput_viewed(offline, Session(root / "mug"), root / "online.rrd")
        print(f"online_fps_736x414_view: {fps_viewed:.2f} poses/s")
        for suffix, rrd in (("", None), ("_view", root / "hil.rrd")):
            missed, p99 = hil_link(config, root / f"mug_hil{suffix}", rrd)
            print(f"fri_missed_hil{suffix}: {missed} cycles")
            print(f"fri_latency_p99_hil{suffix}: {p99:.2f} ms")


if __name__ == "__main__":
    main()
