"""Returns and advantages: pure functions over ``[T, N]`` arrays (time, env)."""

from __future__ import annotations

import numpy as np


def next_values(values: np.ndarray, last_values: np.ndarray, terminated: np.ndarray,
                truncated: np.ndarray) -> np.ndarray:
    """V(s_{t+1}) for each step: 0 after a terminal step; after a timeout, the value of the
    state it ended in (``values[t]``, the last observation seen), since a timeout is not the
    end of the task; otherwise the value of the next observation (``last_values`` after the
    last step).
    """
    nxt = np.concatenate([values[1:], last_values[None]], axis=0)
    nxt = np.where(truncated, values, nxt)
    return np.where(terminated, 0.0, nxt)


def gae(rewards: np.ndarray, values: np.ndarray, next_vals: np.ndarray, dones: np.ndarray,
        gamma: float, lam: float) -> tuple[np.ndarray, np.ndarray]:
    """Generalised advantage estimates and critic targets.

    delta_t = r_t + gamma * V(s_{t+1}) - V(s_t)
    A_t = delta_t + gamma * lam * (1 - done_t) * A_{t+1}
    Returns ``(advantages, returns)`` with ``returns = advantages + values``.
    """
    deltas = rewards + gamma * next_vals - values
    adv = np.zeros_like(deltas)
    running = np.zeros(deltas.shape[1:], dtype=deltas.dtype)
    for t in range(len(deltas) - 1, -1, -1):
        running = deltas[t] + gamma * lam * (1.0 - dones[t]) * running
        adv[t] = running
    return adv, adv + values


def discounted_returns(rewards: np.ndarray, dones: np.ndarray, last_values: np.ndarray,
                       gamma: float) -> np.ndarray:
    """n-step returns R_t = r_t + gamma * (1 - done_t) * R_{t+1}, bootstrapped from
    ``last_values`` after the last step."""
    out = np.zeros_like(rewards)
    running = last_values.astype(rewards.dtype)
    for t in range(len(rewards) - 1, -1, -1):
        running = rewards[t] + gamma * (1.0 - dones[t]) * running
        out[t] = running
    return out
