"""A run from end to end: entrants from files, seeded games, rows, one leaderboard file;
an interrupted run resumed where it stopped."""

from __future__ import annotations

import glob
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import onnxruntime
import pandas as pd
import vizdoom

import arena
from arena.entrants import BUILTINS, EntrantSpec, builtin_entrant, entrants_from_policies
from arena.runner import GameFailure, GameResult, play_games, policy_infos
from arena.scenarios import load_scenario
from arena.store import RunBusy, RunWriter, interrupted_runs, load_leaderboard, new_run_id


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
            "forfeit": r.forfeit,
        })
    return rows


@dataclass
class RunResult:
    run_id: str
    path: Path
    rows: pd.DataFrame
    resumed: int = 0  # games found on disk from an interrupted attempt
    failures: list[GameFailure] = field(default_factory=list)


def run_plan(specs: list[EntrantSpec], games: int, seed: int, scenario: str,
             stochastic: bool) -> dict:
    """What a run plays, as plain data: a rerun of the same command has the same plan."""
    entrants = []
    for spec in specs:
        mover, shooter = spec.half("mover"), spec.half("shooter")
        entrants.append({"name": spec.name, "kind": spec.kind,
                         "mover": [mover["algo"], mover["sha256"]],
                         "shooter": [shooter["algo"], shooter["sha256"]]})
    return {"entrants": entrants, "games": games, "base_seed": seed, "scenario": scenario,
            "action_mode": "stochastic" if stochastic else "greedy"}


def _same_plan(a: dict, b: dict) -> bool:
    keys = ("entrants", "games", "base_seed", "scenario", "action_mode")
    return all(a.get(k) == b.get(k) for k in keys)


def run_tournament(
    specs: list[EntrantSpec],
    games: int,
    seed: int,
    scenario: str = "basic",
    workers: int = 1,
    stochastic: bool = False,
    leaderboard: Path | str = "leaderboard",
    on_result: Callable[[GameResult], None] | None = None,
    resume: str | bool = True,
) -> RunResult:
    """Play every entrant on the run's seeded games and store the rows as one run file.

    Finished games reach disk chunk by chunk while the run goes. ``resume=True`` continues
    an interrupted run with the same plan if there is one (playing only its missing games);
    a run id continues that run (InputError if its plan differs); False always starts anew.
    """
    plan = run_plan(specs, games, seed, scenario, stochastic)
    writer = _open_run(leaderboard, plan, resume)
    try:
        done = writer.recorded()
        started_at = (done["started_at"].iloc[0].to_pydatetime() if len(done)
                      else datetime.now(UTC))
        index = {spec.name: k for k, spec in enumerate(specs)}
        skip = frozenset((index[e], int(g)) for e, g in zip(done["entrant"], done["game"],
                                                            strict=True) if e in index)

        def store(chunk: list[GameResult]) -> None:
            writer.add(game_rows(chunk, specs, run_id=writer.run_id, started_at=started_at,
                                 scenario=scenario, base_seed=seed, stochastic=stochastic))

        failures: list[GameFailure] = []
        play_games(specs, games, seed, scenario=scenario, workers=workers,
                   stochastic=stochastic, on_result=on_result, skip=skip, on_chunk=store,
                   failures=failures)
        path = writer.finish()
    finally:
        writer.close()
    return RunResult(writer.run_id, path, load_leaderboard(path), resumed=len(skip),
                     failures=failures)


def _open_run(leaderboard: Path | str, plan: dict, resume: str | bool) -> RunWriter:
    """The writer of the run to play: an interrupted one to resume, or a new one."""
    if isinstance(resume, str):
        found = [p for p in interrupted_runs(leaderboard) if p["run_id"] == resume]
        if not found:
            raise InputError(f"--resume {resume}: no interrupted run with that id in "
                             f"{leaderboard}")
        if not _same_plan(found[0], plan):
            raise InputError(f"--resume {resume}: that run played other entrants, games, "
                             "seed, scenario or action mode; give its own command")
        try:
            return RunWriter(leaderboard, resume, plan)
        except RunBusy as e:
            raise InputError(f"--resume {resume}: {e}") from None
    if resume:
        for found in interrupted_runs(leaderboard):
            if _same_plan(found, plan):
                try:
                    return RunWriter(leaderboard, found["run_id"], plan)
                except RunBusy:
                    continue  # another process took it up just now
    return RunWriter(leaderboard, new_run_id(), plan)
