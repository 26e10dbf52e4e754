"""Training the segmentation network: Adam, polynomial learning-rate decay, a weighted per-pixel
loss, validation IoU per epoch, checkpoints that resume the same run, and DistributedDataParallel.

Run it in one process, or unchanged under ``torchrun`` (gloo on the CPU): each process then takes
its share of every batch, gradients are averaged, and only rank 0 writes and reports. The order of
samples is a function of (seed, step), so a resumed run continues exactly where it stopped.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
import torch.nn.functional as F
from torch import nn
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader, Dataset, Sampler
from tqdm import tqdm

from calibration_free.robot_net.network import NetworkSpec, load_checkpoint, save_checkpoint
from calibration_free.robot_net.training_settings import TrainSettings

ROBOT = 1


@dataclass
class TrainHistory:
    # (step, mean loss since the last entry), an entry per epoch and per checkpoint
    losses: list[tuple[int, float]] = field(default_factory=list)
    validation_iou: list[tuple[int, float]] = field(default_factory=list)  # (step, robot IoU)


class StepBatches(Sampler[list[int]]):
    """The sample indices of each step, this process's share: a permutation per epoch from (seed, epoch)."""

    def __init__(self, size: int, settings: TrainSettings, seed: int, start: int, rank: int, world: int) -> None:
        self.size, self.settings, self.seed, self.start = size, settings, seed, start
        self.rank, self.world = rank, world
        self.per_process = settings.batch_size // world
        self.steps_per_epoch = max(1, size // (self.per_process * world))

    def __len__(self) -> int:
        return self.settings.steps - self.start

    def __iter__(self) -> Iterator[list[int]]:
        for step in range(self.start, self.settings.steps):
            epoch, within = divmod(step, self.steps_per_epoch)
            order = np.random.default_rng((self.seed, epoch)).permutation(self.size)
            first = (within * self.world + self.rank) * self.per_process
            yield order[first : first + self.per_process].tolist()


def distributed() -> tuple[int, int]:
    """(rank, world size), joining the process group when started by torchrun."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1 and not dist.is_initialized():
        dist.init_process_group("gloo")
    return (dist.get_rank(), world) if world > 1 else (0, 1)


def resolved_precision(precision: str) -> str:
    """``auto`` as bf16 where oneDNN computes bf16 natively (AVX512-BF16, AMX), else fp32: emulated, a
    bf16 step costs several fp32 ones (7x on an AVX2 CPU)."""
    if precision != "auto":
        return precision
    return "bf16" if torch.ops.mkldnn._is_mkldnn_bf16_supported() else "fp32"


class Trainer:
    def __init__(
        self,
        spec: NetworkSpec,
        network: nn.Module,
        train_set: Dataset,
        validation_set: Dataset,
        settings: TrainSettings,
        seed: int,
        checkpoint: Path,
    ) -> None:
        """``seed`` orders the samples of every epoch."""
        self.spec, self.settings, self.seed, self.checkpoint = spec, settings, seed, checkpoint
        self.train_set, self.validation_set = train_set, validation_set
        self.rank, self.world = distributed()
        if settings.batch_size % self.world:
            raise ValueError(f"batch size {settings.batch_size} does not split over {self.world} processes")
        self.network = network
        self.model = DistributedDataParallel(network) if self.world > 1 else network
        self.optimizer = torch.optim.Adam(network.parameters(), lr=settings.learning_rate)
        self.scheduler = torch.optim.lr_scheduler.LambdaLR(
            self.optimizer, lambda step: learning_rate_factor(step, settings)
        )
        self.step = 0
        self.history = TrainHistory()
        self.bf16 = resolved_precision(settings.precision) == "bf16"

    def resume(self) -> None:
        """Continue the run saved in the checkpoint: weights, optimiser, schedule, step, history."""
        _, data = load_checkpoint(self.checkpoint, self.spec)
        self.network.load_state_dict(data["state_dict"])
        self.optimizer.load_state_dict(data["optimizer"])
        self.scheduler.load_state_dict(data["scheduler"])
        self.step = int(data["step"])
        self.history = TrainHistory(
            [tuple(x) for x in data["history"]["losses"]], [tuple(x) for x in data["history"]["validation_iou"]]
        )

    def run(self) -> TrainHistory:
        """Train until ``steps`` or the time budget; validate at every epoch end; checkpoint as configured."""
        s = self.settings
        batches = StepBatches(len(self.train_set), s, self.seed, self.step, self.rank, self.world)
        loader = DataLoader(self.train_set, batch_sampler=batches, num_workers=s.workers)
        started = time.monotonic()
        bar = tqdm(total=s.steps, initial=self.step, desc="training", unit="step", disable=self.rank != 0)
        running, count = 0.0, 0
        try:
            for batch in loader:
                loss = self._train_step(batch)
                self.step += 1
                running, count = running + loss, count + 1
                images_per_s = bar.format_dict["rate"] or 0.0
                bar.update()
                bar.set_postfix(loss=f"{loss:.4f}", images_per_s=f"{images_per_s * s.batch_size:.1f}")
                if self.step % batches.steps_per_epoch == 0 or self.step == s.steps:
                    self.history.losses.append((self.step, running / count))
                    running, count = 0.0, 0
                    self.history.validation_iou.append((self.step, self.validate()))
                    bar.write(
                        f"step {self.step}: loss {self.history.losses[-1][1]:.4f}, "
                        f"validation IoU {self.history.validation_iou[-1][1]:.3f}"
                    )
                if self.step % s.checkpoint_every == 0:
                    if count:  # the loss curve gets a point per checkpoint too: epochs are long
                        self.history.losses.append((self.step, running / count))
                        running, count = 0.0, 0
                    self.save()
                if s.time_budget_s is not None and time.monotonic() - started > s.time_budget_s:
                    bar.write(f"time budget of {s.time_budget_s:.0f} s reached at step {self.step}")
                    break
        finally:
            bar.close()
        if count:
            self.history.losses.append((self.step, running / count))
        if not self.history.validation_iou or self.history.validation_iou[-1][0] != self.step:
            self.history.validation_iou.append((self.step, self.validate()))
        self.save(finished=True)
        return self.history

    def _train_step(self, batch: dict[str, torch.Tensor]) -> float:
        self.model.train()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=self.bf16):
            logits = self.model(batch["image"])
        loss = weighted_loss(logits.float(), batch["label"], batch["weight"])
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        self.scheduler.step()
        return float(loss.detach())

    @torch.inference_mode()
    def validate(self) -> float:
        """Robot IoU over the whole validation set (pixels pooled), on rank 0's network."""
        self.network.eval()
        intersection = union = 0
        loader = DataLoader(self.validation_set, batch_size=max(1, self.settings.batch_size // self.world))
        for batch in loader:
            predicted = predicted_classes(self.network(batch["image"])) == ROBOT
            truth = batch["label"] == ROBOT
            intersection += int((predicted & truth).sum())
            union += int((predicted | truth).sum())
        return intersection / union if union else 1.0

    def save(self, finished: bool = False) -> None:
        """Checkpoint; ``finished`` when the run ended (its steps or its time budget), not interrupted."""
        if self.rank != 0:
            return
        save_checkpoint(
            self.checkpoint,
            self.spec,
            self.network,
            optimizer=self.optimizer.state_dict(),
            scheduler=self.scheduler.state_dict(),
            step=self.step,
            history={"losses": self.history.losses, "validation_iou": self.history.validation_iou},
            finished=finished,
        )


def run_finished(checkpoint: Path) -> bool:
    """Whether the run in ``checkpoint`` ended, rather than left a periodic checkpoint when interrupted."""
    return bool(load_checkpoint(checkpoint)[1].get("finished", False))


def learning_rate_factor(step: int, settings: TrainSettings) -> float:
    """Polynomial decay to 0 over the run's steps."""
    return max(0.0, 1.0 - step / settings.steps) ** settings.poly_power


def weighted_loss(logits: torch.Tensor, label: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """Per-pixel loss times its weight: binary cross-entropy for one channel, cross-entropy for more."""
    if logits.shape[1] == 1:
        per_pixel = F.binary_cross_entropy_with_logits(logits[:, 0], (label == ROBOT).float(), reduction="none")
    else:
        per_pixel = F.cross_entropy(logits, label, reduction="none")
    return (per_pixel * weight).sum() / weight.sum()


def predicted_classes(logits: torch.Tensor) -> torch.Tensor:
    """Class per pixel: robot where the single logit is positive, else the arg-max channel."""
    if logits.shape[1] == 1:
        return (logits[:, 0] > 0).long() * ROBOT
    return logits.argmax(dim=1)
