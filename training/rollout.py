"""Rollout collection: a plain function that takes the environments and the policies."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np

from arena.actions import split_action
from arena.env import ArenaEnv
from arena.observation import ObservationSpec

REWARD_PARTS = ("r_move", "r_shoot", "r_hit")


class Actor(Protocol):
    role: str
    reward_parts: tuple[str, ...]

    def act(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sampled actions ``[N]`` and their log-probabilities ``[N]``."""


class VecEnv:
    """N arena envs stepped in turn, reset when an episode ends, with episode statistics."""

    def __init__(self, n: int, obs: ObservationSpec, frame_skip: int, seed: int,
                 scenario: str = "basic") -> None:
        self.envs = [ArenaEnv(scenario, obs=obs, frame_skip=frame_skip) for _ in range(n)]
        self.seeds = np.random.default_rng([seed, 0x5EED])
        self.obs = np.stack([self._reset(e) for e in self.envs])
        self.finished: list[dict] = []

    def _reset(self, env: ArenaEnv) -> np.ndarray:
        return env.reset(seed=int(self.seeds.integers(2**31)))[0]

    def step(self, moves: np.ndarray, shots: np.ndarray):
        """Step every env; returns (reward parts ``[N, 3]``, terminated, truncated)."""
        n = len(self.envs)
        parts = np.zeros((n, len(REWARD_PARTS)))
        terminated = np.zeros(n, bool)
        truncated = np.zeros(n, bool)
        for k, env in enumerate(self.envs):
            obs, _, term, trunc, info = env.step((int(moves[k]), int(shots[k])))
            parts[k] = [info[p] for p in REWARD_PARTS]
            terminated[k], truncated[k] = term, trunc
            if term or trunc:
                record = info["record"]
                self.finished.append({"reward": record.reward, "killed": record.killed,
                                      "steps": record.steps, "shots": record.shots})
                obs = self._reset(env)
            self.obs[k] = obs
        return parts, terminated, truncated

    def close(self) -> None:
        for env in self.envs:
            env.close()


class Rollout(NamedTuple):
    obs: np.ndarray  # [T, N, C, H, W] the observation each action was chosen on
    actions: list[np.ndarray]  # per agent [T, N]
    logprobs: list[np.ndarray]  # per agent [T, N]
    rewards: list[np.ndarray]  # per agent [T, N], its own reward (unscaled)
    terminated: np.ndarray  # [T, N]
    truncated: np.ndarray  # [T, N]
    last_obs: np.ndarray  # [N, C, H, W] after the last step


def to_moves_shots(agents: Sequence[Actor], actions: list[np.ndarray]):
    """The env's (mover, shooter) actions from the agents' own."""
    if len(agents) == 1:
        return np.vectorize(split_action, otypes=[int, int])(actions[0])
    by_role = {a.role: x for a, x in zip(agents, actions, strict=True)}
    return by_role["mover"], by_role["shooter"]


def agent_reward(parts: np.ndarray, reward_parts: tuple[str, ...]) -> np.ndarray:
    """An agent's reward: the sum of the reward parts it is paid by."""
    idx = [REWARD_PARTS.index(p) for p in reward_parts]
    return parts[..., idx].sum(axis=-1)


def collect_rollout(envs: VecEnv, agents: Sequence[Actor], n_steps: int) -> Rollout:
    """Play ``n_steps`` steps in every env with the agents' sampled actions."""
    n = len(envs.envs)
    obs = np.zeros((n_steps, *envs.obs.shape), np.float32)
    actions = [np.zeros((n_steps, n), np.int64) for _ in agents]
    logprobs = [np.zeros((n_steps, n), np.float32) for _ in agents]
    rewards = [np.zeros((n_steps, n), np.float32) for _ in agents]
    terminated = np.zeros((n_steps, n), bool)
    truncated = np.zeros((n_steps, n), bool)
    for t in range(n_steps):
        obs[t] = envs.obs
        for k, agent in enumerate(agents):
            actions[k][t], logprobs[k][t] = agent.act(envs.obs)
        moves, shots = to_moves_shots(agents, [a[t] for a in actions])
        parts, terminated[t], truncated[t] = envs.step(moves, shots)
        for k, agent in enumerate(agents):
            rewards[k][t] = agent_reward(parts, agent.reward_parts)
    return Rollout(obs, actions, logprobs, rewards, terminated, truncated, envs.obs.copy())

