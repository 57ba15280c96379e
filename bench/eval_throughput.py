"""Evaluation throughput: the arena end to end against the engine alone and the inference alone.

    python bench/eval_throughput.py [FILES...] [--games 100] [--seed 100000]

FILES default to the shipped policies (policies/*.onnx); without any, small random-weight
policies are made. Measured in one run on the same seeded games:
  (a) engine: the games replayed from the actions the arena chose, without inference;
  (b) inference: each entrant's networks over as many observations as (a) has steps;
  (c) the arena end to end (observation pipeline, inference, engine), 1 and 2 workers.
It prints steps/s and games/s of each, the efficiency e2e_rate x (t_engine + t_inference)
per step (1.0: the arena adds nothing), the 2-worker scaling, start-up time, and peak RSS of
a worker process with its engine.
"""

from __future__ import annotations

import argparse
import glob
import multiprocessing as mp
import os
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

from arena.engine import Engine
from arena.entrants import entrants_from_policies, make_controller
from arena.runner import Worker, game_seed, play_games, policy_infos
from arena.scenarios import load_scenario
from arena.testing import write_linear_policy


class Recorder:
    """Wraps a controller and keeps every action it chose, per game."""

    def __init__(self, controller):
        self.controller = controller
        self.needs_objects = controller.needs_objects
        self.games: list[list[int]] = []

    def reset(self, engine, rng):
        self.games.append([])
        self.controller.reset(engine, rng)

    def act(self, engine):
        action = self.controller.act(engine)
        self.games[-1].append(action)
        return action


def _peak_rss_mb(specs, games, seed, queue) -> None:
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    worker = Worker(specs, load_scenario("basic"), seed, False)
    for e in range(len(specs)):
        worker.play(e, list(range(games)))
    worker.close()
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    engines = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    queue.put((own, engines))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="*")
    parser.add_argument("--games", type=int, default=100)
    parser.add_argument("--scaling-games", type=int, default=1000,
                        help="games per entrant for the 1 vs 2 worker comparison")
    parser.add_argument("--seed", type=int, default=100_000)
    args = parser.parse_args()
    files = args.files or sorted(glob.glob("policies/*.onnx"))
    if not files:
        tmp = Path(tempfile.mkdtemp())
        files = [str(write_linear_policy(tmp / "rand.onnx", shape=(4, 40, 64)))]
        print("no policies given or shipped: using a random-weight linear policy")
    specs = entrants_from_policies(policy_infos(files))
    scenario = load_scenario("basic")
    all_cores = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {min(all_cores)})  # (a)-(c) on one pinned core, as a worker runs

    t0 = time.perf_counter()
    worker = Worker(specs, scenario, args.seed, False)
    for e, spec in enumerate(specs):  # warm every session and engine
        worker._controllers[e] = make_controller(spec, worker.policy, False)
        worker.engine(spec, worker._controllers[e].needs_objects)
    startup = time.perf_counter() - t0

    print(f"{len(specs)} entrant(s) x {args.games} games from seed {args.seed}; "
          f"start-up (sessions + engines) {startup:.2f} s")
    header = (f"{'entrant':<14}{'steps':>7}{'engine st/s':>13}{'infer st/s':>12}"
              f"{'e2e st/s':>10}{'e2e games/s':>13}{'efficiency':>12}")
    print(header)
    for e, spec in enumerate(specs):
        recorder = Recorder(worker._controllers[e])
        worker._controllers[e] = recorder
        t = time.perf_counter()
        worker.play(e, list(range(args.games)))
        t_e2e = time.perf_counter() - t
        worker._controllers[e] = recorder.controller
        steps = sum(len(g) for g in recorder.games)

        engine = Engine(scenario, spec.screen)
        t = time.perf_counter()
        for i, actions in enumerate(recorder.games):
            engine.new_episode(game_seed(args.seed, i))
            for a in actions:
                engine.step(a, spec.frame_skip)
        t_engine = time.perf_counter() - t
        engine.close()

        nets = [worker.policy(i) for i in {spec.mover.sha256: spec.mover,
                                           spec.shooter.sha256: spec.shooter}.values()]
        obs = [np.random.default_rng(0).uniform(0, 255, (1, *n.info.obs.shape)).astype(
            np.float32) for n in nets]
        t = time.perf_counter()
        for _ in range(steps):
            for n, o in zip(nets, obs, strict=True):
                n(o)
        t_infer = time.perf_counter() - t

        e2e = steps / t_e2e
        eff = e2e * (t_engine + t_infer) / steps
        print(f"{spec.name:<14}{steps:>7}{steps / t_engine:>13.0f}{steps / t_infer:>12.0f}"
              f"{e2e:>10.0f}{args.games / t_e2e:>13.1f}{eff:>12.3f}")
    worker.close()
    os.sched_setaffinity(0, all_cores)

    rates = {}
    for workers in (1, 2):
        t = time.perf_counter()
        play_games(specs, args.scaling_games, args.seed, workers=workers)
        rates[workers] = len(specs) * args.scaling_games / (time.perf_counter() - t)
    print(f"games/s over {args.scaling_games} games per entrant (start-up included): "
          f"1 worker {rates[1]:.1f}, "
          f"2 workers {rates[2]:.1f}, scaling {rates[2] / rates[1]:.2f}x")

    queue = mp.get_context("spawn").Queue()
    proc = mp.get_context("spawn").Process(target=_peak_rss_mb,
                                           args=(specs, min(args.games, 20), args.seed, queue))
    proc.start()
    own, engines = queue.get()
    proc.join()
    print(f"peak RSS of one worker: {own:.0f} MB (python) + {engines:.0f} MB (its engine)")


if __name__ == "__main__":
    main()
