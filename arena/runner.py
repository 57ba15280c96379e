"""The match runner: every entrant plays the same seeded games, in pinned worker processes.

A game's record depends only on (entrant, scenario, base seed, game index, action mode): game i
is seeded with ``game_seed(S, i)`` immediately before its episode starts, and a stochastic
entrant samples from an RNG seeded by (S, i, entrant). Workers, chunking and order change
nothing but speed.
"""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import multiprocessing.util
import os
import signal
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arena.engine import Engine, GameRecord
from arena.entrants import EntrantSpec, make_controller, sampling_rng
from arena.policy import ContractError, Policy, PolicyInfo, load_policy, read_policy_bytes
from arena.scenarios import Scenario, load_scenario

CHUNK_GAMES = 5


MAX_ENGINE_SEED = 2**32 - 1


def game_seed(base_seed: int, game: int) -> int:
    """The engine seed of game ``game`` of a run with base seed ``base_seed``: ``S + i``.

    Plain addition keeps the episodes recognisable outside the arena (``set_seed(S + i)`` in
    any ViZDoom script replays game i), and the default S = 100000 plays the very episodes
    PAPER.md's facts were measured on. Runs whose base seeds differ by less than their game
    count share episodes.
    """
    seed = base_seed + game
    if not 0 <= seed <= MAX_ENGINE_SEED:
        raise ValueError(f"engine seed {seed} is outside 0..{MAX_ENGINE_SEED}")
    return seed


def available_cores() -> list[int]:
    """The cores this process may run on."""
    return sorted(os.sched_getaffinity(0))


def play_game(engine: Engine, controller, seed: int, frame_skip: int,
              rng: np.random.Generator) -> GameRecord:
    """Play one game to its end; its record."""
    engine.new_episode(seed)
    controller.reset(engine, rng)
    while not engine.finished:
        engine.step(controller.act(engine), frame_skip)
    return engine.record()


@dataclass(frozen=True)
class GameResult:
    entrant: int
    game: int
    seed: int
    record: GameRecord
    wall_s: float


class Worker:
    """One process's engines and policy sessions, reused across games."""

    def __init__(self, specs: list[EntrantSpec], scenario: Scenario, base_seed: int,
                 stochastic: bool) -> None:
        self.specs = specs
        self.scenario = scenario
        self.base_seed = base_seed
        self.stochastic = stochastic
        self._engines: dict[tuple, Engine] = {}
        self._policies: dict[str, Policy] = {}
        self._controllers: dict[int, object] = {}

    def policy(self, info: PolicyInfo) -> Policy:
        if info.sha256 not in self._policies:
            data = read_policy_bytes(info.path)
            if hashlib.sha256(data).hexdigest() != info.sha256:
                raise ContractError(info.path, "the file changed while the run was going")
            # These are the very bytes the driver admitted by the contract (same hash), so
            # the worker opens them without parsing them again (and without importing onnx).
            self._policies[info.sha256] = Policy(info, data)
        return self._policies[info.sha256]

    def engine(self, spec: EntrantSpec, objects: bool) -> Engine:
        key = (spec.screen, objects)
        if key not in self._engines:
            self._engines[key] = Engine(self.scenario, spec.screen, objects=objects)
        return self._engines[key]

    def play(self, entrant: int, games: list[int]) -> list[GameResult]:
        spec = self.specs[entrant]
        if entrant not in self._controllers:
            self._controllers[entrant] = make_controller(spec, self.policy, self.stochastic)
        controller = self._controllers[entrant]
        engine = self.engine(spec, controller.needs_objects)
        results = []
        for i in games:
            seed = game_seed(self.base_seed, i)
            rng = sampling_rng(self.base_seed, i, spec.name)
            t0 = time.perf_counter()
            record = play_game(engine, controller, seed, spec.frame_skip, rng)
            results.append(GameResult(entrant, i, seed, record, time.perf_counter() - t0))
        return results

    def close(self) -> None:
        for engine in self._engines.values():
            engine.close()


_worker: Worker | None = None
_worker_error: BaseException | None = None


def _init_worker(cores, specs, scenario_name, base_seed, stochastic) -> None:
    global _worker, _worker_error
    # A pool worker that fails here would be replaced forever; keep the error for its tasks.
    try:
        os.sched_setaffinity(0, {cores.get()})
        _worker = Worker(specs, load_scenario(scenario_name), base_seed, stochastic)
    except BaseException as e:
        _worker_error = e
        return
    # Close the engines (child processes of this worker) when the worker exits or is
    # terminated; multiprocessing runs these finalizers, not atexit, in its children.
    multiprocessing.util.Finalize(_worker, _worker.close, exitpriority=10)
    signal.signal(signal.SIGTERM, _exit_on_sigterm)


def _exit_on_sigterm(signum, frame) -> None:
    raise SystemExit(128 + signum)


def _play_chunk(task: tuple[int, list[int]]) -> list[GameResult]:
    if _worker_error is not None:
        raise _worker_error
    return _worker.play(*task)


def _chunks(n_entrants: int, games: int) -> list[tuple[int, list[int]]]:
    tasks = []
    for start in range(0, games, CHUNK_GAMES):
        chunk = list(range(start, min(start + CHUNK_GAMES, games)))
        tasks.extend((e, chunk) for e in range(n_entrants))
    return tasks


def play_games(
    specs: list[EntrantSpec],
    games: int,
    base_seed: int,
    scenario: str = "basic",
    workers: int = 1,
    stochastic: bool = False,
    on_result: Callable[[GameResult], None] | None = None,
) -> list[GameResult]:
    """Every entrant plays games ``0 .. games-1``; results sorted by (entrant, game)."""
    tasks = _chunks(len(specs), games)
    results: list[GameResult] = []
    for chunk in _run_tasks(tasks, specs, scenario, base_seed, workers, stochastic):
        for result in chunk:
            results.append(result)
            if on_result is not None:
                on_result(result)
    return sorted(results, key=lambda r: (r.entrant, r.game))


def _run_tasks(tasks, specs, scenario, base_seed, workers, stochastic) -> Iterator[list]:
    cores = available_cores()
    if workers <= 1:
        before = os.sched_getaffinity(0)
        os.sched_setaffinity(0, {cores[0]})
        worker = Worker(specs, load_scenario(scenario), base_seed, stochastic)
        try:
            for task in tasks:
                yield worker.play(*task)
        finally:
            worker.close()
            os.sched_setaffinity(0, before)
        return
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    for k in range(workers):
        queue.put(cores[k % len(cores)])
    pool = ctx.Pool(workers, initializer=_init_worker,
                    initargs=(queue, specs, scenario, base_seed, stochastic))
    try:
        yield from pool.imap_unordered(_play_chunk, tasks)
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()


def policy_infos(paths: list[Path | str]) -> list[PolicyInfo]:
    """Check every file by the contract; ContractError on the first that breaks it."""
    return [load_policy(p).info for p in paths]
