"""The replay buffer of the off-policy algorithms and their target-network update.

Observations are stacks of C frames, oldest first, and the next observation of a step that
did not end its game is the same stack moved on by one frame. The buffer therefore keeps
each observation (uint8: the config's ``frames = "uint8"``) and only the newest frame of the
next one: 5/4 of an observation per transition instead of 2.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch
from torch import nn


class Transitions(NamedTuple):
    obs: torch.Tensor  # [B, C, H, W] float32, 0-255
    actions: torch.Tensor  # [B, agents] int64
    rewards: torch.Tensor  # [B, agents] float32, each agent's own
    next_obs: torch.Tensor  # [B, C, H, W]
    dones: torch.Tensor  # [B] 1.0 where the game ended (kill or timeout)


class ReplayBuffer:
    """A ring of the last ``capacity`` transitions, sampled uniformly."""

    def __init__(self, capacity: int, obs_shape: tuple[int, int, int], agents: int) -> None:
        if capacity < 1:
            raise ValueError(f"buffer_size must be at least 1, got {capacity}")
        c, h, w = obs_shape
        self.capacity = capacity
        self.obs = np.zeros((capacity, c, h, w), np.uint8)
        self.next_frame = np.zeros((capacity, h, w), np.uint8)
        self.actions = np.zeros((capacity, agents), np.int64)
        self.rewards = np.zeros((capacity, agents), np.float32)
        self.dones = np.zeros(capacity, np.float32)
        self.pos = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def add(self, obs: np.ndarray, actions: np.ndarray, rewards: np.ndarray,
            next_frame: np.ndarray, dones: np.ndarray) -> None:
        """Add ``B`` transitions: ``obs [B,C,H,W]``, ``actions``/``rewards [B, agents]``,
        ``next_frame [B,H,W]`` (the newest frame of the next observation), ``dones [B]``."""
        as_uint8 = obs.astype(np.uint8)
        if not np.array_equal(as_uint8, obs):
            raise ValueError("the replay buffer stores uint8 frames: train with frames=uint8")
        idx = (self.pos + np.arange(len(obs))) % self.capacity
        self.obs[idx] = as_uint8
        self.next_frame[idx] = next_frame
        self.actions[idx] = actions
        self.rewards[idx] = rewards
        self.dones[idx] = dones
        self.pos = int((self.pos + len(obs)) % self.capacity)
        self.size = min(self.size + len(obs), self.capacity)

    def add_rollout(self, rollout) -> None:
        """Every step of a rollout ``[T, N]``: step t's next frame is the newest of t + 1's
        observation (or of the rollout's last), whatever it is when the game ended there."""
        nxt = np.concatenate([rollout.obs[1:], rollout.last_obs[None]])[:, :, -1]
        dones = rollout.terminated | rollout.truncated
        actions = np.stack(rollout.actions, axis=-1)
        rewards = np.stack(rollout.rewards, axis=-1)
        for t in range(len(rollout.obs)):
            self.add(rollout.obs[t], actions[t], rewards[t], nxt[t], dones[t])

    def sample(self, n: int, generator: torch.Generator) -> Transitions:
        idx = torch.randint(self.size, (n,), generator=generator).numpy()
        obs = self.obs[idx]
        next_obs = np.concatenate([obs[:, 1:], self.next_frame[idx][:, None]], axis=1)
        return Transitions(torch.from_numpy(obs.astype(np.float32)),
                           torch.from_numpy(self.actions[idx]),
                           torch.from_numpy(self.rewards[idx]),
                           torch.from_numpy(next_obs.astype(np.float32)),
                           torch.from_numpy(self.dones[idx]))

    def save(self, path: Path) -> None:
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "wb") as f:
            np.savez(f, obs=self.obs, next_frame=self.next_frame, actions=self.actions,
                     rewards=self.rewards, dones=self.dones,
                     pos_size=np.array([self.pos, self.size]))
        tmp.replace(path)

    def load(self, path: Path) -> None:
        with np.load(path, allow_pickle=False) as data:
            for key in ("obs", "next_frame", "actions", "rewards", "dones"):
                getattr(self, key)[:] = data[key]
            self.pos, self.size = (int(v) for v in data["pos_size"])


@torch.no_grad()
def update_target(target: nn.Module, online: nn.Module, tau: float) -> None:
    """``target <- tau * online + (1 - tau) * target``, parameter by parameter (tau = 1: a
    copy)."""
    for t, o in zip(target.parameters(), online.parameters(), strict=True):
        t.mul_(1.0 - tau).add_(o, alpha=tau)
