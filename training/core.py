"""The shared training loop of the on-policy algorithms: collect, learn, log, evaluate,
checkpoint. An algorithm contributes only its agents and their update step."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from arena.entrants import entrants_from_policies
from arena.runner import play_games, policy_infos
from training.advantages import gae, next_values
from training.agents import JOINT, SPLIT, AgentSpec
from training.config import TrainConfig
from training.export import export_policy
from training.ppo import Batch, PPOAgent
from training.rollout import VecEnv, collect_rollout


@dataclass(frozen=True)
class Algorithm:
    name: str
    agents: tuple[AgentSpec, ...]
    agent_cls: type


ALGORITHMS = {
    "mappo": Algorithm("mappo", SPLIT, PPOAgent),
    "ppo": Algorithm("ppo", JOINT, PPOAgent),
}


def policy_paths(algo: str, agents, directory: Path) -> list[Path]:
    """Where an algorithm's exported files go: ``ALGO.onnx`` or ``ALGO_ROLE.onnx``."""
    if len(agents) == 1:
        return [directory / f"{algo}.onnx"]
    return [directory / f"{algo}_{a.role}.onnx" for a in agents]


def export_agents(algo: str, agents, cfg: TrainConfig, directory: Path, *,
                  steps: int | None = None, seconds: float | None = None) -> list[Path]:
    """Every agent's actor as a contract-1 file with its provenance."""
    paths = policy_paths(algo, agents, directory)
    for agent, path in zip(agents, paths, strict=True):
        export_policy(agent.actor, path, role=agent.role, algo=algo, output="logits",
                      frame_skip=cfg.frame_skip, obs=cfg.obs, train_seed=cfg.seed,
                      train_steps=steps, train_seconds=seconds, config=cfg.to_dict())
    return paths


def evaluate(paths: list[Path], cfg: TrainConfig) -> dict[str, float]:
    """The arena's own seeded games, greedy actions: mean reward, kill rate, steps, shots."""
    specs = entrants_from_policies(policy_infos(paths))
    results = play_games(specs, cfg.eval_games, cfg.eval_seed, workers=1)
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


def _learn(agents, rollout, cfg: TrainConfig, generator) -> dict[str, float]:
    """Each agent's advantages on its own reward, then its update step."""
    t, n = rollout.terminated.shape
    obs = torch.from_numpy(rollout.obs.reshape(t * n, *rollout.obs.shape[2:]))
    dones = (rollout.terminated | rollout.truncated).astype(np.float32)
    stats = {}
    for k, agent in enumerate(agents):
        values = agent.values(obs.numpy()).reshape(t, n)
        last = agent.values(rollout.last_obs)
        nxt = next_values(values, last, rollout.terminated, rollout.truncated)
        rewards = rollout.rewards[k] * cfg.reward_scale
        adv, ret = gae(rewards, values, nxt, dones, cfg.gamma, cfg.gae_lambda)
        batch = Batch(obs, torch.from_numpy(rollout.actions[k].reshape(-1)),
                      torch.from_numpy(rollout.logprobs[k].reshape(-1)),
                      torch.from_numpy(adv.reshape(-1).astype(np.float32)),
                      torch.from_numpy(ret.reshape(-1).astype(np.float32)))
        for key, value in agent.update(batch, generator).items():
            stats[f"{agent.role}_{key}"] = value
    return stats


def train(algo: str, cfg: TrainConfig, run_dir: Path | str,
          on_update: Callable[[dict], None] | None = None) -> TrainResult:
    """Train ``algo`` by ``cfg`` in ``run_dir``, resuming from its checkpoint if there is one.

    The run directory holds ``checkpoint.pt``, ``log.parquet`` (one row per update, with the
    evaluation columns filled where an evaluation ran) and the latest exported policies.
    """
    spec = ALGORITHMS[algo]
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(cfg.torch_threads)
    generator = seed_everything(cfg.seed)
    agents = [spec.agent_cls(a, cfg) for a in spec.agents]
    envs = VecEnv(cfg.n_envs, cfg.obs, cfg.frame_skip, cfg.seed)
    state = {"env_steps": 0, "wall_s": 0.0, "next_eval": 0, "log": []}
    ckpt = run_dir / "checkpoint.pt"
    if ckpt.exists():
        state = _load_checkpoint(ckpt, agents, envs, generator, cfg)
    log: list[dict] = state["log"]
    t_start = time.perf_counter() - state["wall_s"]
    steps_per_update = cfg.n_envs * cfg.rollout
    paths = policy_paths(algo, agents, run_dir)
    try:
        while state["env_steps"] < cfg.steps:
            frac = state["env_steps"] / cfg.steps
            lr = cfg.lr + frac * (cfg.lr_end - cfg.lr)
            for agent in agents:
                agent.set_lr(lr)
            rollout = collect_rollout(envs, agents, cfg.rollout)
            stats = _learn(agents, rollout, cfg, generator)
            state["env_steps"] += steps_per_update
            finished, envs.finished = envs.finished, []
            row = {
                "env_steps": state["env_steps"],
                "wall_s": time.perf_counter() - t_start,
                "episodes": len(finished),
                "episode_reward": float(np.mean([f["reward"] for f in finished]))
                if finished else np.nan,
                "lr": lr,
                **stats,
            }
            if state["env_steps"] >= state["next_eval"] or state["env_steps"] >= cfg.steps:
                eval_t0 = time.perf_counter()
                paths = export_agents(algo, agents, cfg, run_dir, steps=state["env_steps"],
                                      seconds=row["wall_s"])
                row.update(evaluate(paths, cfg))
                row["eval_s"] = time.perf_counter() - eval_t0
                state["next_eval"] = state["env_steps"] + cfg.eval_every
            log.append(row)
            state["wall_s"] = time.perf_counter() - t_start
            if "eval_mean" in row:
                _save(ckpt, run_dir, agents, envs, generator, cfg, state)
            if on_update is not None:
                on_update(row)
    except KeyboardInterrupt:
        state["wall_s"] = time.perf_counter() - t_start
        _save(ckpt, run_dir, agents, envs, generator, cfg, state)
        raise
    finally:
        envs.close()
    _save(ckpt, run_dir, agents, envs, generator, cfg, state)
    return TrainResult(run_dir, paths, pd.DataFrame(log))


def _save(path: Path, run_dir: Path, agents, envs: VecEnv, generator, cfg, state) -> None:
    payload = {
        "config": cfg.to_dict(),
        "agents": [a.state_dict() for a in agents],
        "torch_rng": torch.get_rng_state(),
        "generator": generator.get_state(),
        "env_seeds": envs.seeds.bit_generator.state,
        "state": {k: v for k, v in state.items() if k != "log"},
    }
    tmp = path.with_suffix(".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    pd.DataFrame(state["log"]).to_parquet(run_dir / "log.parquet", index=False)


def _load_checkpoint(path: Path, agents, envs: VecEnv, generator, cfg) -> dict:
    payload = torch.load(path, weights_only=False)
    saved = payload["config"]
    changed = {k for k, v in cfg.to_dict().items() if saved.get(k) != v and k != "steps"}
    if changed:
        raise ValueError(f"{path}: the checkpoint was trained with other settings "
                         f"({', '.join(sorted(changed))}); use another --out or remove it")
    for agent, st in zip(agents, payload["agents"], strict=True):
        agent.load_state_dict(st)
    torch.set_rng_state(payload["torch_rng"])
    generator.set_state(payload["generator"])
    envs.seeds.bit_generator.state = payload["env_seeds"]
    state = dict(payload["state"])
    log_path = path.parent / "log.parquet"
    state["log"] = pd.read_parquet(log_path).to_dict("records") if log_path.exists() else []
    return state
