"""Mixes: a mover of one algorithm with a shooter of another, found by name in a policy
folder, and the cross-play matrix of every mover against every shooter."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from arena.entrants import BUILTINS, EntrantError, EntrantSpec
from arena.policy import ContractError, PolicyInfo, load_policy
from arena.scenarios import load_scenario

ROLES = ("mover", "shooter")


@dataclass(frozen=True)
class Half:
    """One half of a mix: a policy file playing ``role`` (a joint file by its marginal), or a
    built-in."""

    label: str
    role: str
    policy: PolicyInfo | None = None
    builtin: str | None = None

    @property
    def projected(self) -> bool:
        return self.policy is not None and self.policy.role == "joint"

    @property
    def frame_skip(self) -> int | None:
        return None if self.policy is None else self.policy.frame_skip


@dataclass(frozen=True)
class Discovered:
    infos: list[PolicyInfo]
    refused: list[ContractError]


def discover(folder: Path | str = "policies") -> Discovered:
    """Every ``*.onnx`` in ``folder`` checked by the contract; refused files kept aside."""
    infos, refused = [], []
    for path in sorted(Path(folder).glob("*.onnx")):
        try:
            infos.append(load_policy(path).info)
        except ContractError as e:
            refused.append(e)
    return Discovered(infos, refused)


def _half_from_info(info: PolicyInfo, role: str) -> Half:
    return Half(label=info.algo, role=role, policy=info)


def candidates(infos: list[PolicyInfo], role: str) -> list[Half]:
    """Every half that can play ``role``: files of that role, then joint files (by their
    marginal), then the built-ins."""
    own = [_half_from_info(i, role) for i in infos if i.role == role]
    joint = [_half_from_info(i, role) for i in infos if i.role == "joint"]
    return own + joint + [Half(label=b, role=role, builtin=b) for b in BUILTINS]


def resolve(name: str, role: str, infos: list[PolicyInfo]) -> Half:
    """The half called ``name`` for ``role``: a built-in, a path, or an ``arena.algo``."""
    if name in BUILTINS:
        return Half(label=name, role=role, builtin=name)
    path = Path(name)
    if path.suffix == ".onnx" or path.exists():
        info = load_policy(path).info
        if info.role not in (role, "joint"):
            raise EntrantError(f"{path} is a {info.role}, it cannot play the {role}")
        return _half_from_info(info, role)
    own = [i for i in infos if i.algo == name and i.role == role]
    joint = [i for i in infos if i.algo == name and i.role == "joint"]
    found = own or joint
    if len(found) == 1:
        return _half_from_info(found[0], role)
    if len(found) > 1:
        paths = ", ".join(i.path for i in found)
        raise EntrantError(f"--{role} {name} is ambiguous: {paths} (give a path)")
    names = sorted({h.label for h in candidates(infos, role)})
    raise EntrantError(f"no {role} called {name!r} (available: {', '.join(names)})")


def mix_entrant(mover: Half, shooter: Half, scenario: str = "basic") -> EntrantSpec:
    """The mix of two halves; refused if their files declare different frame skips or
    screens (one game has one of each). A built-in half follows the other half's frame skip,
    the scenario's when both are built in."""
    skips = {h.frame_skip for h in (mover, shooter)} - {None}
    name = f"{mover.label}+{shooter.label}"
    if len(skips) > 1:
        raise EntrantError(f"{name}: mover {mover.policy.path} plays at frame skip "
                           f"{mover.frame_skip}, shooter {shooter.policy.path} at "
                           f"{shooter.frame_skip}; one game has one frame skip")
    screens = {h.policy.obs.screen for h in (mover, shooter) if h.policy is not None}
    if len(screens) > 1:
        raise EntrantError(f"{name}: mover and shooter declare different screens "
                           f"{sorted(screens)}; one game renders one screen")
    frame_skip = skips.pop() if skips else load_scenario(scenario).frame_skip
    kwargs = {"screen": screens.pop()} if screens else {}
    return EntrantSpec(name=name, kind="mix", frame_skip=frame_skip, mover=mover.policy,
                       shooter=shooter.policy, mover_builtin=mover.builtin,
                       shooter_builtin=shooter.builtin, **kwargs)


def all_mixes(infos: list[PolicyInfo],
              scenario: str = "basic") -> tuple[list[EntrantSpec], list[str]]:
    """Every mover against every shooter (files, joint marginals and ``random``; the
    privileged oracle is left out), with the reasons for pairs that cannot play together."""
    def halves(role):
        return [h for h in candidates(infos, role) if h.builtin in (None, "random")]

    movers, shooters = halves("mover"), halves("shooter")
    for side in (movers, shooters):
        labels = [h.label for h in side]
        twice = sorted({x for x in labels if labels.count(x) > 1})
        if twice:
            raise EntrantError(f"several {side[0].role} files share arena.algo "
                               f"{', '.join(twice)}; mix them by path with --mover/--shooter")
    specs, skipped = [], []
    for m in movers:
        for s in shooters:
            try:
                specs.append(mix_entrant(m, s, scenario))
            except EntrantError as e:
                skipped.append(str(e))
    return specs, skipped


def matrix(rows: pd.DataFrame, value: str = "reward") -> pd.DataFrame:
    """Mover (rows) x shooter (columns) table of the mean of ``value`` over a mix run."""
    mixes = rows[rows["kind"] == "mix"]
    return mixes.pivot_table(index="mover_algo", columns="shooter_algo", values=value,
                             aggfunc="mean")


_CARD_SCORE = re.compile(r"final: mean reward \*\*(-?[0-9.]+)\*\*")


def card_score(folder: Path, algo: str) -> float | None:
    """The final score written in ``folder/ALGO.md``, if there is such a card."""
    card = Path(folder) / f"{algo}.md"
    if not card.is_file():
        return None
    match = _CARD_SCORE.search(card.read_text(errors="replace"))
    return float(match.group(1)) if match else None


def find_entrant(name: str, folder: Path | str = "policies",
                 scenario: str = "basic") -> EntrantSpec:
    """The entrant called ``name``: a built-in, ``MOVER+SHOOTER`` (a mix), a joint policy's
    path, or an entrant the folder's files make (a joint file's stem, a pair's algo)."""
    from arena.entrants import builtin_entrant, entrants_from_policies

    if name in BUILTINS:
        return builtin_entrant(name, load_scenario(scenario).frame_skip)
    infos = discover(folder).infos
    if "+" in name:
        mover, _, shooter = name.partition("+")
        return mix_entrant(resolve(mover, "mover", infos), resolve(shooter, "shooter", infos),
                           scenario)
    if Path(name).suffix == ".onnx":
        return entrants_from_policies([load_policy(name).info])[0]
    entrants = {e.name: e for e in entrants_from_policies(infos)}
    if name not in entrants:
        known = ", ".join(sorted([*entrants, *BUILTINS]))
        raise EntrantError(f"no entrant called {name!r} in {folder} (known: {known}; or "
                           "MOVER+SHOOTER for a mix)")
    return entrants[name]
