"""The segmentation network (DeepLabV3+ from segmentation-models-pytorch) and its checkpoint files.

One network serves the robot segmentation (classes: background, robot; one output channel) and
the object-agnostic baseline (background, robot, object; three channels). Inputs of any size are
padded to a multiple of 16 and the output cropped back. Batch normalisation is replaced so that
training at small batches is safe: group normalisation where layers train from scratch, frozen
ImageNet statistics in a pretrained encoder. ImageNet weights are read only from a file on disk.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import segmentation_models_pytorch as smp
import torch
import torch.nn.functional as F
from torch import nn
from torchvision.ops.misc import FrozenBatchNorm2d

from calibration_free.robot_net.checkpoint_header import ARCHITECTURE, CHECKPOINT_FORMAT

MULTIPLE = 16


class CheckpointError(ValueError):
    """A model file that is missing, unreadable, or made for another network; says which."""


class WeightsError(ValueError):
    """Pretrained encoder weights were asked for but are not on disk (no download happens)."""


@dataclass(frozen=True)
class NetworkSpec:
    """What a checkpoint must match to be loaded: the architecture's free parameters."""

    encoder: str
    classes: int  # 2 (background, robot) or 3 (+ the in-gripper object)
    input_size: tuple[int, int]  # (H, W) the network sees; images are resized to it

    @property
    def channels(self) -> int:
        return 1 if self.classes == 2 else self.classes


class PaddedNetwork(nn.Module):
    """Pads the input to a multiple of 16 (DeepLabV3+'s output stride) and crops the output back."""

    def __init__(self, model: nn.Module) -> None:
        super().__init__()
        self.model = model

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        height, width = x.shape[-2:]
        pad_h, pad_w = (-height) % MULTIPLE, (-width) % MULTIPLE
        if pad_h or pad_w:
            x = F.pad(x, (0, pad_w, 0, pad_h), mode="replicate")
        return self.model(x)[..., :height, :width]


def build_network(spec: NetworkSpec, encoder_weights: Path | None = None) -> PaddedNetwork:
    """A new network; ``encoder_weights`` is an ImageNet state dict file for the encoder, or None."""
    model = smp.DeepLabV3Plus(encoder_name=spec.encoder, encoder_weights=None, classes=spec.channels)
    if encoder_weights is not None:
        _load_encoder_weights(model.encoder, encoder_weights, spec.encoder)
        _replace_batch_norm(model.encoder, frozen=True)
    _replace_batch_norm(model, frozen=False)
    return PaddedNetwork(model)


def _load_encoder_weights(encoder: nn.Module, path: Path, name: str) -> None:
    if not path.is_file():
        raise WeightsError(
            f"robot_seg.encoder_weights: ImageNet weights for {name} not found at {path}. Download them on a "
            f"machine with internet (e.g. torchvision's {name} ImageNet weights, or run "
            f"smp.DeepLabV3Plus(encoder_name='{name}', encoder_weights='imagenet') once and copy the cached "
            "file), place the file there, or set robot_seg.encoder_weights to null to train from scratch"
        )
    state = _read(path)
    state = state.get("state_dict", state) if isinstance(state, dict) else state
    missing = sorted(set(encoder.state_dict()) - set(state))
    if missing:
        raise WeightsError(f"{path}: not {name} encoder weights ({len(missing)} tensors missing, e.g. {missing[0]})")
    encoder.load_state_dict(state, strict=False)  # extra tensors (the ImageNet classifier) are not needed


def _replace_batch_norm(module: nn.Module, frozen: bool) -> None:
    """Swap every BatchNorm2d below ``module``: frozen statistics, or group norm to train from scratch."""
    for name, child in module.named_children():
        if isinstance(child, nn.BatchNorm2d):
            setattr(module, name, _frozen(child) if frozen else _group_norm(child))
        else:
            _replace_batch_norm(child, frozen)


def _frozen(batch_norm: nn.BatchNorm2d) -> FrozenBatchNorm2d:
    frozen = FrozenBatchNorm2d(batch_norm.num_features, batch_norm.eps)
    for name in ("weight", "bias", "running_mean", "running_var"):
        getattr(frozen, name).copy_(getattr(batch_norm, name).detach())
    return frozen


def _group_norm(batch_norm: nn.BatchNorm2d) -> nn.GroupNorm:
    channels = batch_norm.num_features
    return nn.GroupNorm(math.gcd(32, channels), channels)


def save_checkpoint(path: Path, spec: NetworkSpec, network: nn.Module, **state: Any) -> None:
    """Write atomically (temporary file + rename): an interrupted save leaves the previous file."""
    payload = {"format": CHECKPOINT_FORMAT, "architecture": ARCHITECTURE, "spec": asdict(spec)}
    payload |= {"state_dict": network.state_dict(), **state}
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    os.close(fd)
    torch.save(payload, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: Path, expect: NetworkSpec | None = None) -> tuple[NetworkSpec, dict[str, Any]]:
    """The spec and contents of a checkpoint, refusing files of another format or network."""
    if not path.is_file():
        raise CheckpointError(f"model file {path} does not exist; train one with `robot-app learn-robot`")
    data = _read(path)
    if not isinstance(data, dict) or data.get("format") != CHECKPOINT_FORMAT or "spec" not in data:
        raise CheckpointError(f"{path}: not a model file of this program (no checkpoint format {CHECKPOINT_FORMAT})")
    if data.get("architecture") != ARCHITECTURE:
        raise CheckpointError(f"{path}: a {data.get('architecture')} model, expected {ARCHITECTURE}")
    spec = NetworkSpec(data["spec"]["encoder"], data["spec"]["classes"], tuple(data["spec"]["input_size"]))
    if expect is not None and (spec.encoder, spec.classes) != (expect.encoder, expect.classes):
        raise CheckpointError(
            f"{path}: made for encoder {spec.encoder!r} with {spec.classes} classes, "
            f"the configuration asks for {expect.encoder!r} with {expect.classes}"
        )
    return spec, data


def network_from_checkpoint(path: Path, expect: NetworkSpec | None = None) -> tuple[NetworkSpec, PaddedNetwork, dict]:
    spec, data = load_checkpoint(path, expect)
    network = build_network(spec)
    try:
        network.load_state_dict(data["state_dict"])
    except RuntimeError as exc:
        raise CheckpointError(f"{path}: weights do not fit the network: {str(exc).splitlines()[0]}") from None
    return spec, network, data


def _read(path: Path) -> Any:
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for a damaged file
        raise CheckpointError(f"{path}: unreadable ({type(exc).__name__}: {str(exc)[:120]})") from None
