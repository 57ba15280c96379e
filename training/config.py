"""Training configs: frozen dataclasses whose field docs are the ``--help`` text."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields

from arena.observation import ObservationSpec


def doc(default, help: str):
    """A dataclass field with its one-line documentation."""
    return field(default=default, metadata={"help": help})


@dataclass(frozen=True)
class TrainConfig:
    steps: int = doc(50_000, "environment steps (agent decisions) to train for")
    seed: int = doc(0, "seed of every RNG: torch, numpy, the training episodes")
    n_envs: int = doc(16, "environments stepped side by side")
    rollout: int = doc(128, "steps per environment between updates")
    epochs: int = doc(4, "optimisation passes over each batch (PPO; A2C makes one)")
    minibatch: int = doc(64, "samples per gradient step")
    lr: float = doc(6e-4, "learning rate at the start (Adam)")
    lr_end: float = doc(5e-5, "learning rate at the end, decayed linearly")
    gamma: float = doc(0.98, "discount of the critic target and the advantages (paper 0.98)")
    gae_lambda: float = doc(0.95, "GAE lambda (paper 0.95)")
    clip: float = doc(0.2, "PPO clip range epsilon (paper 0.2)")
    entropy: float = doc(0.005, "entropy bonus coefficient (PPO, A2C)")
    buffer_size: int = doc(30_000, "replay buffer transitions (DQN, SAC, MADDPG)")
    learning_starts: int = doc(2_000, "env steps of filling the buffer before learning starts")
    gradient_steps: int = doc(1, "gradient steps after each collection (off-policy)")
    tau: float = doc(1.0, "target update: target <- tau * online + (1 - tau) * target")
    target_every: int = doc(1, "gradient steps between target updates")
    eps_start: float = doc(1.0, "DQN epsilon-greedy: exploration rate at the start")
    eps_end: float = doc(0.05, "DQN epsilon-greedy: exploration rate at the end of the decay")
    eps_fraction: float = doc(0.25, "DQN epsilon-greedy: fraction of the run the decay takes")
    alpha: float = doc(0.02, "SAC entropy temperature at the start (then tuned automatically)")
    target_entropy: float = doc(0.2, "SAC target entropy, as a fraction of log(actions)")
    gumbel_tau: float = doc(1.0, "MADDPG Gumbel-softmax temperature")
    max_grad_norm: float = doc(0.5, "gradient norm clip")
    reward_scale: float = doc(0.01, "rewards are multiplied by this for learning")
    frame_skip: int = doc(4, "tics each decision is held")
    screen: str = doc("160x120", "engine screen WIDTHxHEIGHT")
    crop: str = doc("40,40,0,0", "pixels cut from the screen: top,bottom,left,right")
    frames: str = doc("float", "frame values: float (exact area average) or uint8 (rounded, "
                      "as a replay buffer stores them)")
    channels: int = doc(4, "frames stacked in an observation")
    height: int = doc(40, "observation height after the area resize")
    width: int = doc(64, "observation width after the area resize")
    log_every: int = doc(2_048, "environment steps between rows of the training log")
    eval_every: int = doc(4_096, "environment steps between evaluations")
    eval_games: int = doc(100, "games of each evaluation (the arena's seeded games)")
    eval_seed: int = doc(100_000, "base seed of the evaluation games (the arena's default)")
    torch_threads: int = doc(2, "torch threads (this machine has 2 cores)")

    @property
    def obs(self) -> ObservationSpec:
        w, h = (int(v) for v in self.screen.split("x"))
        crop = tuple(int(v) for v in self.crop.split(","))
        return ObservationSpec(self.channels, self.height, self.width, screen=(w, h), crop=crop,
                               frames=self.frames)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def replace(self, **changes) -> TrainConfig:
        return dataclasses.replace(self, **changes)


OFF_POLICY = {"frames": "uint8", "n_envs": 16, "rollout": 1, "minibatch": 64,
              "max_grad_norm": 10.0, "eval_every": 8_192}

# Each algorithm's defaults: the fields where it departs from TrainConfig's, tuned on these
# 2-core machines (each algorithm's card records the run that was shipped).
ALGO_DEFAULTS: dict[str, dict] = {
    "mappo": {},
    "ppo": {},
    "a2c": {"steps": 300_000, "rollout": 8, "lr": 5e-4, "lr_end": 5e-5, "entropy": 0.01},
    "maa2c": {"steps": 200_000, "rollout": 8, "lr": 5e-4, "lr_end": 5e-5, "entropy": 0.01},
    "dqn": {**OFF_POLICY, "steps": 150_000, "gradient_steps": 2, "lr": 2.5e-4, "lr_end": 5e-5,
            "target_every": 250},
    "sac": {**OFF_POLICY, "steps": 100_000, "lr": 3e-4, "lr_end": 5e-5, "tau": 0.005},
    "maddpg": {**OFF_POLICY, "steps": 100_000, "minibatch": 32, "gradient_steps": 2,
               "lr": 5e-4, "lr_end": 5e-5, "tau": 0.01},
}

# The paper's Table 2 for the PPO family: lr 1e-5 decaying to 1e-7, gamma 0.98, lambda 0.95,
# clip 0.2, 1000 epochs x 2000 steps, 10 optimisation passes; for every algorithm the paper's
# observation, a 320x240 screen resized to 84x84, and its 2M steps.
PAPER_OBS = {"steps": 2_000_000, "screen": "320x240", "crop": "0,0,0,0", "height": 84,
             "width": 84, "eval_every": 100_000}
PAPER_PPO = {"n_envs": 1, "rollout": 2000, "epochs": 10, "minibatch": 250, "lr": 1e-5,
             "lr_end": 1e-7}
PRESETS = ("fast", "paper")

# The fields each algorithm reads beyond the common ones (frame skip, observation, envs,
# rollout, lr, gamma, reward scale): what its card lists.
_REPLAY = ("buffer_size", "learning_starts", "gradient_steps", "minibatch", "tau",
           "target_every", "max_grad_norm")
ALGO_FIELDS: dict[str, tuple[str, ...]] = {
    "mappo": ("epochs", "minibatch", "gae_lambda", "clip", "entropy"),
    "ppo": ("epochs", "minibatch", "gae_lambda", "clip", "entropy"),
    "a2c": ("gae_lambda", "entropy"),
    "maa2c": ("gae_lambda", "entropy"),
    "dqn": (*_REPLAY, "eps_start", "eps_end", "eps_fraction"),
    "sac": (*_REPLAY, "alpha", "target_entropy"),
    "maddpg": (*_REPLAY, "gumbel_tau"),
}


def preset_config(preset: str, algo: str) -> TrainConfig:
    """``algo``'s config under ``preset``; ValueError names a bad preset or algorithm."""
    if algo not in ALGO_DEFAULTS:
        raise ValueError(f"unknown algorithm {algo!r} (known: {', '.join(ALGO_DEFAULTS)})")
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r} (known: {', '.join(PRESETS)})")
    cfg = TrainConfig(**ALGO_DEFAULTS[algo])
    if preset == "paper":
        cfg = cfg.replace(**PAPER_OBS, **(PAPER_PPO if algo in ("ppo", "mappo") else {}))
    return cfg


def config_help() -> str:
    """Every field, its default and its documentation, one line each."""
    lines = []
    for f in fields(TrainConfig):
        lines.append(f"{f.name} = {f.default!r}: {f.metadata['help']}")
    for algo, changes in ALGO_DEFAULTS.items():
        if changes:
            lines.append(f"{algo} defaults: " + ", ".join(f"{k}={v!r}"
                                                          for k, v in changes.items()))
    return "\n".join(lines)


def parse_overrides(base: TrainConfig, items: list[str]) -> TrainConfig:
    """Apply ``key=value`` overrides, typed by the field; ValueError names a bad one."""
    types = {f.name: type(f.default) for f in fields(TrainConfig)}
    changes = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in types:
            raise ValueError(f"--set {item!r}: expected KEY=VALUE with KEY one of "
                             f"{', '.join(types)}")
        try:
            changes[key] = types[key](value)
        except ValueError:
            raise ValueError(f"--set {item!r}: {key} takes a {types[key].__name__}") from None
    return base.replace(**changes)
