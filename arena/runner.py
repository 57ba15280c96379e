"""The match runner: every entrant plays the same seeded games, in pinned worker processes.

A game's record depends only on (entrant, scenario, base seed, game index, action mode): game i
is seeded with ``game_seed(S, i)`` immediately before its episode starts, and a stochastic
entrant samples from an RNG seeded by (S, i, entrant). Workers, chunking and order change
nothing but speed.
"""

from __future__ import annotations

import contextlib
import hashlib
import multiprocessing as mp
import multiprocessing.connection
import os
import signal
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arena.engine import Engine, GameRecord
from arena.entrants import EntrantSpec, Forfeit, make_controller, sampling_rng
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


NO_OP = 0  # joint action (stay, hold)


def play_game(engine: Engine, controller, seed: int, frame_skip: int,
              rng: np.random.Generator) -> tuple[GameRecord, str | None]:
    """Play one game to its end: its record, and why it was forfeited (None if it was not).

    An entrant whose policy outputs NaN or inf forfeits the game and stands still until it
    ends, so the game is still played out and scored like any other.
    """
    engine.new_episode(seed)
    controller.reset(engine, rng)
    forfeit = None
    while not engine.finished:
        action = NO_OP
        if forfeit is None:
            try:
                action = controller.act(engine)
            except Forfeit as e:
                forfeit = f"step {engine.record().steps}: {e}"
        engine.step(action, frame_skip)
    return engine.record(), forfeit


@dataclass(frozen=True)
class GameResult:
    entrant: int
    game: int
    seed: int
    record: GameRecord
    wall_s: float
    forfeit: str | None = None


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
            record, forfeit = play_game(engine, controller, seed, spec.frame_skip, rng)
            results.append(GameResult(entrant, i, seed, record, time.perf_counter() - t0,
                                      forfeit))
        return results

    def close(self) -> None:
        for engine in self._engines.values():
            engine.close()


MAX_ATTEMPTS = 3  # a chunk whose worker or engine dies is played again, up to this often


@dataclass(frozen=True)
class GameFailure:
    """A game that could not be played: its worker or engine died on every attempt."""

    entrant: int
    game: int
    seed: int
    reason: str


def _worker_main(conn, core: int, specs, scenario_name, base_seed, stochastic) -> None:
    """A worker process: play the chunks the driver sends, one at a time, until told to stop.

    A contract error ends the run (it would fail again); any other error (an engine that
    died, say) is reported and the worker exits, so that a fresh one replays the chunk.
    """
    # A process group of its own, which its engine processes join: when this worker dies,
    # the driver kills the group, so no engine outlives it holding the worker's pipes open.
    # (Ctrl-C at a terminal then reaches only the driver, which stops the workers.)
    os.setpgid(0, 0)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    try:
        os.sched_setaffinity(0, {core})
        worker = Worker(specs, load_scenario(scenario_name), base_seed, stochastic)
    except BaseException as e:
        conn.send(("fatal", None, e))
        return
    try:
        while (task := conn.recv()) is not None:
            try:
                conn.send(("ok", task, worker.play(*task)))
            except ContractError as e:
                conn.send(("fatal", task, e))
                return
            except Exception as e:
                conn.send(("error", task, f"{type(e).__name__}: {e}"))
                return
    except (EOFError, BrokenPipeError, SystemExit):
        pass
    finally:
        worker.close()


def _exit_on_sigterm(signum, frame) -> None:
    raise SystemExit(128 + signum)


def _chunks(n_entrants: int, games: int, skip=frozenset()) -> list[tuple[int, list[int]]]:
    """Tasks of up to CHUNK_GAMES games of one entrant, game-major; ``skip`` holds
    (entrant, game) pairs already played."""
    tasks = []
    for start in range(0, games, CHUNK_GAMES):
        for e in range(n_entrants):
            chunk = [i for i in range(start, min(start + CHUNK_GAMES, games))
                     if (e, i) not in skip]
            if chunk:
                tasks.append((e, chunk))
    return tasks


def play_games(
    specs: list[EntrantSpec],
    games: int,
    base_seed: int,
    scenario: str = "basic",
    workers: int = 1,
    stochastic: bool = False,
    on_result: Callable[[GameResult], None] | None = None,
    skip=frozenset(),
    on_chunk: Callable[[list[GameResult]], None] | None = None,
    failures: list[GameFailure] | None = None,
    in_process: bool = False,
) -> list[GameResult]:
    """Every entrant plays games ``0 .. games-1`` (less the (entrant, game) pairs in
    ``skip``); results sorted by (entrant, game).

    Games play in ``workers`` worker processes, so that an engine never outlives the run
    (its worker closes it when the driver goes, even by ``kill -9``); ``in_process`` plays
    them in this process instead, on one pinned core (no start-up cost: for training's
    evaluations). ``on_chunk`` sees each finished chunk (the unit a worker plays and a crash
    loses); games that could not be played after MAX_ATTEMPTS go to ``failures``.
    """
    tasks = _chunks(len(specs), games, skip)
    results: list[GameResult] = []
    for chunk in _run_tasks(tasks, specs, scenario, base_seed, workers, stochastic,
                            in_process):
        if isinstance(chunk, GameFailure):
            if failures is not None:
                failures.append(chunk)
            continue
        if on_chunk is not None:
            on_chunk(chunk)
        for result in chunk:
            results.append(result)
            if on_result is not None:
                on_result(result)
    return sorted(results, key=lambda r: (r.entrant, r.game))


def _failed(task, reason: str, base_seed: int) -> Iterator[GameFailure]:
    entrant, games = task
    for i in games:
        yield GameFailure(entrant, i, game_seed(base_seed, i), reason)


def _run_tasks(tasks, specs, scenario, base_seed, workers, stochastic,
               in_process) -> Iterator:
    """Chunks of results (lists of GameResult) as they finish, and a GameFailure for each
    game of a chunk that failed MAX_ATTEMPTS times."""
    if not tasks:
        return
    if in_process:
        yield from _run_in_process(tasks, specs, scenario, base_seed, stochastic)
    else:
        yield from _run_pool(tasks, specs, scenario, base_seed, workers, stochastic)


def _run_in_process(tasks, specs, scenario, base_seed, stochastic) -> Iterator:
    cores = available_cores()
    before = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {cores[0]})
    scen = load_scenario(scenario)
    worker = Worker(specs, scen, base_seed, stochastic)
    try:
        for task in tasks:
            for attempt in range(1, MAX_ATTEMPTS + 1):
                try:
                    chunk = worker.play(*task)
                except ContractError:
                    raise
                except Exception as e:  # an engine that died: start afresh and replay
                    worker.close()
                    worker = Worker(specs, scen, base_seed, stochastic)
                    if attempt == MAX_ATTEMPTS:
                        yield from _failed(task, f"{type(e).__name__}: {e}", base_seed)
                    continue
                yield chunk
                break
    finally:
        worker.close()
        os.sched_setaffinity(0, before)


def _run_pool(tasks, specs, scenario, base_seed, workers, stochastic) -> Iterator:
    """Worker processes pinned one per core, each fed one chunk at a time, so the driver
    always knows which chunk a worker was playing when it died: that chunk is played again
    by a fresh worker (up to MAX_ATTEMPTS), and the run goes on."""
    ctx = mp.get_context("spawn")
    cores = available_cores()
    pending = deque(tasks)
    attempts: dict[tuple, int] = {}
    slots: dict[int, list] = {}  # slot -> [process, connection, task or None]

    def start(k: int) -> None:
        parent, child = ctx.Pipe()
        proc = ctx.Process(target=_worker_main, daemon=True,
                           args=(child, cores[k % len(cores)], specs, scenario, base_seed,
                                 stochastic))
        proc.start()
        child.close()
        slots[k] = [proc, parent, None]

    for k in range(min(workers, len(tasks))):
        start(k)
    try:
        while pending or any(slot[2] is not None for slot in slots.values()):
            for slot in slots.values():
                if slot[2] is None and pending:
                    slot[2] = pending.popleft()
                    with contextlib.suppress(BrokenPipeError, OSError):
                        slot[1].send(slot[2])  # a worker that is gone: wait() sees it
            waitables = [x for proc, conn, _ in slots.values() for x in (conn, proc.sentinel)]
            # With a timeout: a dead worker's sentinel and pipe stay silent while any process
            # still holds their other ends, so deaths are also checked by exit status.
            ready = set(mp.connection.wait(waitables, timeout=0.5))
            for k, (proc, conn, task) in list(slots.items()):
                if (conn not in ready and proc.sentinel not in ready
                        and proc.exitcode is None):
                    continue
                message = None
                if conn.poll():
                    try:
                        message = conn.recv()
                    except (EOFError, OSError):
                        message = None
                if message is not None and message[0] == "ok":
                    slots[k][2] = None
                    yield message[2]
                    continue
                if message is not None and message[0] == "fatal":
                    raise message[2]
                _stop(proc, conn)
                reason = message[2] if message is not None else (
                    f"worker process died (exit code {proc.exitcode})")
                if task is not None:
                    key = (task[0], tuple(task[1]))
                    attempts[key] = attempts.get(key, 0) + 1
                    if attempts[key] < MAX_ATTEMPTS:
                        pending.appendleft(task)
                    else:
                        yield from _failed(task, reason, base_seed)
                del slots[k]
                if pending:
                    start(k)
    finally:
        for proc, conn, _ in slots.values():
            _stop(proc, conn)


def _stop(proc, conn) -> None:
    """Ask a worker to finish (it closes its engines), then make sure it has."""
    with contextlib.suppress(BrokenPipeError, OSError):
        conn.send(None)
    proc.join(5)
    if proc.is_alive():
        proc.terminate()
        proc.join(5)
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)  # whatever of its group is left: its engines
    conn.close()


def policy_infos(paths: list[Path | str]) -> list[PolicyInfo]:
    """Check every file by the contract; ContractError on the first that breaks it."""
    return [load_policy(p).info for p in paths]
