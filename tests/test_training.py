"""Short real training runs of every algorithm: the loss moves, the export plays in the
arena, and a seed fixes the result."""

import numpy as np
import onnx
import pandas as pd
import pytest
from onnx import numpy_helper

from arena.tournament import build_entrants, run_tournament
from training.config import ALGO_DEFAULTS, parse_overrides, preset_config
from training.core import ALGORITHMS, train

OFF_POLICY = ("dqn", "sac", "maddpg")


def tiny(algo, **changes):
    """A few seconds of real training: 128 env steps of 2 envs, learning from the start."""
    cfg = preset_config("fast", algo).replace(
        steps=128, n_envs=2, epochs=2, minibatch=32, eval_every=10**9, eval_games=3,
        torch_threads=1, log_every=64, learning_starts=32, buffer_size=256)
    if algo not in OFF_POLICY:
        cfg = cfg.replace(rollout=32)
    return cfg.replace(**changes)


TINY = tiny("ppo")


def _weights(paths):
    """The exported files' weights (their ONNX initializers), file by file."""
    return [np.concatenate([numpy_helper.to_array(t).ravel()
                            for t in onnx.load(str(p)).graph.initializer]) for p in paths]


def test_every_algorithm_is_registered_with_defaults():
    assert set(ALGORITHMS) == set(ALGO_DEFAULTS) == {
        "mappo", "ppo", "a2c", "maa2c", "dqn", "sac", "maddpg"}


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_short_run_learns_exports_and_plays(tmp_path, algo):
    result = train(algo, tiny(algo), tmp_path / "run")
    log = result.log
    # A row after the first update (an evaluation of the untrained policy), then one each
    # log_every steps.
    steps = log["env_steps"].tolist()
    assert steps[-2:] == [64 if algo not in OFF_POLICY else 66, 128] and len(steps) <= 3
    loss_cols = [c for c in log.columns if c.endswith("_loss")]
    roles = {a.role for a in ALGORITHMS[algo].agents}
    assert {c.split("_")[0] for c in loss_cols} == roles
    # Every loss is a number and moves between the two logged rows.
    last_two = log[loss_cols].to_numpy()[-2:]
    assert np.isfinite(last_two).all() and (last_two[0] != last_two[1]).all()
    last = log.iloc[-1]
    assert -300 - 5 * 50 <= last["eval_mean"] <= 95
    stored = pd.read_parquet(tmp_path / "run" / "log.parquet")
    assert len(stored) == len(log)
    # The exported files are real arena entrants, with the algorithm's output kind.
    specs = build_entrants([str(p) for p in result.policies], builtins=())
    assert len(specs) == 1 and specs[0].kind == ("joint" if len(roles) == 1 else "pair")
    outputs = {specs[0].mover.output, specs[0].shooter.output}
    assert outputs == {"q_values" if algo == "dqn" else "logits"}
    run = run_tournament(specs, games=2, seed=1, leaderboard=tmp_path / "lb")
    assert len(run.rows) == 2


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_same_seed_same_weights(tmp_path, algo):
    cfg = tiny(algo, steps=64)
    paths = [train(algo, cfg, tmp_path / d).policies for d in "ab"]
    other = train(algo, cfg.replace(seed=1), tmp_path / "c").policies
    for wa, wb, wc in zip(_weights(paths[0]), _weights(paths[1]), _weights(other), strict=True):
        np.testing.assert_array_equal(wa, wb)
        assert not np.array_equal(wa, wc)


@pytest.mark.parametrize("algo", ["ppo", "dqn"])
def test_resume_continues_from_the_checkpoint(tmp_path, algo):
    cfg = tiny(algo)
    first = train(algo, cfg.replace(steps=64), tmp_path / "run").log
    if algo == "dqn":
        assert (tmp_path / "run" / "buffer.npz").exists()
    result = train(algo, cfg, tmp_path / "run")
    assert result.log["env_steps"].iloc[-1] == 128
    pd.testing.assert_frame_equal(result.log.iloc[:len(first)], first)
    with pytest.raises(ValueError, match="other settings"):
        train(algo, cfg.replace(lr=1.0), tmp_path / "run")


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
