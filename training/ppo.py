"""PPO's update step for one agent with its own actor and critic (the paper's networks)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch
from torch import nn
from torch.distributions import Categorical

from training.agents import AgentSpec
from training.config import TrainConfig
from training.networks import PaperNet
from training.optim import optimise, set_lr


class Batch(NamedTuple):
    obs: torch.Tensor  # [B, C, H, W]
    actions: torch.Tensor  # [B]
    logprobs: torch.Tensor  # [B]
    advantages: torch.Tensor  # [B]
    returns: torch.Tensor  # [B]


class ActorCritic:
    """An actor and a critic network, each with its own Adam optimiser."""

    def __init__(self, spec: AgentSpec, cfg: TrainConfig) -> None:
        self.spec = spec
        self.role = spec.role
        self.reward_parts = spec.reward_parts
        self.cfg = cfg
        shape = cfg.obs.shape
        self.actor = PaperNet(shape, spec.n_actions, out_gain=0.01)
        self.critic = PaperNet(shape, 1)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr, eps=1e-5)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=cfg.lr, eps=1e-5)

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dist = Categorical(logits=self.actor(torch.from_numpy(obs)))
        action = dist.sample()
        return action.numpy(), dist.log_prob(action).numpy()

    @torch.no_grad()
    def values(self, obs: np.ndarray, chunk: int = 1024) -> np.ndarray:
        x = torch.from_numpy(obs)
        return torch.cat([self.critic(x[i:i + chunk]).squeeze(-1)
                          for i in range(0, len(x), chunk)]).numpy()

    def set_lr(self, lr: float) -> None:
        set_lr((self.actor_opt, self.critic_opt), lr)

    def _step(self, opt: torch.optim.Optimizer, net: nn.Module, loss: torch.Tensor) -> None:
        optimise(opt, net.parameters(), loss, self.cfg.max_grad_norm)

    def state_dict(self) -> dict:
        return {k: getattr(self, k).state_dict()
                for k in ("actor", "critic", "actor_opt", "critic_opt")}

    def load_state_dict(self, state: dict) -> None:
        for k, v in state.items():
            getattr(self, k).load_state_dict(v)


class PPOAgent(ActorCritic):
    def update(self, batch: Batch, generator: torch.Generator) -> dict[str, float]:
        """``epochs`` passes of clipped-surrogate and MSE-critic steps over the batch."""
        cfg = self.cfg
        n = len(batch.actions)
        stats = {"policy_loss": 0.0, "value_loss": 0.0, "entropy": 0.0, "clip_frac": 0.0}
        count = 0
        for _ in range(cfg.epochs):
            order = torch.randperm(n, generator=generator)
            for start in range(0, n, cfg.minibatch):
                idx = order[start:start + cfg.minibatch]
                adv = batch.advantages[idx]
                adv = (adv - adv.mean()) / (adv.std() + 1e-8) if len(idx) > 1 else adv
                dist = Categorical(logits=self.actor(batch.obs[idx]))
                ratio = torch.exp(dist.log_prob(batch.actions[idx]) - batch.logprobs[idx])
                surrogate = torch.min(ratio * adv,
                                      torch.clamp(ratio, 1 - cfg.clip, 1 + cfg.clip) * adv)
                entropy = dist.entropy().mean()
                policy_loss = -surrogate.mean() - cfg.entropy * entropy
                self._step(self.actor_opt, self.actor, policy_loss)
                value = self.critic(batch.obs[idx]).squeeze(-1)
                value_loss = 0.5 * ((value - batch.returns[idx]) ** 2).mean()
                self._step(self.critic_opt, self.critic, value_loss)
                stats["policy_loss"] += float(policy_loss.detach())
                stats["value_loss"] += float(value_loss.detach())
                stats["entropy"] += float(entropy.detach())
                stats["clip_frac"] += float(((ratio.detach() - 1).abs() > cfg.clip).float().mean())
                count += 1
        return {k: v / count for k, v in stats.items()}
