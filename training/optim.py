"""The optimiser steps every learner shares: the learning-rate schedule and one clipped step."""

from __future__ import annotations

import torch
from torch import nn


def scheduled_lr(cfg, frac: float) -> float:
    """The learning rate after ``frac`` of the run: linear from ``lr`` to ``lr_end``."""
    return cfg.lr + frac * (cfg.lr_end - cfg.lr)


def set_lr(optimisers, lr: float) -> None:
    for opt in optimisers:
        for group in opt.param_groups:
            group["lr"] = lr


def optimise(opt: torch.optim.Optimizer, params, loss: torch.Tensor, max_grad_norm: float) -> None:
    """One step of ``opt`` on ``loss``, the gradient norm of ``params`` clipped."""
    opt.zero_grad(set_to_none=True)
    loss.backward()
    nn.utils.clip_grad_norm_(params, max_grad_norm)
    opt.step()
