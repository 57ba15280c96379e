"""Scenarios as data: one small frozen spec per scenario, read from ``scenarios/NAME.toml``."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import vizdoom

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"


class UnknownScenario(ValueError):
    """A scenario name with no definition; the message lists the known ones."""


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    config_path: Path
    buttons: tuple[str, ...]
    ammo_variable: str
    ammo_start: int
    timeout_tics: int
    frame_skip: int
    living_reward: float
    shot_reward: float
    kill_reward: float
    max_reward: float


def known_scenarios() -> list[str]:
    """Names of every scenario defined in ``scenarios/``."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def _resolve_config(name: str) -> Path:
    beside = SCENARIO_DIR / name
    if beside.is_file():
        return beside
    return Path(vizdoom.scenarios_path) / name


def load_scenario(name: str) -> Scenario:
    """The scenario called ``name``; raises UnknownScenario listing the known names."""
    path = SCENARIO_DIR / f"{name}.toml"
    if not name.isidentifier() or not path.is_file():
        known = ", ".join(known_scenarios()) or "none"
        raise UnknownScenario(f"unknown scenario {name!r} (known: {known})")
    data = tomllib.loads(path.read_text())
    return Scenario(
        name=data["name"],
        description=data["description"],
        config_path=_resolve_config(data["config"]),
        buttons=tuple(data["buttons"]),
        ammo_variable=data["ammo_variable"],
        ammo_start=int(data["ammo_start"]),
        timeout_tics=int(data["timeout_tics"]),
        frame_skip=int(data["frame_skip"]),
        living_reward=float(data["living_reward"]),
        shot_reward=float(data["shot_reward"]),
        kill_reward=float(data["kill_reward"]),
        max_reward=float(data["max_reward"]),
    )
