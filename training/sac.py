"""SAC for discrete actions (Christodoulou, 2019) on the 6 joint actions: an actor, twin Q
networks with their targets, and an automatically tuned entropy temperature. Expectations
over actions are exact sums over the 6 probabilities; the actor is exported."""

from __future__ import annotations

import copy
import math

import torch
from torch.nn import functional as F

from training.agents import AgentSpec
from training.config import TrainConfig
from training.learners import OffPolicy, Sampler, Temperature
from training.networks import PaperNet
from training.replay import Transitions


class SAC(OffPolicy):
    def __init__(self, specs: tuple[AgentSpec, ...], cfg: TrainConfig) -> None:
        super().__init__(specs, cfg)
        (spec,) = specs
        shape, n = cfg.obs.shape, spec.n_actions
        self.actor = PaperNet(shape, n, out_gain=0.01)
        self.q1, self.q2 = PaperNet(shape, n), PaperNet(shape, n)
        self.q1_target = copy.deepcopy(self.q1).requires_grad_(False)
        self.q2_target = copy.deepcopy(self.q2).requires_grad_(False)
        self.temperature = Temperature(cfg.alpha)
        self.target_entropy = cfg.target_entropy * math.log(n)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr, eps=1e-5)
        self.q_params = [*self.q1.parameters(), *self.q2.parameters()]
        self.q_opt = torch.optim.Adam(self.q_params, lr=cfg.lr, eps=1e-5)
        self.alpha_opt = torch.optim.Adam(self.temperature.parameters(), lr=cfg.lr, eps=1e-5)
        self.parts = {"actor": self.actor, "q1": self.q1, "q2": self.q2,
                      "q1_target": self.q1_target, "q2_target": self.q2_target,
                      "temperature": self.temperature, "actor_opt": self.actor_opt,
                      "q_opt": self.q_opt, "alpha_opt": self.alpha_opt}
        self.optimisers = [self.actor_opt, self.q_opt, self.alpha_opt]
        self.targets = [(self.q1_target, self.q1), (self.q2_target, self.q2)]
        self.actors = [Sampler(spec, self.actor)]

    def update(self, batch: Transitions) -> dict[str, float]:
        cfg = self.cfg
        alpha = self.temperature.alpha.detach()
        rewards = batch.rewards[:, 0] * cfg.reward_scale
        with torch.no_grad():
            logits = self.actor(batch.next_obs)
            p, logp = F.softmax(logits, 1), F.log_softmax(logits, 1)
            q_next = torch.min(self.q1_target(batch.next_obs), self.q2_target(batch.next_obs))
            v_next = (p * (q_next - alpha * logp)).sum(1)
            target = rewards + cfg.gamma * (1.0 - batch.dones) * v_next
        q1_all, q2_all = self.q1(batch.obs), self.q2(batch.obs)
        a = batch.actions[:, :1]
        q_loss = (F.mse_loss(q1_all.gather(1, a).squeeze(1), target)
                  + F.mse_loss(q2_all.gather(1, a).squeeze(1), target))
        self.step(self.q_opt, self.q_params, q_loss)

        logits = self.actor(batch.obs)
        p, logp = F.softmax(logits, 1), F.log_softmax(logits, 1)
        q_min = torch.min(q1_all, q2_all).detach()
        actor_loss = (p * (alpha * logp - q_min)).sum(1).mean()
        self.step(self.actor_opt, self.actor.parameters(), actor_loss)

        entropy = -(p.detach() * logp.detach()).sum(1).mean()
        alpha_loss = self.temperature.log_alpha * (entropy - self.target_entropy)
        self.step(self.alpha_opt, self.temperature.parameters(), alpha_loss)
        return {"joint_q_loss": float(q_loss.detach()),
                "joint_policy_loss": float(actor_loss.detach()),
                "joint_entropy": float(entropy), "alpha": float(alpha)}

    def exports(self):
        return [("joint", self.actor, "logits")]
