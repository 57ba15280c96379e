"""The two shapes of learner the algorithms share.

A learner owns the networks of an algorithm and is driven by the loop in ``core.py``: it
hands the loop its ``actors`` (what plays the rollouts), learns from each rollout, and names
the networks that are exported. ``OnPolicy`` learns from the rollout itself (PPO, A2C: each
agent's advantages on its own reward, then the agent's update step); ``OffPolicy`` adds the
rollout to a replay buffer and makes gradient steps on samples of it (DQN, SAC, MADDPG:
each supplies only ``update``, its networks and the targets they follow).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.distributions import Categorical

from training.advantages import gae, next_values
from training.agents import AgentSpec
from training.config import TrainConfig
from training.optim import optimise, set_lr
from training.ppo import Batch
from training.replay import ReplayBuffer, Transitions, update_target


class OnPolicy:
    """Agents that each own an actor and a critic (``ppo.ActorCritic``) and an update step."""

    def __init__(self, specs: tuple[AgentSpec, ...], cfg: TrainConfig, agent_cls: type) -> None:
        self.cfg = cfg
        self.agents = [agent_cls(s, cfg) for s in specs]
        self.actors = self.agents
        self.rollout_steps = cfg.rollout

    def set_progress(self, env_steps: int, lr: float) -> None:
        for agent in self.agents:
            agent.set_lr(lr)

    def learn(self, rollout, generator: torch.Generator) -> dict[str, float]:
        """Each agent's advantages on its own reward, then its update step."""
        cfg = self.cfg
        t, n = rollout.terminated.shape
        obs = torch.from_numpy(rollout.obs.reshape(t * n, *rollout.obs.shape[2:]))
        dones = (rollout.terminated | rollout.truncated).astype(np.float32)
        stats = {}
        for k, agent in enumerate(self.agents):
            values = agent.values(obs.numpy()).reshape(t, n)
            last = agent.values(rollout.last_obs)
            nxt = next_values(values, last, rollout.terminated, rollout.truncated)
            rewards = rollout.rewards[k] * cfg.reward_scale
            adv, ret = gae(rewards, values, nxt, dones, cfg.gamma, cfg.gae_lambda)
            batch = Batch(obs, torch.from_numpy(rollout.actions[k].reshape(-1)),
                          torch.from_numpy(rollout.logprobs[k].reshape(-1)),
                          torch.from_numpy(adv.reshape(-1).astype(np.float32)),
                          torch.from_numpy(ret.reshape(-1).astype(np.float32)))
            for key, value in agent.update(batch, generator).items():
                stats[f"{agent.role}_{key}"] = value
        return stats

    def exports(self) -> list[tuple[str, nn.Module, str]]:
        return [(a.role, a.actor, "logits") for a in self.agents]

    def state_dict(self) -> dict:
        return {"agents": [a.state_dict() for a in self.agents]}

    def load_state_dict(self, state: dict) -> None:
        for agent, st in zip(self.agents, state["agents"], strict=True):
            agent.load_state_dict(st)

    def save_extra(self, run_dir: Path) -> None:
        pass

    def load_extra(self, run_dir: Path) -> None:
        pass


class Sampler:
    """A rollout actor that samples from a network's logits (a Gumbel-max sample is the same
    draw, so this serves MADDPG's Gumbel-softmax actors as well as SAC's)."""

    def __init__(self, spec: AgentSpec, net: nn.Module) -> None:
        self.role, self.reward_parts, self.net = spec.role, spec.reward_parts, net

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dist = Categorical(logits=self.net(torch.from_numpy(obs)))
        action = dist.sample()
        return action.numpy(), dist.log_prob(action).numpy()


class OffPolicy:
    """A replay buffer, gradient steps on uniform samples of it, and target networks.

    A subclass builds its networks, lists every module and optimiser to checkpoint in
    ``self.parts`` (a dict), its optimisers in ``self.optimisers``, the (target, online)
    pairs in ``self.targets``, its rollout actors in ``self.actors``, and implements
    ``update(transitions) -> stats`` and ``exports()``.
    """

    def __init__(self, specs: tuple[AgentSpec, ...], cfg: TrainConfig) -> None:
        self.cfg = cfg
        self.specs = specs
        self.buffer = ReplayBuffer(cfg.buffer_size, cfg.obs.shape, len(specs))
        self.rollout_steps = cfg.rollout
        self.env_steps = 0
        self.gradient_updates = 0
        self.parts: dict = {}
        self.optimisers: list[torch.optim.Optimizer] = []
        self.targets: list[tuple[nn.Module, nn.Module]] = []

    def set_progress(self, env_steps: int, lr: float) -> None:
        self.env_steps = env_steps
        set_lr(self.optimisers, lr)

    def learn(self, rollout, generator: torch.Generator) -> dict[str, float]:
        cfg = self.cfg
        self.buffer.add_rollout(rollout)
        if len(self.buffer) < max(cfg.learning_starts, cfg.minibatch):
            return {}
        totals: dict[str, float] = {}
        for _ in range(cfg.gradient_steps):
            for key, value in self.update(self.buffer.sample(cfg.minibatch, generator)).items():
                totals[key] = totals.get(key, 0.0) + value
            self.gradient_updates += 1
            if self.gradient_updates % cfg.target_every == 0:
                for target, online in self.targets:
                    update_target(target, online, cfg.tau)
        return {k: v / cfg.gradient_steps for k, v in totals.items()}

    def update(self, batch: Transitions) -> dict[str, float]:
        raise NotImplementedError

    def exports(self) -> list[tuple[str, nn.Module, str]]:
        raise NotImplementedError

    def step(self, opt: torch.optim.Optimizer, params, loss: torch.Tensor) -> None:
        optimise(opt, params, loss, self.cfg.max_grad_norm)

    def state_dict(self) -> dict:
        return {"parts": {k: v.state_dict() for k, v in self.parts.items()},
                "gradient_updates": self.gradient_updates}

    def load_state_dict(self, state: dict) -> None:
        for k, v in state["parts"].items():
            self.parts[k].load_state_dict(v)
        self.gradient_updates = state["gradient_updates"]

    def save_extra(self, run_dir: Path) -> None:
        self.buffer.save(run_dir / "buffer.npz")

    def load_extra(self, run_dir: Path) -> None:
        path = run_dir / "buffer.npz"
        if path.exists():
            self.buffer.load(path)


class Temperature(nn.Module):
    """A learnable log-temperature (SAC's alpha), a module so it checkpoints like one."""

    def __init__(self, value: float) -> None:
        super().__init__()
        self.log_alpha = nn.Parameter(torch.tensor(float(np.log(value))))

    @property
    def alpha(self) -> torch.Tensor:
        return self.log_alpha.exp()
