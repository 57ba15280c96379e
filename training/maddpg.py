"""MADDPG for discrete actions (Lowe et al., 2017, with Gumbel-softmax actors): a mover and
a shooter actor, and for each agent a centralised critic that sees both agents' actions.

Each critic is the paper's network with one output per joint action, Q_i(s, m, s') for
every (mover, shooter) pair; fed soft actions it is the bilinear form
``sum_ms p_mover[m] p_shooter[s] Q_i(s, m, s)``, so the actor's gradient flows through its
Gumbel-softmax sample. Both agents are paid the whole reward (``agents.TEAM``: MADDPG's
cooperative setting); the two actors are exported as a mover and a shooter.
"""

from __future__ import annotations

import copy

import torch
from torch.nn import functional as F

from arena.actions import ROLE_ACTIONS
from training.agents import AgentSpec
from training.config import TrainConfig
from training.learners import OffPolicy, Sampler
from training.networks import PaperNet
from training.replay import Transitions

N_MOVES, N_SHOTS = ROLE_ACTIONS["mover"], ROLE_ACTIONS["shooter"]


def joint_q(q_all: torch.Tensor, mover: torch.Tensor, shooter: torch.Tensor) -> torch.Tensor:
    """``Q(s, mover, shooter)`` for action distributions (or one-hots) ``[B, 3]``, ``[B, 2]``
    from the critic's ``[B, 6]`` outputs, ordered as the arena's joint actions (2 m + s)."""
    table = q_all.view(-1, N_MOVES, N_SHOTS)
    return torch.einsum("bms,bm,bs->b", table, mover, shooter)


class MADDPG(OffPolicy):
    def __init__(self, specs: tuple[AgentSpec, ...], cfg: TrainConfig) -> None:
        super().__init__(specs, cfg)
        shape = cfg.obs.shape
        self.roles = [s.role for s in specs]
        self.actor_nets = [PaperNet(shape, s.n_actions, out_gain=0.01) for s in specs]
        self.critics = [PaperNet(shape, N_MOVES * N_SHOTS) for _ in specs]
        self.actor_targets = [copy.deepcopy(n).requires_grad_(False) for n in self.actor_nets]
        self.critic_targets = [copy.deepcopy(n).requires_grad_(False) for n in self.critics]
        self.actor_opts = [torch.optim.Adam(n.parameters(), lr=cfg.lr, eps=1e-5)
                           for n in self.actor_nets]
        self.critic_opts = [torch.optim.Adam(n.parameters(), lr=cfg.lr, eps=1e-5)
                            for n in self.critics]
        for k, role in enumerate(self.roles):
            self.parts.update({f"{role}_actor": self.actor_nets[k],
                               f"{role}_critic": self.critics[k],
                               f"{role}_actor_target": self.actor_targets[k],
                               f"{role}_critic_target": self.critic_targets[k],
                               f"{role}_actor_opt": self.actor_opts[k],
                               f"{role}_critic_opt": self.critic_opts[k]})
        self.optimisers = [*self.actor_opts, *self.critic_opts]
        self.targets = [*zip(self.actor_targets, self.actor_nets, strict=True),
                        *zip(self.critic_targets, self.critics, strict=True)]
        self.actors = [Sampler(s, n) for s, n in zip(specs, self.actor_nets, strict=True)]

    def update(self, batch: Transitions) -> dict[str, float]:
        cfg = self.cfg
        taken = [F.one_hot(batch.actions[:, k], s.n_actions).float()
                 for k, s in enumerate(self.specs)]
        with torch.no_grad():
            next_p = [F.softmax(t(batch.next_obs), 1) for t in self.actor_targets]
        stats = {}
        for k, role in enumerate(self.roles):
            rewards = batch.rewards[:, k] * cfg.reward_scale
            with torch.no_grad():
                q_next = joint_q(self.critic_targets[k](batch.next_obs), *next_p)
                target = rewards + cfg.gamma * (1.0 - batch.dones) * q_next
            q_all = self.critics[k](batch.obs)
            q_loss = F.mse_loss(joint_q(q_all, *taken), target)
            self.step(self.critic_opts[k], self.critics[k].parameters(), q_loss)

            logits = self.actor_nets[k](batch.obs)
            own = F.gumbel_softmax(logits, tau=cfg.gumbel_tau, hard=True)
            acts = [own if j == k else taken[j] for j in range(len(self.specs))]
            actor_loss = -joint_q(q_all.detach(), *acts).mean() + 1e-3 * (logits ** 2).mean()
            self.step(self.actor_opts[k], self.actor_nets[k].parameters(), actor_loss)
            stats[f"{role}_q_loss"] = float(q_loss.detach())
            stats[f"{role}_policy_loss"] = float(actor_loss.detach())
        return stats

    def exports(self):
        return [(role, net, "logits") for role, net in zip(self.roles, self.actor_nets,
                                                              strict=True)]
