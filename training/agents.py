"""Who learns in each algorithm: the agents, their action spaces and the rewards they get.

MA-PPO splits Basic's reward (106 per kill, -5 per shot, -1 per tic) into the parts the
arena's env reports each step: ``r_hit`` (the kill reward), ``r_shoot`` (the shot cost) and
``r_move`` (the per-tic living cost, which is what moving about costs in time). The mover
is paid ``r_move + r_hit`` and the shooter ``r_shoot + r_hit``, as in the paper; a
single-agent algorithm is paid the whole reward.
"""

from __future__ import annotations

from dataclasses import dataclass

from arena.actions import ROLE_ACTIONS


@dataclass(frozen=True)
class AgentSpec:
    role: str  # joint | mover | shooter
    reward_parts: tuple[str, ...]

    @property
    def n_actions(self) -> int:
        return ROLE_ACTIONS[self.role]


JOINT = (AgentSpec("joint", ("r_move", "r_shoot", "r_hit")),)
SPLIT = (AgentSpec("mover", ("r_move", "r_hit")), AgentSpec("shooter", ("r_shoot", "r_hit")))
# Both agents paid the whole reward (MADDPG's cooperative setting): with only its own part,
# MADDPG's shooter pays nothing for waiting, and its greedy policy kept falling back to
# "never shoot" (measured: 3 of the last 11 evaluations of a 100k-step run scored -300).
TEAM = (AgentSpec("mover", ("r_move", "r_shoot", "r_hit")),
        AgentSpec("shooter", ("r_move", "r_shoot", "r_hit")))
