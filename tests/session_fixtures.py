"""Small segmented sessions on disk, shared by the export and report tests (not a test module)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drivers.camera import Label
from robot_app.config import Config
from robot_app.session.atomic import write_json_atomic
from robot_app.session.masks import OBJECT_MASK, ROBOT_MASK, write_pose_masks
from robot_app.session.store import FORMAT, FrameRecord, PoseRecord, Session
from robot_app.session.writer import SessionWriter

WIDTH, HEIGHT = 64, 48
ROBOT_ROWS, ROBOT_COLS = slice(30, 48), slice(0, 20)


def object_box(view: int, shift: int = 0) -> np.ndarray:
    """A 16x16 object that moves one pixel right per view; ``shift`` moves it further (a wrong mask)."""
    mask = np.zeros((HEIGHT, WIDTH), bool)
    mask[8:24, 24 + view + shift : 40 + view + shift] = True
    return mask


def robot_box() -> np.ndarray:
    mask = np.zeros((HEIGHT, WIDTH), bool)
    mask[ROBOT_ROWS, ROBOT_COLS] = True
    return mask


def label_image(view: int) -> np.ndarray:
    labels = np.full((HEIGHT, WIDTH), Label.BACKGROUND, np.uint8)
    labels[robot_box()] = Label.ROBOT
    labels[object_box(view)] = Label.OBJECT
    return labels


def sim_manifest(kind: str, size: tuple[int, int], joint_names: list[str], ground_truth: bool) -> dict:
    """A session manifest of a simulated ``kind`` session (a duck for an object one) of ``size`` (w, h) frames."""
    return {
        "format": FORMAT,
        "kind": kind,
        "object": "duck" if kind == "object" else None,
        "backend": "sim",
        "created": "2025-01-01T00:00:00+00:00",
        "camera": {"width": size[0], "height": size[1], "fps": 30},
        "frame_gap": 1,
        "joint_names": joint_names,
        "ground_truth": ground_truth,
    }


def write_session(
    directory: Path, n_poses: int, kind: str = "object", ground_truth: bool = True, config: Config | None = None
) -> Session:
    """A session of ``n_poses`` triples of random 64x48 frames, with label images when ``ground_truth``."""
    directory.mkdir(parents=True)
    manifest = sim_manifest(kind, (WIDTH, HEIGHT), ["axis", "a1"], ground_truth)
    manifest["config"] = (config or Config()).model_dump(mode="json")
    write_json_atomic(directory / "manifest.json", manifest)
    rng = np.random.default_rng(0)
    writer = SessionWriter(directory)
    for view in range(n_poses):
        roles = ("prev", "pose", "next")
        frames = [
            FrameRecord(role, 3 * view + k, 1000 * (3 * view + k), [0.0, 0.1], 0.04, 2) for k, role in enumerate(roles)
        ]
        record = PoseRecord(f"p0_v{view:04d}", 0, view, view, float(view), frames)
        images = {role: rng.integers(0, 256, (HEIGHT, WIDTH, 3), np.uint8) for role in roles}
        writer.add(record, images, {role: label_image(view) for role in roles} if ground_truth else None)
    writer.close()
    return Session(directory)


def write_masks(
    session: Session, key: str, object_mask: np.ndarray, robot_mask: np.ndarray, flagged: bool = False
) -> None:
    """What the segmentation worker leaves for a pose, written by its own writer."""
    write_pose_masks(session.directory, key, {OBJECT_MASK: object_mask, ROBOT_MASK: robot_mask}, flagged, 0.1)
