"""Training throughput against the engine alone, measured in one run on the same machine.

    python bench/train_throughput.py [--algo mappo] [--updates 3]

Prints env steps/s of (a) the engine alone (the training envs stepped with random actions,
observation pipeline included), (b) rollout collection with the algorithm's actors, and
(c) whole training updates (collection + learning), and each as a fraction of (a).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from training.config import preset_config
from training.core import ALGORITHMS, seed_everything
from training.rollout import VecEnv, collect_rollout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="mappo", choices=sorted(ALGORITHMS))
    parser.add_argument("--preset", default="fast")
    parser.add_argument("--updates", type=int, default=3)
    args = parser.parse_args()
    cfg = preset_config(args.preset, args.algo).replace(learning_starts=0)
    torch.set_num_threads(cfg.torch_threads)
    gen = seed_everything(0)
    spec = ALGORITHMS[args.algo]
    learner = spec.learner(spec.agents, cfg)
    agents = learner.actors
    envs = VecEnv(cfg.n_envs, cfg.obs, cfg.frame_skip, 0)
    # Whole updates of an off-policy learner are 1 step of each env: time more of them.
    rounds = max(1, 128 // learner.rollout_steps)
    steps = learner.rollout_steps * rounds
    n = cfg.n_envs * steps
    rng = np.random.default_rng(0)

    t = time.perf_counter()
    for _ in range(steps * args.updates):
        envs.step(rng.integers(3, size=cfg.n_envs), rng.integers(2, size=cfg.n_envs))
    engine = n * args.updates / (time.perf_counter() - t)

    t = time.perf_counter()
    for _ in range(args.updates * rounds):
        collect_rollout(envs, agents, learner.rollout_steps)
    rollout = n * args.updates / (time.perf_counter() - t)

    t = time.perf_counter()
    for _ in range(args.updates * rounds):
        learner.learn(collect_rollout(envs, agents, learner.rollout_steps), gen)
    full = n * args.updates / (time.perf_counter() - t)
    envs.close()

    print(f"{args.algo}, preset {args.preset}: {cfg.n_envs} envs x {cfg.rollout} steps per "
          f"update, {cfg.epochs} epochs (on-policy) or {cfg.gradient_steps} gradient steps of "
          f"{cfg.minibatch} (off-policy), torch threads {cfg.torch_threads}")
    print(f"  engine alone (random actions)  {engine:8.0f} env steps/s   1.00")
    print(f"  rollout collection             {rollout:8.0f} env steps/s   {rollout / engine:.3f}")
    print(f"  training (collect + learn)     {full:8.0f} env steps/s   {full / engine:.3f}")


if __name__ == "__main__":
    main()
