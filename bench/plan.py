"""Time to plan the default trajectory (2 x 301 views), and the views kept for a loosely placed camera.

Prints `name: value unit` lines. For the default camera direction: plan_time_s, ik_time_per_pose_ms,
ruckig_time_s, path_collision_check_s (best of a few runs) and plan_duration_s. Target: the whole
plan (IK + Ruckig) in under 0.5 s on the 2-core development machine.

Then the same trajectory for camera directions on a grid around the default, azimuth -45..45 degrees
and elevation -25..25 degrees, corners included: the fraction of views kept at each
(plan_reachable_az<A>_el<E>), the smallest (plan_reachable_min; target at least 0.95) and the time
the grid took to plan (plan_grid_time_s, and the slowest direction, plan_grid_slowest_s).
"""

from __future__ import annotations

import time

import numpy as np

from robot_app.config import Config, load_config, updated
from robot_app.planning.placement import direction_at
from robot_app.planning.planner import Planner

REPEATS = 5
AZIMUTHS = (-45.0, -22.5, 0.0, 22.5, 45.0)  # degrees about the vertical from the default direction
ELEVATIONS = (-25.0, -12.5, 0.0, 12.5, 25.0)  # degrees above the default direction


def main() -> None:
    config = load_config("config.yaml")
    default_direction(config)
    direction_grid(config)


def default_direction(config: Config) -> None:
    planner = Planner(config)
    runs = []
    for _ in range(REPEATS):
        started = time.perf_counter()
        plan = planner.plan()
        runs.append((time.perf_counter() - started, dict(planner.timer.seconds)))
    total, stages = min(runs, key=lambda run: run[0])
    print(f"poses: {plan.n_views} count")
    print(f"plan_time_s: {total:.3f} s")
    print(f"ik_time_per_pose_ms: {1000 * stages['ik'] / plan.n_views:.3f} ms")
    print(f"ruckig_time_s: {stages['ruckig']:.3f} s")
    print(f"path_collision_check_s: {stages['path_collisions']:.3f} s")
    print(f"plan_duration_s: {plan.duration:.1f} s")


def direction_grid(config: Config) -> None:
    """Plan once per direction of the grid (views skipped, not refused) and print what each keeps."""
    kept, seconds = [], []
    for azimuth in AZIMUTHS:
        for elevation in ELEVATIONS:
            direction = direction_at(np.radians(azimuth), np.radians(elevation)).tolist()
            turned = updated(
                config, {"trajectory": {"camera_direction": direction}, "planner": {"on_unreachable": "skip"}}
            )
            started = time.perf_counter()
            plan = Planner(turned).plan()
            seconds.append(time.perf_counter() - started)
            kept.append(1.0 - plan.rejected_fraction())
            print(f"plan_reachable_az{azimuth:+.1f}_el{elevation:+.1f}: {kept[-1]:.3f} fraction", flush=True)
    print(f"plan_reachable_min: {min(kept):.3f} fraction")
    print(f"plan_grid_time_s: {sum(seconds):.1f} s")
    print(f"plan_grid_slowest_s: {max(seconds):.2f} s")


if __name__ == "__main__":
    main()
