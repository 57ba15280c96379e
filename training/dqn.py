"""DQN on the 6 joint actions: a Q network and its target, Huber loss on one-step targets,
epsilon-greedy exploration decaying linearly. Exported with ``arena.output = q_values``."""

from __future__ import annotations

import copy

import numpy as np
import torch
from torch.nn import functional as F

from training.agents import AgentSpec
from training.config import TrainConfig
from training.learners import OffPolicy
from training.networks import PaperNet
from training.replay import Transitions


def epsilon(cfg: TrainConfig, env_steps: int) -> float:
    """The exploration rate after ``env_steps``: linear from eps_start to eps_end over the
    first eps_fraction of the run, then flat."""
    span = max(cfg.eps_fraction * cfg.steps, 1.0)
    frac = min(env_steps / span, 1.0)
    return cfg.eps_start + frac * (cfg.eps_end - cfg.eps_start)


class EpsilonGreedy:
    def __init__(self, spec: AgentSpec, learner: DQN) -> None:
        self.role, self.reward_parts, self.learner = spec.role, spec.reward_parts, learner

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = self.learner.q(torch.from_numpy(obs))
        n, k = q.shape
        explore = torch.rand(n) < epsilon(self.learner.cfg, self.learner.env_steps)
        action = torch.where(explore, torch.randint(k, (n,)), q.argmax(1))
        return action.numpy(), np.zeros(n, np.float32)


class DQN(OffPolicy):
    def __init__(self, specs: tuple[AgentSpec, ...], cfg: TrainConfig) -> None:
        super().__init__(specs, cfg)
        (spec,) = specs
        self.q = PaperNet(cfg.obs.shape, spec.n_actions)
        self.q_target = copy.deepcopy(self.q).requires_grad_(False)
        self.opt = torch.optim.Adam(self.q.parameters(), lr=cfg.lr, eps=1e-5)
        self.parts = {"q": self.q, "q_target": self.q_target, "opt": self.opt}
        self.optimisers = [self.opt]
        self.targets = [(self.q_target, self.q)]
        self.actors = [EpsilonGreedy(spec, self)]

    def update(self, batch: Transitions) -> dict[str, float]:
        cfg = self.cfg
        rewards = batch.rewards[:, 0] * cfg.reward_scale
        with torch.no_grad():
            best_next = self.q_target(batch.next_obs).max(1).values
            target = rewards + cfg.gamma * (1.0 - batch.dones) * best_next
        q = self.q(batch.obs).gather(1, batch.actions[:, :1]).squeeze(1)
        loss = F.smooth_l1_loss(q, target)
        self.step(self.opt, self.q.parameters(), loss)
        return {"joint_q_loss": float(loss.detach()), "joint_q_mean": float(q.detach().mean()),
                "epsilon": epsilon(cfg, self.env_steps)}

    def exports(self):
        return [("joint", self.q, "q_values")]
