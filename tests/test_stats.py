import numpy as np
import pandas as pd
import pytest

from arena.stats import bootstrap_ci, summarise


def test_bootstrap_of_constant_is_the_constant():
    assert bootstrap_ci([5.0] * 10) == (5.0, 5.0)


def test_bootstrap_is_fixed_and_brackets_the_mean():
    x = np.random.default_rng(1).normal(0, 1, 200)
    lo, hi = bootstrap_ci(x)
    assert bootstrap_ci(x) == (lo, hi)
    assert lo < x.mean() < hi
    assert hi - lo == pytest.approx(2 * 1.96 * x.std() / np.sqrt(200), rel=0.2)


def test_bootstrap_of_nothing_is_nan():
    assert all(np.isnan(bootstrap_ci([])))


def test_summarise_by_hand():
    rows = pd.DataFrame({
        "entrant": ["a", "a", "b", "b", "o"],
        "kind": ["joint", "joint", "pair", "pair", "builtin"],
        "privileged": [False, False, False, False, True],
        "reward": [10.0, 20.0, 30.0, 30.0, 90.0],
        "killed": [True, False, True, True, True],
        "steps": [4, 6, 5, 5, 3],
        "shots": [1, 3, 1, 1, 1],
        "ammo_left": [49, 47, 49, 49, 49],
    })
    s = summarise(rows).set_index("entrant")
    assert list(s.index) == ["o", "b", "a"]
    assert s.loc["a", "mean"] == 15.0
    assert s.loc["a", "std"] == pytest.approx(np.sqrt(50))
    assert s.loc["a", "median"] == 15.0
    assert s.loc["a", "kill_rate"] == 0.5
    assert s.loc["a", "shots"] == 2.0
    assert s.loc["b", "std"] == 0.0
    assert s["rank"].tolist() == [1, 2, 3]
    assert bool(s.loc["o", "privileged"])


def test_wilcoxon_by_hand_and_tie_rule():
    from arena.stats import wilcoxon_p

    # d = 1..5, all positive: W+ = 15, mean 7.5, var 5*6*11/24 = 13.75, z = 2.0226.
    assert wilcoxon_p([1, 2, 3, 4, 5], [0] * 5) == pytest.approx(0.043114, abs=1e-5)
    # Zeros dropped; |d| = 1, 1, 2, 3, 2 -> ranks 1.5, 1.5, 3.5, 5, 3.5; W+ = 10 of n = 5;
    # tie correction (2^3-2 + 2^3-2) / 48 = 0.25 -> var 13.5, z = 2.5 / sqrt(13.5).
    import math

    expected = math.erfc((10 - 7.5) / math.sqrt(13.5) / math.sqrt(2))
    assert wilcoxon_p([1, 1, 2, -3, 0, 2], [0] * 6) == pytest.approx(expected)
    assert wilcoxon_p([5, 5, 5], [5, 5, 5]) == 1.0  # all ties: nothing to test
    assert wilcoxon_p([1, 2], [2, 1]) == 1.0  # balanced


def test_paired_difference_and_win_tie_loss():
    from arena.stats import paired_difference, win_tie_loss

    a, b = [10, 12, 8, 9], [9, 12, 10, 9]
    diff, lo, hi = paired_difference(a, b)
    assert diff == pytest.approx(-0.25) and lo <= diff <= hi
    assert win_tie_loss(a, b) == (1, 2, 1)
    assert paired_difference([3, 4], [3, 4]) == (0.0, 0.0, 0.0)  # identical entrants


def test_iqm_by_hand():
    from arena.stats import iqm, iqm_ci

    assert iqm([1, 2, 3, 4, 100, -50, 5, 6]) == pytest.approx(3.5)  # drop 2 each end
    assert iqm([7, 7, 7]) == 7.0
    assert iqm_ci([7] * 10) == (7.0, 7.0)


def _rows(rewards: dict[str, list[float]], privileged=()):
    out = []
    for entrant, values in rewards.items():
        for game, r in enumerate(values):
            out.append({"entrant": entrant, "scenario": "basic", "seed": 100 + game,
                        "reward": r, "privileged": entrant in privileged})
    return pd.DataFrame(out)


def test_compare_against_leader_and_oracle():
    from arena.stats import compare

    rows = _rows({
        "oracle": [90, 90, 90, 90, 90, 90, 90, 90],
        "best": [80, 82, 81, 83, 80, 82, 81, 83],
        "twin": [80, 82, 81, 83, 80, 82, 81, 83],
        "worse": [60, 61, 62, 60, 61, 62, 60, 61],
    }, privileged={"oracle"})
    c = compare(rows).set_index("entrant")
    assert c["leader"].sum() == 1 and bool(c.loc["best", "leader"])  # oracle is not leader
    assert not c.loc["twin", "significant"] and c.loc["twin", "p"] == 1.0
    assert c.loc["twin", "ties"] == 8
    assert bool(c.loc["worse", "significant"]) and c.loc["worse", "diff"] < 0
    assert c.loc["worse", "losses"] == 8
    assert c.loc["best", "oracle_gap"] == pytest.approx(90 - 81.5)


def test_compare_pairs_only_shared_games():
    from arena.stats import compare

    rows = _rows({"a": [1, 2, 3], "b": [1, 2]})
    assert compare(rows)["paired_games"].tolist() == [2, 2]


def test_intervals_over_training_seeds():
    from arena.stats import by_algorithm, seeds_bootstrap_ci

    # Two seeds that each play perfectly consistently but differ: the game-only interval of
    # either is a point; the interval over seeds spans both.
    assert seeds_bootstrap_ci([[70.0] * 10, [80.0] * 10]) == pytest.approx((70.0, 80.0))
    assert seeds_bootstrap_ci([[75.0] * 5]) == (75.0, 75.0)
    rows = pd.DataFrame({
        "entrant": ["ppo_s0"] * 3 + ["ppo_s1"] * 3 + ["solo"] * 3,
        "kind": ["joint"] * 9,
        "mover_algo": ["ppo"] * 6 + ["dqn"] * 3,
        "shooter_algo": ["ppo"] * 6 + ["dqn"] * 3,
        "reward": [70.0, 70.0, 70.0, 80.0, 80.0, 80.0, 1.0, 2.0, 3.0],
    })
    table = by_algorithm(rows)
    assert table["algorithm"].tolist() == ["ppo"]  # dqn has a single file
    row = table.iloc[0]
    assert (row["seeds"], row["games"], row["mean"]) == (2, 6, 75.0)
    assert (row["ci_low"], row["ci_high"]) == pytest.approx((70.0, 80.0))
