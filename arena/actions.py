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


def role_values(joint_values: np.ndarray, output: str, role: str) -> np.ndarray:
    """A joint policy's outputs ``[..., 6]`` as one role's outputs ``[..., 3]`` or ``[..., 2]``.

    logits: softmax, sum the probabilities over the other agent's actions, and return the
    log of that marginal (so a softmax of the result gives the marginal back). q_values: the
    maximum over the other agent's actions.
    """
    table = joint_values.reshape(*joint_values.shape[:-1], N_MOVER, N_SHOOTER)
    other = -1 if role == "mover" else -2
    if role not in ("mover", "shooter"):
        raise ValueError(f"a joint policy can stand in for mover or shooter, not {role!r}")
    if output == "q_values":
        return table.max(axis=other)
    probs = softmax(joint_values.astype(np.float64)).reshape(table.shape)
    return np.log(probs.sum(axis=other))
