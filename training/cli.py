"""``arena train``: the work behind the command (imported only when it runs: it needs torch)."""

from __future__ import annotations

import shutil
import time
from pathlib import Path

from training.card import write_card
from training.config import parse_overrides, preset_config
from training.core import ALGORITHMS, policy_paths, train


def run_training(algo: str, *, steps: int | None, seed: int | None, preset: str,
                 out: Path, run_dir: Path | None, overrides: list[str], progress,
                 command: str) -> dict:
    """Train, keep the run directory (checkpoint, log) and copy the policies into ``out``,
    with a card (``ALGO.md``), the training curve and the training log.

    Raises ValueError with a one-line reason for a bad algorithm, preset or override.
    """
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r} (known: {', '.join(ALGORITHMS)})")
    cfg = parse_overrides(preset_config(preset, algo), overrides)
    if steps is not None:
        cfg = cfg.replace(steps=steps)
    if seed is not None:
        cfg = cfg.replace(seed=seed)
    if cfg.steps < 1:
        raise ValueError(f"--steps must be at least 1, got {cfg.steps}")
    run_dir = run_dir or Path("runs") / f"{algo}-{preset}-s{cfg.seed}"
    t0 = time.perf_counter()
    result = train(algo, cfg, run_dir, on_update=progress)
    out.mkdir(parents=True, exist_ok=True)
    shipped = []
    for path in policy_paths(algo, [a.role for a in ALGORITHMS[algo].agents], run_dir):
        shutil.copy2(path, out / path.name)
        shipped.append(out / path.name)
    log = result.log
    write_card(algo, log, cfg, command, shipped, out)
    return {"run_dir": run_dir, "policies": shipped, "log": log,
            "seconds": time.perf_counter() - t0, "config": cfg}
