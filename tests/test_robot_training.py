"""Training the segmentation network: loss goes down, resume, bad checkpoints, DDP, inference."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn.functional as F
import torchvision
from torch.utils.data import Dataset

from calibration_free.masks.guided_filter import GuidedFilterSettings
from calibration_free.robot_net.backgrounds import BackgroundSource
from calibration_free.robot_net.network import (
    CheckpointError,
    NetworkSpec,
    WeightsError,
    build_network,
    load_checkpoint,
    network_from_checkpoint,
    save_checkpoint,
)
from calibration_free.robot_net.segmenter import RobotSegmenter, scaled_logits
from calibration_free.robot_net.synthesis import RobotSynthesis
from calibration_free.robot_net.trainer import Trainer, learning_rate_factor, resolved_precision, run_finished
from calibration_free.robot_net.training_settings import TrainSettings
from robot_app.config import load_config
from robot_app.robot_network import load_segmenter
from tests.robot_views import SIZE, occluders, robot_views, settings

ROOT = Path(__file__).resolve().parents[1]
NET_SIZE = (64, 96)  # the networks' input: small, so that a test trains in seconds (the views stay at SIZE)
SPEC = NetworkSpec("mobilenet_v2", 2, NET_SIZE)
TRAIN = TrainSettings(
    steps=24,
    batch_size=4,
    learning_rate=2e-3,
    poly_power=0.9,
    precision="fp32",  # bf16 is tested on its own below: on CPUs without bf16 support it is slow
    workers=0,
    checkpoint_every=8,
    time_budget_s=None,
)
SEED = 0


def data(object_class: bool = False) -> tuple[RobotSynthesis, RobotSynthesis]:
    views = robot_views(8)
    s = settings()
    return (
        RobotSynthesis(views[1:], occluders()[1:], BackgroundSource(None), 16, 0, s, NET_SIZE, object_class),
        RobotSynthesis(views[:1], occluders()[:1], None, 4, 1, s, NET_SIZE, object_class),
    )


def trainer(checkpoint: Path, train_settings: TrainSettings = TRAIN, spec: NetworkSpec = SPEC) -> Trainer:
    torch.manual_seed(0)
    train, validation = data(spec.classes == 3)
    return Trainer(spec, build_network(spec), train, validation, train_settings, SEED, checkpoint)


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> tuple[Path, list]:
    checkpoint = tmp_path_factory.mktemp("model") / "robot.pt"
    history = trainer(checkpoint).run()
    return checkpoint, history


def test_a_tiny_training_lowers_the_loss(trained) -> None:
    _, history = trained
    losses = [loss for _, loss in history.losses]
    assert len(losses) >= 3  # an entry per epoch of 4 steps
    assert losses[-1] < 0.7 * losses[0]
    assert [step for step, _ in history.validation_iou][-1] == TRAIN.steps


def test_a_bf16_step_keeps_float32_weights_and_the_float32_loss(tmp_path: Path) -> None:
    first_loss = {}
    for precision in ("bf16", "fp32"):
        run = trainer(tmp_path / f"{precision}.pt", TRAIN.model_copy(update={"steps": 1, "precision": precision}))
        first_loss[precision] = run.run().losses[0][1]
        assert {p.dtype for p in run.network.parameters()} == {torch.float32}  # checkpoints load as before
    assert first_loss["bf16"] == pytest.approx(first_loss["fp32"], rel=0.05)


def test_auto_precision_is_bf16_only_where_the_cpu_computes_it() -> None:
    native = torch.ops.mkldnn._is_mkldnn_bf16_supported()
    assert resolved_precision("auto") == ("bf16" if native else "fp32")
    assert resolved_precision("bf16") == "bf16" and resolved_precision("fp32") == "fp32"


def test_learning_rate_decays_to_zero() -> None:
    factors = [learning_rate_factor(step, TRAIN) for step in range(TRAIN.steps + 1)]
    assert factors[0] == 1.0 and factors[-1] == 0.0 and all(a > b for a, b in itertools.pairwise(factors))
    assert factors[12] == pytest.approx(0.5**0.9)


def test_resume_continues_the_step_count(trained, tmp_path: Path) -> None:
    checkpoint, history = trained
    copy = tmp_path / "robot.pt"
    copy.write_bytes(checkpoint.read_bytes())
    longer = trainer(copy, TRAIN.model_copy(update={"steps": TRAIN.steps + 8}))
    longer.resume()
    assert longer.step == TRAIN.steps
    resumed = longer.run()
    assert load_checkpoint(copy)[1]["step"] == TRAIN.steps + 8
    assert resumed.losses[: len(history.losses)] == history.losses  # the run's history goes on


def test_time_budget_stops_with_a_checkpoint(tmp_path: Path) -> None:
    checkpoint = tmp_path / "budget.pt"
    history = trainer(checkpoint, TRAIN.model_copy(update={"steps": 10_000, "time_budget_s": 1e-6})).run()
    assert load_checkpoint(checkpoint)[1]["step"] == 1 and history.validation_iou[-1][0] == 1
    assert run_finished(checkpoint)  # a budget ends a run: the dry run reuses it


class InterruptedAt(Dataset):
    """Samples of ``source`` until sample ``stop``, then Ctrl-C, as an operator stopping the training."""

    def __init__(self, source: Dataset, stop: int) -> None:
        self.source, self.stop = source, stop

    def __len__(self) -> int:
        return len(self.source)

    def __getitem__(self, index: int) -> dict:
        self.stop -= 1
        if self.stop < 0:
            raise KeyboardInterrupt
        return self.source[index]


def test_an_interrupted_run_leaves_an_unfinished_checkpoint_that_resumes(trained, tmp_path: Path) -> None:
    checkpoint = tmp_path / "robot.pt"
    torch.manual_seed(0)
    train, validation = data()
    stop = (TRAIN.checkpoint_every + 2) * TRAIN.batch_size  # two steps after the first checkpoint
    interrupted = Trainer(SPEC, build_network(SPEC), InterruptedAt(train, stop), validation, TRAIN, SEED, checkpoint)
    with pytest.raises(KeyboardInterrupt):
        interrupted.run()
    assert load_checkpoint(checkpoint)[1]["step"] == TRAIN.checkpoint_every
    assert not run_finished(checkpoint)
    resumed = trainer(checkpoint)
    resumed.resume()
    resumed.run()
    assert load_checkpoint(checkpoint)[1]["step"] == TRAIN.steps and run_finished(checkpoint)
    assert run_finished(trained[0])


def test_checkpoints_of_another_network_or_damaged_are_refused(trained, tmp_path: Path) -> None:
    checkpoint, _ = trained
    with pytest.raises(CheckpointError, match="with 2 classes, the configuration asks for 'mobilenet_v2' with 3"):
        load_checkpoint(checkpoint, NetworkSpec("mobilenet_v2", 3, NET_SIZE))
    other = tmp_path / "resnet.pt"
    save_checkpoint(other, NetworkSpec("resnet18", 2, NET_SIZE), build_network(NetworkSpec("resnet18", 2, NET_SIZE)))
    with pytest.raises(CheckpointError, match="made for encoder 'resnet18'"):
        load_checkpoint(other, SPEC)
    damaged = tmp_path / "damaged.pt"
    damaged.write_bytes(checkpoint.read_bytes()[:5000])
    with pytest.raises(CheckpointError, match="unreadable"):
        network_from_checkpoint(damaged)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": [1, 2, 3]}, foreign)
    with pytest.raises(CheckpointError, match="not a model file of this program"):
        load_checkpoint(foreign)
    with pytest.raises(CheckpointError, match="learn-robot"):
        load_checkpoint(tmp_path / "absent.pt")


def test_imagenet_weights_come_only_from_disk(tmp_path: Path) -> None:
    with pytest.raises(WeightsError, match=r"not found .* set robot_seg\.encoder_weights to null"):
        build_network(SPEC, tmp_path / "mobilenet_v2.pth")
    weights = tmp_path / "torchvision_mobilenet_v2.pth"
    torch.save(torchvision.models.mobilenet_v2().state_dict(), weights)  # same layout as the real file
    network = build_network(SPEC, weights)
    frozen = [m for m in network.modules() if type(m).__name__ == "FrozenBatchNorm2d"]
    assert len(frozen) > 30  # the pretrained encoder keeps its statistics
    wrong = tmp_path / "wrong.pth"
    torch.save({"conv.weight": torch.zeros(1)}, wrong)
    with pytest.raises(WeightsError, match="not mobilenet_v2 encoder weights"):
        build_network(SPEC, wrong)


def test_batch_norm_is_safe_at_batch_size_one() -> None:
    network = build_network(SPEC)
    network.train()
    out = network(torch.randn(1, 3, 50, 70))  # not a multiple of 16 either
    assert out.shape == (1, 1, 50, 70)
    out.mean().backward()


def test_inference_returns_a_mask_of_the_frame_size(trained) -> None:
    checkpoint, _ = trained
    segmenter = RobotSegmenter.load(checkpoint, threads=1)
    frame = robot_views(1, seed=5)[0].image
    big = np.repeat(np.repeat(frame, 2, axis=0), 2, axis=1)
    mask = segmenter.robot_mask(big)
    assert mask.shape == big.shape[:2] and mask.dtype == np.bool_
    traced = RobotSegmenter.load(checkpoint, threads=1, torchscript=True)
    assert np.array_equal(traced.robot_mask(big), mask)
    with pytest.raises(ValueError, match="no object class"):
        segmenter.object_mask(big)


def test_the_configured_segmenter_has_the_guided_filter_and_radius_zero_turns_it_off(trained) -> None:
    checkpoint, _ = trained
    size = f"robot_seg.input_size=[{NET_SIZE[0]}, {NET_SIZE[1]}]"
    configured = load_segmenter(load_config(ROOT / "config.yaml", [size]), checkpoint, object_class=False)
    assert configured.edges == GuidedFilterSettings()
    off = load_config(ROOT / "config.yaml", [size, "robot_seg.guided_filter.radius=0"])
    plain = load_segmenter(off, checkpoint, object_class=False)
    frame = robot_views(1, seed=5)[0].image
    assert np.array_equal(plain.robot_mask(frame), RobotSegmenter.load(checkpoint, threads=1).robot_mask(frame))
    assert configured.robot_mask(frame).shape == frame.shape[:2]


@pytest.mark.parametrize("channels", [1, 3])
def test_logits_are_scaled_as_torchs_bilinear_interpolation(channels: int) -> None:
    logits = torch.randn(1, channels, 40, 72, generator=torch.Generator().manual_seed(channels))
    expected = F.interpolate(logits, size=(103, 184), mode="bilinear")
    assert torch.allclose(scaled_logits(logits, (103, 184)), expected, atol=1e-5)


def test_object_agnostic_network_predicts_three_classes(tmp_path: Path) -> None:
    spec = NetworkSpec("mobilenet_v2", 3, NET_SIZE)
    checkpoint = tmp_path / "obj_agn.pt"
    trainer(checkpoint, TRAIN.model_copy(update={"steps": 4}), spec).run()
    segmenter = RobotSegmenter.load(checkpoint, threads=1)
    assert segmenter.object_mask(robot_views(1)[0].image).shape == SIZE


def test_the_same_trainer_runs_under_torchrun(tmp_path: Path) -> None:
    checkpoint = tmp_path / "ddp.pt"
    command = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node=2", "--master_port=29517"]
    command += [str(ROOT / "tests" / "ddp_training.py"), str(checkpoint)]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
    result = subprocess.run(command, capture_output=True, text=True, timeout=300, env=env, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "world 2" in result.stdout
    assert load_checkpoint(checkpoint)[1]["step"] == 6
