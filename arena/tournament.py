"""A run from end to end: entrants from files, seeded games, rows, one leaderboard file."""

from __future__ import annotations

import glob
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import onnxruntime
import pandas as pd
import vizdoom

import arena
from arena.entrants import BUILTINS, EntrantSpec, builtin_entrant, entrants_from_policies
from arena.runner import GameResult, play_games, policy_infos
from arena.scenarios import load_scenario
from arena.store import load_leaderboard, new_run_id, write_run


class InputError(ValueError):
    """A user's mistake in what to run: reported in one line, never a traceback."""


def expand_paths(patterns: Sequence[str]) -> list[Path]:
    """Files named or matched by ``patterns``, in order, without repeats.

    Shells expand globs themselves; this expands those that reach us unexpanded (quoted, or
    from Python), and refuses a pattern that matches nothing or a path that does not exist.
    """
    paths: list[Path] = []
    for pattern in patterns:
        if glob.has_magic(pattern):
            matches = sorted(glob.glob(pattern))
            if not matches:
                raise InputError(f"{pattern}: matches no file")
        else:
            matches = [pattern]
        for m in matches:
            p = Path(m)
            if not p.exists():
                raise InputError(f"{p}: no such file")
            if p.is_dir():
                raise InputError(f"{p}: is a directory (give the .onnx files in it)")
            if p not in paths:
                paths.append(p)
    return paths


def build_entrants(files: Sequence[str], builtins: Sequence[str] = BUILTINS,
                   scenario: str = "basic") -> list[EntrantSpec]:
    """Entrants of the policy files (checked by the contract) plus the named built-ins."""
    scen = load_scenario(scenario)
    entrants = entrants_from_policies(policy_infos(expand_paths(files)))
    entrants += [builtin_entrant(b, scen.frame_skip) for b in builtins]
    if not entrants:
        raise InputError("nothing to play: give policy files or keep the built-ins")
    return entrants


def game_rows(results: list[GameResult], specs: list[EntrantSpec], *, run_id: str,
              started_at: datetime, scenario: str, base_seed: int,
              stochastic: bool) -> list[dict]:
    """Leaderboard rows (DESIGN.md's columns) of a run's results."""
    versions = {
        "arena_version": arena.__version__,
        "vizdoom_version": vizdoom.__version__,
        "onnxruntime_version": onnxruntime.__version__,
    }
    rows = []
    for r in results:
        spec = specs[r.entrant]
        mover, shooter = spec.half("mover"), spec.half("shooter")
        rows.append({
            "run_id": run_id,
            "started_at": started_at,
            "entrant": spec.name,
            "kind": spec.kind,
            "privileged": spec.privileged,
            "mover_algo": mover["algo"],
            "shooter_algo": shooter["algo"],
            "mover_file": mover["file"],
            "shooter_file": shooter["file"],
            "mover_sha256": mover["sha256"],
            "shooter_sha256": shooter["sha256"],
            "scenario": scenario,
            "frame_skip": spec.frame_skip,
            "action_mode": "stochastic" if stochastic else "greedy",
            "base_seed": base_seed,
            "game": r.game,
            "seed": r.seed,
            **r.record.as_dict(),
            "wall_s": r.wall_s,
            **versions,
        })
    return rows


@dataclass
class RunResult:
    run_id: str
    path: Path
    rows: pd.DataFrame


def run_tournament(
    specs: list[EntrantSpec],
    games: int,
    seed: int,
    scenario: str = "basic",
    workers: int = 1,
    stochastic: bool = False,
    leaderboard: Path | str = "leaderboard",
    on_result: Callable[[GameResult], None] | None = None,
) -> RunResult:
    """Play every entrant on the run's seeded games and store the rows as one run file."""
    started_at = datetime.now(UTC)
    run_id = new_run_id(started_at)
    results = play_games(specs, games, seed, scenario=scenario, workers=workers,
                         stochastic=stochastic, on_result=on_result)
    rows = game_rows(results, specs, run_id=run_id, started_at=started_at, scenario=scenario,
                     base_seed=seed, stochastic=stochastic)
    path = write_run(rows, leaderboard, run_id)
    return RunResult(run_id, path, load_leaderboard(path))
