"""The shared training loop of every algorithm: collect, learn, log, evaluate, checkpoint,
export. An algorithm contributes only its learner (``learners.py``: its networks and its
update step) and who its agents are (``agents.py``)."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from arena.entrants import entrants_from_policies
from arena.runner import play_games, policy_infos
from training.a2c import A2CAgent
from training.agents import JOINT, SPLIT, TEAM, AgentSpec
from training.config import TrainConfig
from training.dqn import DQN
from training.export import export_policy
from training.learners import OnPolicy
from training.maddpg import MADDPG
from training.optim import scheduled_lr
from training.ppo import PPOAgent
from training.rollout import VecEnv, collect_rollout
from training.sac import SAC


@dataclass(frozen=True)
class Algorithm:
    name: str
    agents: tuple[AgentSpec, ...]
    learner: Callable  # (agent specs, config) -> a learner


ALGORITHMS = {
    "mappo": Algorithm("mappo", SPLIT, partial(OnPolicy, agent_cls=PPOAgent)),
    "ppo": Algorithm("ppo", JOINT, partial(OnPolicy, agent_cls=PPOAgent)),
    "a2c": Algorithm("a2c", JOINT, partial(OnPolicy, agent_cls=A2CAgent)),
    "maa2c": Algorithm("maa2c", SPLIT, partial(OnPolicy, agent_cls=A2CAgent)),
    "dqn": Algorithm("dqn", JOINT, DQN),
    "sac": Algorithm("sac", JOINT, SAC),
    "maddpg": Algorithm("maddpg", TEAM, MADDPG),
}


def policy_paths(algo: str, roles: list[str], directory: Path) -> list[Path]:
    """Where an algorithm's exported files go: ``ALGO.onnx`` or ``ALGO_ROLE.onnx``."""
    if len(roles) == 1:
        return [directory / f"{algo}.onnx"]
    return [directory / f"{algo}_{role}.onnx" for role in roles]


def export_agents(algo: str, learner, cfg: TrainConfig, directory: Path, *,
                  steps: int | None = None, seconds: float | None = None) -> list[Path]:
    """Every exported network of the learner as a contract-1 file with its provenance."""
    exports = learner.exports()
    paths = policy_paths(algo, [role for role, _, _ in exports], directory)
    for (role, net, output), path in zip(exports, paths, strict=True):
        export_policy(net, path, role=role, algo=algo, output=output,
                      frame_skip=cfg.frame_skip, obs=cfg.obs, train_seed=cfg.seed,
                      train_steps=steps, train_seconds=seconds, config=cfg.to_dict())
    return paths


def evaluate(paths: list[Path], cfg: TrainConfig) -> dict[str, float]:
    """The arena's own seeded games, greedy actions: mean reward, kill rate, steps, shots."""
    specs = entrants_from_policies(policy_infos(paths))
    results = play_games(specs, cfg.eval_games, cfg.eval_seed, in_process=True)
    rec = [r.record for r in results]
    return {
        "eval_mean": float(np.mean([r.reward for r in rec])),
        "eval_std": float(np.std([r.reward for r in rec])),
        "eval_kill_rate": float(np.mean([r.killed for r in rec])),
        "eval_steps": float(np.mean([r.steps for r in rec])),
        "eval_shots": float(np.mean([r.shots for r in rec])),
    }


def seed_everything(seed: int) -> torch.Generator:
    torch.manual_seed(seed)
    np.random.seed(seed % 2**32)
    return torch.Generator().manual_seed(seed)


@dataclass
class TrainResult:
    run_dir: Path
    policies: list[Path]
    log: pd.DataFrame


def train(algo: str, cfg: TrainConfig, run_dir: Path | str,
          on_update: Callable[[dict], None] | None = None) -> TrainResult:
    """Train ``algo`` by ``cfg`` in ``run_dir``, resuming from its checkpoint if there is one.

    The run directory holds ``checkpoint.pt`` (and an off-policy learner's ``buffer.npz``),
    ``log.parquet`` (a row each ``log_every`` env steps, the learner's statistics averaged
    over its updates, with the evaluation columns filled where an evaluation ran) and the
    latest exported policies.
    """
    spec = ALGORITHMS[algo]
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(cfg.torch_threads)
    generator = seed_everything(cfg.seed)
    learner = spec.learner(spec.agents, cfg)
    envs = VecEnv(cfg.n_envs, cfg.obs, cfg.frame_skip, cfg.seed)
    state = {"env_steps": 0, "wall_s": 0.0, "next_eval": 0, "next_log": 0, "log": []}
    ckpt = run_dir / "checkpoint.pt"
    if ckpt.exists():
        state = _load_checkpoint(ckpt, learner, envs, generator, cfg)
    log: list[dict] = state["log"]
    t_start = time.perf_counter() - state["wall_s"]
    steps_per_update = cfg.n_envs * learner.rollout_steps
    paths = policy_paths(algo, [a.role for a in spec.agents], run_dir)
    pending: list[dict] = []
    previous = _interrupt_on_sigterm()
    try:
        while state["env_steps"] < cfg.steps:
            lr = scheduled_lr(cfg, state["env_steps"] / cfg.steps)
            learner.set_progress(state["env_steps"], lr)
            rollout = collect_rollout(envs, learner.actors, learner.rollout_steps)
            pending.append(learner.learn(rollout, generator))
            state["env_steps"] += steps_per_update
            steps = state["env_steps"]
            do_eval = steps >= state["next_eval"] or steps >= cfg.steps
            if not (do_eval or steps >= state["next_log"]):
                continue
            finished, envs.finished = envs.finished, []
            row = {
                "env_steps": steps,
                "wall_s": time.perf_counter() - t_start,
                "episodes": len(finished),
                "episode_reward": float(np.mean([f["reward"] for f in finished]))
                if finished else np.nan,
                "lr": lr,
                **_mean_stats(pending),
            }
            pending = []
            state["next_log"] = steps + cfg.log_every
            if do_eval:
                eval_t0 = time.perf_counter()
                paths = export_agents(algo, learner, cfg, run_dir, steps=steps,
                                      seconds=row["wall_s"])
                row.update(evaluate(paths, cfg))
                row["eval_s"] = time.perf_counter() - eval_t0
                state["next_eval"] = steps + cfg.eval_every
            log.append(row)
            state["wall_s"] = time.perf_counter() - t_start
            if do_eval:
                _save(ckpt, run_dir, learner, envs, generator, cfg, state)
            if on_update is not None:
                on_update(row)
    except KeyboardInterrupt:
        state["wall_s"] = time.perf_counter() - t_start
        _save(ckpt, run_dir, learner, envs, generator, cfg, state)
        raise
    finally:
        envs.close()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    _save(ckpt, run_dir, learner, envs, generator, cfg, state)
    return TrainResult(run_dir, paths, pd.DataFrame(log))


def _interrupt_on_sigterm():
    """Make SIGTERM (``kill``) act as Ctrl-C: checkpoint, close the engines, stop; without
    this the envs' engine processes outlive a killed run. The previous handler, or None
    where handlers cannot be set (not the main thread)."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise KeyboardInterrupt

    return signal.signal(signal.SIGTERM, handler)


def _mean_stats(stats: list[dict]) -> dict[str, float]:
    """Each statistic averaged over the updates that reported it (an off-policy learner
    reports none while its buffer fills)."""
    keys = dict.fromkeys(k for s in stats for k in s)
    return {k: float(np.mean([s[k] for s in stats if k in s])) for k in keys}


def _save(path: Path, run_dir: Path, learner, envs: VecEnv, generator, cfg, state) -> None:
    learner.save_extra(run_dir)
    payload = {
        "config": cfg.to_dict(),
        "learner": learner.state_dict(),
        "torch_rng": torch.get_rng_state(),
        "generator": generator.get_state(),
        "env_seeds": envs.seeds.bit_generator.state,
        "state": {k: v for k, v in state.items() if k != "log"},
    }
    tmp = path.with_suffix(".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    pd.DataFrame(state["log"]).to_parquet(run_dir / "log.parquet", index=False)


def _load_checkpoint(path: Path, learner, envs: VecEnv, generator, cfg) -> dict:
    payload = torch.load(path, weights_only=False)
    saved = payload["config"]
    changed = {k for k, v in cfg.to_dict().items() if saved.get(k) != v and k != "steps"}
    if changed:
        raise ValueError(f"{path}: the checkpoint was trained with other settings "
                         f"({', '.join(sorted(changed))}); use another --out or remove it")
    learner.load_state_dict(payload["learner"])
    learner.load_extra(path.parent)
    torch.set_rng_state(payload["torch_rng"])
    generator.set_state(payload["generator"])
    envs.seeds.bit_generator.state = payload["env_seeds"]
    state = {"next_log": 0, **payload["state"]}
    log_path = path.parent / "log.parquet"
    state["log"] = pd.read_parquet(log_path).to_dict("records") if log_path.exists() else []
    return state
