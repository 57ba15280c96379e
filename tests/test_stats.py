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
