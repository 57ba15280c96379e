"""A shipped policy's card and training curve, written from its training log."""

from __future__ import annotations

import os
import platform
from pathlib import Path

import numpy as np
import pandas as pd

from training.config import ALGO_FIELDS

MILESTONES = (75.0, 80.0, 82.0)


def machine() -> str:
    """This machine in words: CPU model, usable cores, OS."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0))
    return f"{model}, {cores} cores, {platform.system()} {platform.release()}"


def milestones(log: pd.DataFrame, thresholds=MILESTONES) -> dict[float, tuple[int, float] | None]:
    """(env steps, wall seconds) when the evaluation first reached each threshold."""
    evals = log.dropna(subset=["eval_mean"])
    out = {}
    for thr in thresholds:
        hit = evals[evals["eval_mean"] >= thr]
        out[thr] = None if hit.empty else (int(hit.iloc[0]["env_steps"]),
                                           float(hit.iloc[0]["wall_s"]))
    return out


def oracle_mean(cfg) -> float:
    """The privileged oracle's mean reward on the evaluation games: the curve's ceiling."""
    from arena.entrants import builtin_entrant
    from arena.runner import play_games

    results = play_games([builtin_entrant("oracle", cfg.frame_skip)], cfg.eval_games,
                         cfg.eval_seed, in_process=True)
    return float(np.mean([r.record.reward for r in results]))


def plot_curve(log: pd.DataFrame, path: Path, title: str, ceiling: float) -> Path:
    """Evaluation mean (and training episode reward) against env steps, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    evals = log.dropna(subset=["eval_mean"])
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    ax.plot(log["env_steps"], log["episode_reward"].rolling(5, min_periods=1).mean(),
            color="0.6", lw=1, label="training episodes (mean of 5 updates)")
    ax.plot(evals["env_steps"], evals["eval_mean"], "o-", color="C0", lw=2,
            label="evaluation: 100 seeded games, greedy")
    ax.axhline(ceiling, color="C3", ls="--", lw=1,
               label=f"oracle on the same games (privileged): {ceiling:.1f}")
    ax.set_ylim(max(-320, float(np.nanmin(log["episode_reward"])) - 10), 100)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("mean reward")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def write_card(algo: str, log: pd.DataFrame, cfg, command: str, policies: list[Path],
               out: Path, note: str | None = None) -> Path:
    """Write ``ALGO.md``, ``ALGO_curve.png`` and ``ALGO_train_log.parquet`` into ``out``."""
    ceiling = oracle_mean(cfg)
    log.to_parquet(out / f"{algo}_train_log.parquet", index=False)
    curve = plot_curve(log, out / f"{algo}_curve.png", f"{algo} on Basic, seed {cfg.seed}",
                       ceiling)
    card = out / f"{algo}.md"
    card.write_text(card_text(algo, log, cfg, command, policies, curve, ceiling, note))
    return card


def card_text(algo: str, log: pd.DataFrame, cfg, command: str, policies: list[Path],
              curve: Path, ceiling: float, note: str | None = None) -> str:
    """The markdown card: how it was trained and how it scores."""
    evals = log.dropna(subset=["eval_mean"])
    last = evals.iloc[-1]
    best = evals.loc[evals["eval_mean"].idxmax()]
    wall = float(log["wall_s"].iloc[-1])
    lines = [
        f"# {algo}",
        "",
        f"Files: {', '.join(f'`{p.name}`' for p in policies)}. Trained by this repository's "
        "`training` code.",
        "",
        "## How it was trained",
        f"- command: `{command}`",
        f"- seed {cfg.seed}, {int(log['env_steps'].iloc[-1]):,} environment steps, "
        f"{wall:.0f} s wall (evaluations included)",
        f"- machine: {machine()}",
        *([f"- {note}"] if note else []),
        f"- config (also stored in each file as `arena.config`): frame skip {cfg.frame_skip}, "
        f"observation {cfg.channels}x{cfg.height}x{cfg.width} ({cfg.frames} frames) from a "
        f"{cfg.screen} screen cropped {cfg.crop}, {cfg.n_envs} envs x {cfg.rollout} steps per "
        f"update, lr {cfg.lr:g} to {cfg.lr_end:g}, gamma {cfg.gamma}, reward scale "
        f"{cfg.reward_scale}, " + ", ".join(f"{k} {getattr(cfg, k)}"
                                            for k in ALGO_FIELDS.get(algo, ())),
        "",
        "## How it scores",
        f"Evaluation: the arena's {cfg.eval_games} seeded games (base seed {cfg.eval_seed}, "
        "the same games as `arena run --games 100`), greedy actions.",
        f"- final: mean reward **{last['eval_mean']:.2f}** (std {last['eval_std']:.2f}), "
        f"kills {100 * last['eval_kill_rate']:.0f}%, {last['eval_shots']:.2f} shots and "
        f"{last['eval_steps']:.1f} steps per game; the privileged oracle scores "
        f"{ceiling:.2f} on the same games",
        f"- best evaluation during training: {best['eval_mean']:.2f} at "
        f"{int(best['env_steps']):,} steps",
        "- first reached (from the training log):",
    ]
    for thr, hit in milestones(log).items():
        lines.append(f"  - {thr:g}: " + ("not reached" if hit is None else
                                          f"{hit[0]:,} steps, {hit[1]:.0f} s"))
    lines += ["", f"![training curve]({curve.name})", ""]
    return "\n".join(lines)
