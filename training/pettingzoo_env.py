"""The two-agent view of Basic as a PettingZoo ``ParallelEnv``: a mover and a shooter see
the same screen, act at once, and are paid their own parts of the reward (``agents.py``)."""

from __future__ import annotations

import functools

from gymnasium import spaces
from pettingzoo import ParallelEnv

from arena.env import ArenaEnv
from arena.observation import ObservationSpec
from training.agents import SPLIT


class MoverShooterEnv(ParallelEnv):
    metadata = {"name": "arena_mover_shooter_v0", "render_modes": []}

    def __init__(self, scenario: str = "basic", obs: ObservationSpec | None = None,
                 frame_skip: int | None = None) -> None:
        self.env = ArenaEnv(scenario, obs=obs, frame_skip=frame_skip)
        self.possible_agents = [a.role for a in SPLIT]
        self.agents: list[str] = []
        self._parts = {a.role: a.reward_parts for a in SPLIT}
        self.render_mode = None

    @functools.cache  # noqa: B019 - PettingZoo's documented pattern
    def observation_space(self, agent: str) -> spaces.Space:
        return self.env.observation_space

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> spaces.Space:
        return spaces.Discrete(int(self.env.action_space.nvec[self.possible_agents.index(agent)]))

    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        return {a: obs for a in self.agents}, {a: dict(info) for a in self.agents}

    def step(self, actions: dict):
        obs, _, terminated, truncated, info = self.env.step(
            (int(actions["mover"]), int(actions["shooter"])))
        rewards = {a: float(sum(info[p] for p in self._parts[a])) for a in self.agents}
        observations = {a: obs for a in self.agents}
        terminations = {a: terminated for a in self.agents}
        truncations = {a: truncated for a in self.agents}
        infos = {a: dict(info) for a in self.agents}
        if terminated or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def close(self) -> None:
        self.env.close()
