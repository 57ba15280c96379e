"""Statistics of game rewards: small pure functions over arrays, with a fixed random state."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

BOOTSTRAP_SAMPLES = 2000
BOOTSTRAP_SEED = 0


def bootstrap_ci(values, confidence: float = 0.95, samples: int = BOOTSTRAP_SAMPLES,
                 seed: int = BOOTSTRAP_SEED, statistic=None) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean (or of ``statistic``, a function of one
    resample); (nan, nan) for no values."""
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        return (float("nan"), float("nan"))
    rng = np.random.default_rng(seed)
    resamples = x[rng.integers(0, x.size, size=(samples, x.size))]
    if statistic is None:
        means = resamples.mean(axis=1)
    else:
        means = np.array([statistic(r) for r in resamples])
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


def paired_difference(a, b, confidence: float = 0.95, samples: int = BOOTSTRAP_SAMPLES,
                      seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """Mean of ``a - b`` over the same games and its paired bootstrap interval (the games are
    resampled together, so the spread of the spawns cancels out)."""
    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    lo, hi = bootstrap_ci(d, confidence, samples, seed)
    return (float(d.mean()) if d.size else float("nan"), lo, hi)


def wilcoxon_p(a, b) -> float:
    """Two-sided Wilcoxon signed-rank p-value of paired games ``a`` vs ``b``.

    Tie rule (Basic's integer rewards tie often): games with a zero difference are dropped,
    as in Wilcoxon's original test; tied absolute differences share their average rank and
    the variance is corrected for them; the p-value is the normal approximation, without
    continuity correction. No non-zero difference at all gives p = 1.
    """
    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    d = d[d != 0]
    n = d.size
    if n == 0:
        return 1.0
    ranks = _average_ranks(np.abs(d))
    w_plus = ranks[d > 0].sum()
    mean = n * (n + 1) / 4.0
    _, counts = np.unique(np.abs(d), return_counts=True)
    var = n * (n + 1) * (2 * n + 1) / 24.0 - (counts**3 - counts).sum() / 48.0
    if var <= 0:
        return 1.0
    z = (w_plus - mean) / np.sqrt(var)
    return float(math.erfc(abs(z) / math.sqrt(2.0)))


def _average_ranks(x: np.ndarray) -> np.ndarray:
    order = np.argsort(x, kind="stable")
    ranks = np.empty(x.size)
    sorted_x = x[order]
    i = 0
    while i < x.size:
        j = i
        while j + 1 < x.size and sorted_x[j + 1] == sorted_x[i]:
            j += 1
        ranks[order[i:j + 1]] = (i + j) / 2.0 + 1.0
        i = j + 1
    return ranks


def win_tie_loss(a, b) -> tuple[int, int, int]:
    """Games where ``a`` scored more, the same, less than ``b``."""
    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    return int((d > 0).sum()), int((d == 0).sum()), int((d < 0).sum())


def iqm(values) -> float:
    """Interquartile mean: the mean of the middle half (a quarter of the games trimmed from
    each end, rounded down, as rliable's ``scipy.stats.trim_mean(x, 0.25)``)."""
    x = np.sort(np.asarray(values, dtype=np.float64))
    k = int(0.25 * x.size)
    return float(x[k:x.size - k].mean()) if x.size else float("nan")


def iqm_ci(values, confidence: float = 0.95, samples: int = BOOTSTRAP_SAMPLES,
           seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Percentile bootstrap interval of the IQM."""
    return bootstrap_ci(values, confidence, samples, seed, statistic=iqm)


def paired_games(rows: pd.DataFrame) -> pd.DataFrame:
    """Reward per episode (scenario, engine seed) x entrant: the games every entrant played.

    Repeated plays of one episode by one entrant (several runs) are averaged; episodes not
    played by every entrant are left out, so every comparison is paired.
    """
    table = rows.pivot_table(index=["scenario", "seed"], columns="entrant", values="reward",
                             aggfunc="mean")
    return table.dropna()


def compare(rows: pd.DataFrame, alpha: float = 0.05) -> pd.DataFrame:
    """Each entrant against the leader (the best non-privileged mean) and the oracle, on the
    games both played: mean difference with its paired 95% CI, Wilcoxon p, wins/ties/losses,
    whether it differs significantly from the leader (CI excludes 0 and p < alpha), the IQM
    with its CI, and the gap to the oracle."""
    games = paired_games(rows)
    columns = ["entrant", "leader", "paired_games", "diff", "diff_low", "diff_high", "p", "wins",
               "ties", "losses", "significant", "iqm", "iqm_low", "iqm_high", "oracle_gap"]
    if games.empty:
        return pd.DataFrame(columns=columns)
    privileged = set(rows.loc[rows["privileged"], "entrant"])
    contenders = [e for e in games.columns if e not in privileged] or list(games.columns)
    leader = games[contenders].mean().idxmax()
    oracle = next(iter(sorted(privileged & set(games.columns))), None)
    out = []
    for entrant in games.columns:
        x, lead = games[entrant].to_numpy(), games[leader].to_numpy()
        diff, lo, hi = paired_difference(x, lead)
        p = wilcoxon_p(x, lead)
        w, t, loss = win_tie_loss(x, lead)
        i_lo, i_hi = iqm_ci(x)
        out.append({
            "entrant": entrant, "leader": entrant == leader, "paired_games": len(x),
            "diff": diff, "diff_low": lo,
            "diff_high": hi, "p": p, "wins": w, "ties": t, "losses": loss,
            "significant": bool(entrant != leader and (lo > 0 or hi < 0) and p < alpha),
            "iqm": iqm(x), "iqm_low": i_lo, "iqm_high": i_hi,
            "oracle_gap": float((games[oracle] - games[entrant]).mean()) if oracle else np.nan,
        })
    return pd.DataFrame(out)[columns]


def seeds_bootstrap_ci(per_seed: list, confidence: float = 0.95,
                       samples: int = BOOTSTRAP_SAMPLES,
                       seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Interval of an algorithm's mean reward that covers training seeds as well as games:
    each bootstrap sample draws the seeds (files) with replacement, then each drawn seed's
    games with replacement (a two-level bootstrap, as rliable resamples runs)."""
    groups = [np.asarray(g, dtype=np.float64) for g in per_seed if len(g)]
    if not groups:
        return (float("nan"), float("nan"))
    rng = np.random.default_rng(seed)
    stats = np.empty(samples)
    for k in range(samples):
        picks = rng.integers(0, len(groups), len(groups))
        stats[k] = np.mean([groups[i][rng.integers(0, groups[i].size, groups[i].size)].mean()
                            for i in picks])
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(stats, [alpha, 1.0 - alpha])
    return (float(lo), float(hi))


def by_algorithm(rows: pd.DataFrame) -> pd.DataFrame:
    """One line per algorithm that several entrants (files: training seeds) share, with the
    mean of the seeds' means and an interval over seeds and games. Empty when every
    algorithm has one entrant."""
    columns = ["algorithm", "seeds", "games", "mean", "ci_low", "ci_high", "seed_means"]
    algo = rows["mover_algo"].where(rows["mover_algo"] == rows["shooter_algo"],
                                    rows["mover_algo"] + "+" + rows["shooter_algo"])
    out = []
    for (name, kind), g in rows.assign(algorithm=algo).groupby(["algorithm", "kind"]):
        entrants = list(g.groupby("entrant")["reward"])
        if len(entrants) < 2 or kind == "builtin":
            continue
        groups = [v.to_numpy() for _, v in entrants]
        lo, hi = seeds_bootstrap_ci(groups)
        out.append({"algorithm": name, "seeds": len(groups), "games": len(g),
                    "mean": float(np.mean([x.mean() for x in groups])), "ci_low": lo,
                    "ci_high": hi,
                    "seed_means": ", ".join(f"{x.mean():.1f}" for x in groups)})
    return pd.DataFrame(out, columns=columns)
