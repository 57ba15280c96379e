"""Short real training runs of every algorithm: the loss moves, the export plays in the
arena, and a seed fixes the result."""

import numpy as np
import pandas as pd
import pytest
import torch

from arena.tournament import build_entrants, run_tournament
from training.config import PRESETS, parse_overrides
from training.core import ALGORITHMS, train

TINY = PRESETS["fast"].replace(steps=128, n_envs=2, rollout=32, epochs=2, minibatch=32,
                               eval_every=10**9, eval_games=3, torch_threads=1)


def _weights(run_dir):
    ckpt = torch.load(run_dir / "checkpoint.pt", weights_only=False)
    return [np.concatenate([t.flatten().numpy() for t in a["actor"].values()])
            for a in ckpt["agents"]]


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_short_run_learns_exports_and_plays(tmp_path, algo):
    result = train(algo, TINY, tmp_path / "run")
    log = result.log
    assert log["env_steps"].tolist() == [64, 128]
    loss_cols = [c for c in log.columns if c.endswith("policy_loss")]
    assert len(loss_cols) == len(ALGORITHMS[algo].agents)
    assert (log[loss_cols].abs().to_numpy() > 0).all()
    assert log[[c.replace("policy_loss", "value_loss") for c in loss_cols]].notna().all().all()
    last = log.iloc[-1]
    assert -300 - 5 * 50 <= last["eval_mean"] <= 95
    stored = pd.read_parquet(tmp_path / "run" / "log.parquet")
    assert len(stored) == 2
    # The exported files are real arena entrants.
    specs = build_entrants([str(p) for p in result.policies], builtins=())
    assert len(specs) == 1 and specs[0].kind == ("joint" if algo == "ppo" else "pair")
    run = run_tournament(specs, games=2, seed=1, leaderboard=tmp_path / "lb")
    assert len(run.rows) == 2


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_same_seed_same_weights(tmp_path, algo):
    train(algo, TINY, tmp_path / "a")
    train(algo, TINY, tmp_path / "b")
    train(algo, TINY.replace(seed=1), tmp_path / "c")
    for wa, wb, wc in zip(_weights(tmp_path / "a"), _weights(tmp_path / "b"),
                          _weights(tmp_path / "c"), strict=True):
        np.testing.assert_array_equal(wa, wb)
        assert not np.array_equal(wa, wc)


def test_resume_continues_from_the_checkpoint(tmp_path):
    train("ppo", TINY.replace(steps=64), tmp_path / "run")
    result = train("ppo", TINY, tmp_path / "run")
    assert result.log["env_steps"].tolist() == [64, 128]
    with pytest.raises(ValueError, match="other settings"):
        train("ppo", TINY.replace(lr=1.0), tmp_path / "run")


def test_overrides_are_typed_and_checked():
    cfg = parse_overrides(TINY, ["lr=0.001", "n_envs=3", "crop=0,0,0,0"])
    assert (cfg.lr, cfg.n_envs, cfg.crop) == (0.001, 3, "0,0,0,0")
    with pytest.raises(ValueError, match="takes a int"):
        parse_overrides(TINY, ["n_envs=many"])
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_overrides(TINY, ["nonsense"])


def test_milestones_from_a_log_by_hand():
    from training.card import milestones

    log = pd.DataFrame({
        "env_steps": [100, 200, 300, 400],
        "wall_s": [1.0, 2.0, 3.0, 4.0],
        "eval_mean": [70.0, np.nan, 80.5, 79.0],
    })
    assert milestones(log, (75, 80, 82)) == {75: (300, 3.0), 80: (300, 3.0), 82: None}
