"""The action contract: mover {stay, left, right} x shooter {hold, shoot} -> one joint action."""

from __future__ import annotations

import numpy as np

MOVER_ACTIONS = ("stay", "left", "right")
SHOOTER_ACTIONS = ("hold", "shoot")
N_MOVER = len(MOVER_ACTIONS)
N_SHOOTER = len(SHOOTER_ACTIONS)
N_JOINT = N_MOVER * N_SHOOTER
ROLE_ACTIONS = {"mover": N_MOVER, "shooter": N_SHOOTER, "joint": N_JOINT}


def joint_action(mover: int, shooter: int) -> int:
    """The joint action index ``2 * mover + shooter``."""
    return N_SHOOTER * mover + shooter


def split_action(joint: int) -> tuple[int, int]:
    """(mover, shooter) of a joint action index."""
    return divmod(joint, N_SHOOTER)


def buttons(joint: int) -> list[int]:
    """Button states [MOVE_LEFT, MOVE_RIGHT, ATTACK] for a joint action."""
    mover, shooter = split_action(joint)
    return [int(mover == 1), int(mover == 2), int(shooter == 1)]


JOINT_BUTTONS = tuple(buttons(a) for a in range(N_JOINT))


def joint_name(joint: int) -> str:
    """Human name of a joint action, e.g. ``left+shoot``."""
    mover, shooter = split_action(joint)
    return f"{MOVER_ACTIONS[mover]}+{SHOOTER_ACTIONS[shooter]}"


def softmax(x: np.ndarray) -> np.ndarray:
    """Softmax over the last axis, stable for large logits."""
    z = np.exp(x - np.max(x, axis=-1, keepdims=True))
    return z / np.sum(z, axis=-1, keepdims=True)
