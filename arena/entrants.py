"""Entrants: what plays a game. Built from policy files (joint files, mover + shooter pairs)
or built in (``random``, and the privileged ``oracle``).

An ``EntrantSpec`` is plain data (paths, hashes, declarations) that travels to worker
processes; a worker turns it into a ``Controller`` that holds the onnxruntime sessions and
frame stacks and picks one joint action per step.
"""

from __future__ import annotations

import zlib
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arena.actions import N_JOINT, joint_action, softmax
from arena.engine import DEFAULT_SCREEN, Engine
from arena.observation import FrameStack
from arena.oracle import Oracle
from arena.policy import ContractError, Policy, PolicyInfo

BUILTINS = ("random", "oracle")


class EntrantError(ValueError):
    """Files that do not make valid entrants (an unpaired mover, mismatched halves, ...)."""


@dataclass(frozen=True)
class EntrantSpec:
    """One entrant of a run, as plain data."""

    name: str
    kind: str  # joint | pair | mix | builtin
    frame_skip: int
    screen: tuple[int, int] = DEFAULT_SCREEN
    mover: PolicyInfo | None = None
    shooter: PolicyInfo | None = None
    builtin: str | None = None

    @property
    def privileged(self) -> bool:
        return self.builtin == "oracle"

    @property
    def display_name(self) -> str:
        return f"{self.name} (privileged)" if self.privileged else self.name

    def half(self, role: str) -> dict:
        """Provenance columns of one half: algo, file and sha256 (builtins name themselves)."""
        info = self.mover if role == "mover" else self.shooter
        if info is None:
            return {"algo": self.builtin or "", "file": "", "sha256": ""}
        return {"algo": info.algo, "file": info.path, "sha256": info.sha256}


def builtin_entrant(name: str, frame_skip: int) -> EntrantSpec:
    if name not in BUILTINS:
        raise EntrantError(f"unknown built-in {name!r} (known: {', '.join(BUILTINS)})")
    return EntrantSpec(name=name, kind="builtin", frame_skip=frame_skip, builtin=name)


def _role_stem(path: str, role: str) -> str:
    stem = Path(path).stem
    suffix = f"_{role}"
    return stem[: -len(suffix)] if stem.endswith(suffix) else stem


def _pair_spec(mover: PolicyInfo, shooter: PolicyInfo, kind: str, name: str) -> EntrantSpec:
    if mover.frame_skip != shooter.frame_skip:
        raise EntrantError(
            f"{name}: mover {mover.path} plays at frame skip {mover.frame_skip}, shooter "
            f"{shooter.path} at {shooter.frame_skip}; one game has one frame skip"
        )
    if mover.obs.screen != shooter.obs.screen:
        raise EntrantError(
            f"{name}: mover {mover.path} declares screen {mover.obs.screen}, shooter "
            f"{shooter.path} {shooter.obs.screen}; one game renders one screen"
        )
    return EntrantSpec(name=name, kind=kind, frame_skip=mover.frame_skip,
                       screen=mover.obs.screen, mover=mover, shooter=shooter)


def entrants_from_policies(infos: list[PolicyInfo]) -> list[EntrantSpec]:
    """Joint files become one entrant each; movers and shooters pair up by ``arena.algo``.

    Where an algorithm has several movers or shooters (say, several training seeds), halves
    pair by file name: ``X_mover.onnx`` with ``X_shooter.onnx``.
    """
    entrants: list[EntrantSpec] = []
    halves: dict[str, dict[str, list[PolicyInfo]]] = defaultdict(lambda: defaultdict(list))
    for info in infos:
        if info.role == "joint":
            entrants.append(EntrantSpec(name=Path(info.path).stem, kind="joint",
                                        frame_skip=info.frame_skip, screen=info.obs.screen,
                                        mover=info, shooter=info))
        else:
            halves[info.algo][info.role].append(info)
    for algo, roles in halves.items():
        movers, shooters = roles["mover"], roles["shooter"]
        if len(movers) == 1 and len(shooters) == 1:
            entrants.append(_pair_spec(movers[0], shooters[0], "pair", algo))
            continue
        by_stem = {_role_stem(s.path, "shooter"): s for s in shooters}
        for m in movers:
            stem = _role_stem(m.path, "mover")
            if stem not in by_stem:
                raise EntrantError(f"{m.path}: mover (arena.algo={algo}) has no shooter to pair "
                                   f"with (looked for {stem}_shooter.onnx or a single {algo} "
                                   "shooter)")
            entrants.append(_pair_spec(m, by_stem.pop(stem), "pair", stem))
        for s in by_stem.values():
            raise EntrantError(f"{s.path}: shooter (arena.algo={algo}) has no mover to pair with")
    names = [e.name for e in entrants]
    if len(set(names)) != len(names):
        entrants = [
            EntrantSpec(**{**e.__dict__, "name": str(Path(e.mover.path).with_suffix(""))})
            if names.count(e.name) > 1 else e
            for e in entrants
        ]
    return entrants


def sampling_rng(base_seed: int, game: int, entrant: str) -> np.random.Generator:
    """The RNG of one entrant's game, from (S, i, entrant) alone."""
    return np.random.default_rng([base_seed, game, zlib.crc32(entrant.encode())])


class Controller:
    """Picks a joint action each step of a game."""

    needs_objects = False

    def reset(self, engine: Engine, rng: np.random.Generator) -> None:
        raise NotImplementedError

    def act(self, engine: Engine) -> int:
        raise NotImplementedError


class RandomController(Controller):
    def reset(self, engine, rng):
        self.rng = rng

    def act(self, engine):
        return int(self.rng.integers(N_JOINT))


class OracleController(Controller):
    needs_objects = True

    def __init__(self, frame_skip: int) -> None:
        self.oracle = Oracle(frame_skip)

    def reset(self, engine, rng):
        self.oracle.reset()

    def act(self, engine):
        return self.oracle.act(engine.state().objects)


class _Half:
    """One policy network with its own frame stack."""

    def __init__(self, policy: Policy) -> None:
        self.policy = policy
        self.stack = FrameStack(policy.info.obs)
        self.sample = policy.info.output == "logits"

    def outputs(self, screen: np.ndarray, first: bool) -> np.ndarray:
        obs = self.stack.reset(screen) if first else self.stack.push(screen)
        return self.policy(obs[None])[0]


def _choose(values: np.ndarray, half: _Half, rng: np.random.Generator | None) -> int:
    if rng is not None and half.sample:
        return int(rng.choice(len(values), p=softmax(values.astype(np.float64))))
    return int(np.argmax(values))


class PolicyController(Controller):
    """A joint policy, or a mover and a shooter network combined into one joint action."""

    def __init__(self, mover: Policy, shooter: Policy | None, stochastic: bool) -> None:
        self.mover = _Half(mover)
        self.shooter = _Half(shooter) if shooter is not None else None
        self.stochastic = stochastic

    def reset(self, engine, rng):
        self.rng = rng if self.stochastic else None
        self.first = True

    def act(self, engine):
        screen = engine.screen()
        first, self.first = self.first, False
        m = _choose(self.mover.outputs(screen, first), self.mover, self.rng)
        if self.shooter is None:
            return m
        s = _choose(self.shooter.outputs(screen, first), self.shooter, self.rng)
        return joint_action(m, s)


def make_controller(spec: EntrantSpec, policies, stochastic: bool) -> Controller:
    """A controller for ``spec``; ``policies(info)`` returns the worker's cached Policy."""
    if spec.builtin == "random":
        return RandomController()
    if spec.builtin == "oracle":
        return OracleController(spec.frame_skip)
    if spec.kind == "joint":
        return PolicyController(policies(spec.mover), None, stochastic)
    return PolicyController(policies(spec.mover), policies(spec.shooter), stochastic)


__all__ = [
    "BUILTINS",
    "ContractError",
    "Controller",
    "EntrantError",
    "EntrantSpec",
    "builtin_entrant",
    "entrants_from_policies",
    "make_controller",
    "sampling_rng",
]
