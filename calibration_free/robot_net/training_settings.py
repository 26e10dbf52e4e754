"""How the robot network is trained, apart from the trainer itself: the configuration reads these
without loading torch."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from calibration_free.settings import Settings


class TrainSettings(Settings):
    """The optimiser, its schedule, and how long a call trains."""

    steps: int = Field(1100, gt=0, description="optimiser steps of a full run")
    batch_size: int = Field(8, gt=0, description="samples per step, over all processes under torchrun")
    learning_rate: float = Field(1.0e-3, gt=0.0, description="Adam's initial learning rate, decayed polynomially to 0")
    poly_power: float = Field(0.9, gt=0.0, description="unitless, exponent of the polynomial decay")
    precision: Literal["auto", "bf16", "fp32"] = Field(
        "auto",
        description="bf16: the forward pass under CPU autocast (about 2x the steps/s with AVX512-BF16 or AMX, ~7x "
        "slower without: emulated); auto: bf16 where the CPU computes it natively, else fp32",
    )
    workers: int = Field(1, ge=0, description="data-loader processes synthesising samples, per training process")
    checkpoint_every: int = Field(100, gt=0, description="steps between checkpoints")
    time_budget_s: float | None = Field(
        1200.0, gt=0.0, description="s of wall time per call, then checkpoint and stop (resume continues); null = none"
    )
