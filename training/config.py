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
    epochs: int = doc(4, "optimisation passes over each batch (PPO)")
    minibatch: int = doc(64, "samples per gradient step")
    lr: float = doc(6e-4, "learning rate at the start (Adam)")
    lr_end: float = doc(5e-5, "learning rate at the end, decayed linearly")
    gamma: float = doc(0.98, "discount of the critic target and the advantages (paper 0.98)")
    gae_lambda: float = doc(0.95, "GAE lambda (paper 0.95)")
    clip: float = doc(0.2, "PPO clip range epsilon (paper 0.2)")
    entropy: float = doc(0.005, "entropy bonus coefficient")
    max_grad_norm: float = doc(0.5, "gradient norm clip")
    reward_scale: float = doc(0.01, "rewards are multiplied by this for learning")
    frame_skip: int = doc(4, "tics each decision is held")
    screen: str = doc("160x120", "engine screen WIDTHxHEIGHT")
    crop: str = doc("40,40,0,0", "pixels cut from the screen: top,bottom,left,right")
    channels: int = doc(4, "frames stacked in an observation")
    height: int = doc(40, "observation height after the area resize")
    width: int = doc(64, "observation width after the area resize")
    eval_every: int = doc(4_096, "environment steps between evaluations")
    eval_games: int = doc(100, "games of each evaluation (the arena's seeded games)")
    eval_seed: int = doc(100_000, "base seed of the evaluation games (the arena's default)")
    torch_threads: int = doc(2, "torch threads (this machine has 2 cores)")

    @property
    def obs(self) -> ObservationSpec:
        w, h = (int(v) for v in self.screen.split("x"))
        crop = tuple(int(v) for v in self.crop.split(","))
        return ObservationSpec(self.channels, self.height, self.width, screen=(w, h), crop=crop)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def replace(self, **changes) -> TrainConfig:
        return dataclasses.replace(self, **changes)


PRESETS: dict[str, TrainConfig] = {
    # Tuned to learn Basic fast on 2 CPU cores: a cropped band of the screen at 40x64.
    "fast": TrainConfig(),
    # The paper's Table 2: lr 1e-5 decaying to 1e-7, gamma 0.98, lambda 0.95, clip 0.2,
    # 1000 epochs x 2000 steps, 10 optimisation passes; a 320x240 screen resized to 84x84.
    "paper": TrainConfig(
        steps=2_000_000, n_envs=1, rollout=2000, epochs=10, minibatch=250, lr=1e-5,
        lr_end=1e-7, screen="320x240", crop="0,0,0,0", height=84, width=84,
        eval_every=100_000,
    ),
}


def config_help() -> str:
    """Every field, its default and its documentation, one line each."""
    lines = []
    for f in fields(TrainConfig):
        lines.append(f"{f.name} = {f.default!r}: {f.metadata['help']}")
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
