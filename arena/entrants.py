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

from arena.actions import ROLE_ACTIONS, joint_action, role_values, softmax, split_action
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
    builtin: str | None = None  # the whole entrant is built in
    mover_builtin: str | None = None  # a built-in half of a mix
    shooter_builtin: str | None = None

    @property
    def privileged(self) -> bool:
        """Reads object positions (the oracle, or a mix with an oracle half)."""
        return "oracle" in (self.builtin, self.mover_builtin, self.shooter_builtin)

    @property
    def display_name(self) -> str:
        return f"{self.name} (privileged)" if self.privileged else self.name

    def half(self, role: str) -> dict:
        """Provenance columns of one half: algo, file and sha256 (builtins name themselves)."""
        info = self.mover if role == "mover" else self.shooter
        if info is None:
            name = self.builtin or getattr(self, f"{role}_builtin") or ""
            return {"algo": name, "file": "", "sha256": ""}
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


class Decider:
    """Chooses one role's action (``joint``, ``mover`` or ``shooter``) each step."""

    needs_objects = False

    def reset(self, rng: np.random.Generator | None) -> None:
        self.rng = rng

    def decide(self, engine: Engine) -> int:
        raise NotImplementedError


class RandomDecider(Decider):
    def __init__(self, role: str) -> None:
        self.n = ROLE_ACTIONS[role]

    def decide(self, engine):
        return int(self.rng.integers(self.n))


class OracleDecider(Decider):
    """The oracle's choice, or its mover or shooter part."""

    needs_objects = True

    def __init__(self, role: str, frame_skip: int) -> None:
        self.role = role
        self.oracle = Oracle(frame_skip)

    def reset(self, rng):
        self.oracle.reset()

    def decide(self, engine):
        joint = self.oracle.act(engine.state().objects)
        if self.role == "joint":
            return joint
        move, shoot = split_action(joint)
        return move if self.role == "mover" else shoot


class Forfeit(Exception):
    """A policy broke the contract during play (a NaN or infinite output): the game is
    forfeited, and the entrant stands still for the rest of it."""


class PolicyDecider(Decider):
    """A policy network with its own frame stack; a joint policy playing one role answers
    with its marginal for that role (``role_values``)."""

    def __init__(self, policy: Policy, role: str, stochastic: bool) -> None:
        self.policy = policy
        self.role = role
        self.stack = FrameStack(policy.info.obs)
        self.project = policy.info.role == "joint" and role != "joint"
        self.sample = stochastic and policy.info.output == "logits"

    def reset(self, rng):
        self.rng = rng
        self.first = True

    def decide(self, engine):
        screen = engine.screen()
        obs = self.stack.reset(screen) if self.first else self.stack.push(screen)
        self.first = False
        values = self.policy(obs[None])[0]
        if not np.isfinite(values).all():
            bad = "NaN" if np.isnan(values).any() else "inf"
            raise Forfeit(f"{Path(self.policy.info.path).name} output {bad} "
                          f"({self.policy.info.output} {np.array2string(values, precision=3)})")
        if self.project:
            values = role_values(values, self.policy.info.output, self.role)
        if self.sample:
            return int(self.rng.choice(len(values), p=softmax(values.astype(np.float64))))
        return int(np.argmax(values))


class Controller:
    """Picks a joint action each step: from one joint decider, or a mover and a shooter."""

    def __init__(self, deciders: dict[str, Decider]) -> None:
        self.deciders = deciders
        self.needs_objects = any(d.needs_objects for d in deciders.values())

    def reset(self, engine: Engine, rng: np.random.Generator) -> None:
        for d in self.deciders.values():
            d.reset(rng)

    def act(self, engine: Engine) -> int:
        if "joint" in self.deciders:
            return self.deciders["joint"].decide(engine)
        return joint_action(self.deciders["mover"].decide(engine),
                            self.deciders["shooter"].decide(engine))


def _decider(info: PolicyInfo | None, builtin: str | None, role: str, frame_skip: int,
             policies, stochastic: bool) -> Decider:
    if builtin == "random":
        return RandomDecider(role)
    if builtin == "oracle":
        return OracleDecider(role, frame_skip)
    return PolicyDecider(policies(info), role, stochastic)


def make_controller(spec: EntrantSpec, policies, stochastic: bool) -> Controller:
    """A controller for ``spec``; ``policies(info)`` returns the worker's cached Policy."""
    if spec.builtin is not None:
        return Controller({"joint": _decider(None, spec.builtin, "joint", spec.frame_skip,
                                             policies, stochastic)})
    if spec.kind == "joint":
        return Controller({"joint": PolicyDecider(policies(spec.mover), "joint", stochastic)})
    return Controller({
        role: _decider(getattr(spec, role), getattr(spec, f"{role}_builtin"), role,
                       spec.frame_skip, policies, stochastic)
        for role in ("mover", "shooter")
    })


__all__ = [
    "BUILTINS",
    "ContractError",
    "Controller",
    "Decider",
    "EntrantError",
    "EntrantSpec",
    "builtin_entrant",
    "entrants_from_policies",
    "make_controller",
    "sampling_rng",
]
