"""The scripted, privileged player: it reads object positions the policies never see.

Basic's player faces the monster along +x and strafes along y. Strafing follows Doom's
physics, measured on the engine: each tic a held move button adds ``THRUST`` to the sideways
velocity, the player moves by the velocity, then friction scales it by ``FRICTION``. The
pistol fires on the fourth tic after the attack button goes down, from where the player stands
at the end of the decision step that pressed it. So the oracle simulates each move for one step
ahead and shoots when that lands the player in line with the monster; otherwise it searches a
few steps ahead for the quickest way to get in line.
"""

from __future__ import annotations

import itertools

from arena.actions import joint_action

THRUST = 0.75
FRICTION = 0.90625
FIRE_DELAY = 4  # tics from pressing attack to the shot
HIT_TOLERANCE = 30.5  # map units either side of the monster's centre (its radius is 31)
SEARCH_DEPTH = 3
MOVES = (0, 1, 2)  # stay, left (+y), right (-y)
_DIRECTION = {0: 0.0, 1: 1.0, 2: -1.0}


def simulate(y: float, v: float, move: int, tics: int) -> tuple[float, float]:
    """Sideways position and velocity after holding ``move`` for ``tics`` tics."""
    thrust = THRUST * _DIRECTION[move]
    for _ in range(tics):
        v += thrust
        y += v
        v *= FRICTION
    return y, v


def aim_point(y: float, v: float, move: int, frame_skip: int) -> float:
    """Where the shot goes if attack is pressed now with ``move``: the position FIRE_DELAY
    tics on, holding ``move`` for this step and coasting after it."""
    held = min(frame_skip, FIRE_DELAY)
    y, v = simulate(y, v, move, held)
    return simulate(y, v, 0, FIRE_DELAY - held)[0]


def plan(y: float, v: float, target: float, frame_skip: int) -> tuple[int, bool]:
    """(move, shoot) for this step, bringing the player in line with ``target`` soonest."""
    best = None
    for move in MOVES:
        miss = abs(aim_point(y, v, move, frame_skip) - target)
        if miss < HIT_TOLERANCE and (best is None or miss < best[0]):
            best = (miss, move)
    if best is not None:
        return best[1], True
    for depth in range(1, SEARCH_DEPTH + 1):
        scored = []
        for seq in itertools.product(MOVES, repeat=depth + 1):
            py, pv = y, v
            for move in seq[:-1]:
                py, pv = simulate(py, pv, move, frame_skip)
            miss = abs(aim_point(py, pv, seq[-1], frame_skip) - target)
            if miss < HIT_TOLERANCE:
                scored.append((miss, seq[0]))
        if scored:
            return min(scored)[1], False
    # Far away: head for the target, braking when the glide alone would carry us there.
    glide = y + v * FRICTION / (1.0 - FRICTION)
    return (1 if target > glide else 2), False


class Oracle:
    """Stateful per game: after a shot it holds fire until the shot could have landed."""

    def __init__(self, frame_skip: int) -> None:
        self.frame_skip = frame_skip
        self.cooldown = 0

    def reset(self) -> None:
        self.cooldown = 0

    def act(self, objects) -> int:
        player = next(o for o in objects if o.name == "DoomPlayer")
        monsters = [o for o in objects if o.category == "Monster"]
        if not monsters:
            return joint_action(0, 0)
        target = min(monsters, key=lambda o: abs(o.position_y - player.position_y))
        move, shoot = plan(player.position_y, player.velocity_y, target.position_y,
                           self.frame_skip)
        if self.cooldown > 0:
            self.cooldown -= 1
            shoot = False
        if shoot:
            self.cooldown = -(-2 * FIRE_DELAY // self.frame_skip)
        return joint_action(move, int(shoot))
