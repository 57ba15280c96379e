import numpy as np
import pandas as pd
import pytest

from arena.entrants import EntrantError, builtin_entrant, entrants_from_policies
from arena.runner import game_seed, play_games
from arena.store import VOLATILE
from arena.testing import write_linear_policy
from arena.tournament import build_entrants, run_tournament


def _comparable(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=list(VOLATILE)).sort_values(["entrant", "game"]).reset_index(
        drop=True)


def test_game_seeds_are_base_plus_index():
    assert [game_seed(100000, i) for i in range(3)] == [100000, 100001, 100002]
    with pytest.raises(ValueError):
        game_seed(2**32 - 1, 1)


def test_oracle_reaches_the_ceiling_and_random_is_far_below():
    specs = [builtin_entrant("oracle", 4), builtin_entrant("random", 4)]
    results = play_games(specs, games=100, base_seed=100000)
    oracle = [r.record for r in results if r.entrant == 0]
    rand = [r.record for r in results if r.entrant == 1]
    # PAPER.md's episodes (seeds 100000-100099): a scripted player scores about 83.2.
    assert np.mean([r.reward for r in oracle]) >= 82.0
    assert all(r.killed for r in oracle)
    assert np.mean([r.shots for r in oracle]) <= 1.05
    assert np.mean([r.reward for r in rand]) < -100.0  # PAPER.md: about -153


def test_pairing_by_algo_and_entrant_kinds(policies):
    specs = build_entrants([str(p) for p in policies.values()], builtins=("random",))
    by_name = {s.name: s for s in specs}
    assert set(by_name) == {"A", "beta", "random"}
    assert by_name["A"].kind == "joint"
    beta = by_name["beta"]
    assert beta.kind == "pair"
    assert beta.mover.path.endswith("B_mover.onnx")
    assert beta.shooter.path.endswith("B_shooter.onnx")


def test_unpaired_mover_and_mismatched_halves_are_refused(tmp_path, policies):
    from arena.runner import policy_infos

    with pytest.raises(EntrantError, match="has no shooter"):
        entrants_from_policies(policy_infos([policies["mover"]]))
    fast = write_linear_policy(tmp_path / "fast_shooter.onnx", role="shooter", algo="beta",
                               frame_skip=2)
    with pytest.raises(EntrantError, match="frame skip"):
        entrants_from_policies(policy_infos([policies["mover"], fast]))


def test_same_seed_same_rows_whatever_the_workers_and_order(tmp_path, policies):
    files = [str(policies["joint"]), str(policies["mover"]), str(policies["shooter"])]
    specs = build_entrants(files)
    one = run_tournament(specs, games=20, seed=7, workers=1, leaderboard=tmp_path / "lb")
    again = run_tournament(specs, games=20, seed=7, workers=1, leaderboard=tmp_path / "lb")
    two = run_tournament(list(reversed(specs)), games=20, seed=7, workers=2,
                         leaderboard=tmp_path / "lb")
    assert len(one.rows) == 4 * 20
    pd.testing.assert_frame_equal(_comparable(one.rows), _comparable(again.rows))
    pd.testing.assert_frame_equal(_comparable(one.rows), _comparable(two.rows))
    # The policies really play: the pair and the joint file do not all score the same.
    assert one.rows.groupby("entrant")["reward"].nunique().max() > 1
    other = run_tournament(specs, games=20, seed=8, workers=1, leaderboard=tmp_path / "lb")
    assert not _comparable(one.rows)["seed"].equals(_comparable(other.rows)["seed"])


def test_stochastic_mode_is_seeded_and_differs_from_greedy(tmp_path, policies):
    specs = build_entrants([str(policies["joint"])], builtins=())
    a = run_tournament(specs, 10, 3, stochastic=True, leaderboard=tmp_path)
    b = run_tournament(specs, 10, 3, stochastic=True, leaderboard=tmp_path, workers=2)
    greedy = run_tournament(specs, 10, 3, leaderboard=tmp_path)
    pd.testing.assert_frame_equal(_comparable(a.rows), _comparable(b.rows))
    assert (a.rows["action_mode"] == "stochastic").all()
    assert not a.rows["steps"].equals(greedy.rows["steps"])
