"""A Gymnasium env over one ViZDoom game: the mover and the shooter as one MultiDiscrete action.

Observations come from the shared pipeline (``arena.observation``), so training sees exactly
what the arena shows a policy with the same declarations. Each step's info splits the reward
into the parts the two agents are paid by: ``r_move`` (the per-tic living cost), ``r_shoot``
(the cost of the shots fired) and ``r_hit`` (the kill reward).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from arena.actions import N_MOVER, N_SHOOTER, joint_action
from arena.engine import Engine
from arena.observation import FrameStack, ObservationSpec
from arena.scenarios import load_scenario


class ArenaEnv(gym.Env):
    """ViZDoom scenario as a Gymnasium env with actions ``MultiDiscrete([3, 2])``.

    ``reset(seed=s)`` seeds the engine with ``s`` immediately before the episode starts, so
    the episode is the one the arena plays for seed ``s``. Without a seed, the next seed is
    drawn from the env's own RNG (seeded by the last explicit seed). A timeout is
    ``truncated``; a kill is ``terminated``. A finished episode's info holds its ``record``.
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: str = "basic", obs: ObservationSpec | None = None,
                 frame_skip: int | None = None) -> None:
        self.scenario = load_scenario(scenario)
        self.spec_obs = obs or ObservationSpec()
        self.frame_skip = frame_skip or self.scenario.frame_skip
        self.observation_space = spaces.Box(0.0, 255.0, self.spec_obs.shape, np.float32)
        self.action_space = spaces.MultiDiscrete([N_MOVER, N_SHOOTER])
        self._engine: Engine | None = None
        self._stack = FrameStack(self.spec_obs)
        self._obs = np.zeros(self.spec_obs.shape, np.float32)

    @property
    def engine(self) -> Engine:
        if self._engine is None:
            self._engine = Engine(self.scenario, self.spec_obs.screen)
        return self._engine

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**32))
        screen = self.engine.new_episode(seed)
        self._obs = self._stack.reset(screen).copy()
        return self._obs, {"seed": seed}

    def step(self, action):
        engine = self.engine
        reward = float(engine.step(joint_action(int(action[0]), int(action[1])),
                                   self.frame_skip))
        r_shoot = self.scenario.shot_reward * engine.step_shots
        r_hit = self.scenario.kill_reward * engine.step_kills
        info = {"r_move": reward - r_shoot - r_hit, "r_shoot": r_shoot, "r_hit": r_hit}
        terminated = truncated = False
        if engine.finished:
            record = engine.record()
            truncated = record.timed_out
            terminated = not truncated
            info["record"] = record
        else:
            self._obs = self._stack.push(engine.screen()).copy()
        return self._obs, reward, terminated, truncated, info

    def close(self) -> None:
        if self._engine is not None:
            self._engine.close()
            self._engine = None
