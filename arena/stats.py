"""Statistics of game rewards: small pure functions over arrays, with a fixed random state."""

from __future__ import annotations

import numpy as np
import pandas as pd

BOOTSTRAP_SAMPLES = 2000
BOOTSTRAP_SEED = 0


def bootstrap_ci(values, confidence: float = 0.95, samples: int = BOOTSTRAP_SAMPLES,
                 seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean; (nan, nan) for no values."""
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        return (float("nan"), float("nan"))
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(samples, x.size))].mean(axis=1)
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(means, [alpha, 1.0 - alpha])
    return (float(lo), float(hi))


def summarise(rows: pd.DataFrame) -> pd.DataFrame:
    """One line per entrant: games, mean ± std, 95% CI, median, kill rate, steps, shots, ammo,
    and rank by mean reward (1 is best; the privileged oracle takes part in the ranking but
    is marked wherever it is shown)."""
    columns = ["entrant", "kind", "privileged", "games", "mean", "std", "ci_low", "ci_high",
               "median", "kill_rate", "steps", "shots", "ammo_left", "rank"]
    if rows.empty:
        return pd.DataFrame(columns=columns)
    out = []
    for (entrant, kind, privileged), g in rows.groupby(["entrant", "kind", "privileged"],
                                                       sort=False):
        reward = g["reward"].to_numpy(dtype=np.float64)
        lo, hi = bootstrap_ci(reward)
        out.append({
            "entrant": entrant,
            "kind": kind,
            "privileged": bool(privileged),
            "games": len(g),
            "mean": reward.mean(),
            "std": reward.std(ddof=1) if len(reward) > 1 else 0.0,
            "ci_low": lo,
            "ci_high": hi,
            "median": float(np.median(reward)),
            "kill_rate": g["killed"].mean(),
            "steps": g["steps"].mean(),
            "shots": g["shots"].mean(),
            "ammo_left": g["ammo_left"].mean(),
        })
    table = pd.DataFrame(out).sort_values("mean", ascending=False, kind="stable")
    table["rank"] = table["mean"].rank(ascending=False, method="min").astype(int)
    return table.reset_index(drop=True)[columns]
