"""One ViZDoom game process, configured from a scenario, and the record of a finished game."""

from __future__ import annotations

import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import vizdoom as vzd

from arena.actions import JOINT_BUTTONS
from arena.scenarios import Scenario

DEFAULT_SCREEN = (160, 120)


def screen_resolution(width: int, height: int) -> vzd.ScreenResolution:
    """The engine's resolution enum for ``width x height``; ValueError if it has none."""
    try:
        return getattr(vzd.ScreenResolution, f"RES_{width}X{height}")
    except AttributeError:
        raise ValueError(f"ViZDoom has no {width}x{height} screen resolution") from None


@dataclass(frozen=True)
class GameRecord:
    """What one finished game scored and how."""

    reward: float
    steps: int
    tics: int
    shots: int
    ammo_left: int
    killed: bool
    timed_out: bool

    def as_dict(self) -> dict:
        return asdict(self)


class Engine:
    """A headless DoomGame for one scenario and screen size, reused across games."""

    def __init__(
        self,
        scenario: Scenario,
        screen: tuple[int, int] = DEFAULT_SCREEN,
        objects: bool = False,
    ) -> None:
        self.scenario = scenario
        self.screen_size = screen
        game = vzd.DoomGame()
        game.load_config(str(scenario.config_path))
        # The engine writes its settings file here instead of the user's working directory.
        game.set_doom_config_path(str(Path(tempfile.gettempdir()) / "arena-vizdoom.ini"))
        game.set_window_visible(False)
        game.set_mode(vzd.Mode.PLAYER)
        game.set_screen_resolution(screen_resolution(*screen))
        game.set_screen_format(vzd.ScreenFormat.GRAY8)
        game.set_episode_timeout(scenario.timeout_tics)
        game.set_objects_info_enabled(objects)
        self._ammo_var = getattr(vzd.GameVariable, scenario.ammo_variable)
        game.add_available_game_variable(vzd.GameVariable.KILLCOUNT)
        names = tuple(b.name for b in game.get_available_buttons())
        if names != scenario.buttons:
            raise ValueError(f"{scenario.config_path} has buttons {names}, want {scenario.buttons}")
        game.init()
        self.game = game
        self._reset_counters()

    def _reset_counters(self) -> None:
        self.steps = 0
        self.tics = 0
        self.step_shots = 0
        self.step_kills = 0
        self._ammo, self._kills = self.ammo(), self.kills()

    def new_episode(self, seed: int) -> np.ndarray:
        """Start the episode of ``seed`` (seeded immediately before it) and return its screen."""
        self.game.set_seed(seed)
        self.game.new_episode()
        self._reset_counters()
        return self.screen()

    def step(self, joint: int, frame_skip: int) -> float:
        """Hold joint action ``joint`` for ``frame_skip`` tics; the reward they earned.

        Afterwards ``step_shots`` and ``step_kills`` hold what this step fired and killed.
        """
        before = self.game.get_episode_time()
        reward = self.game.make_action(JOINT_BUTTONS[joint], frame_skip)
        ammo, kills = self.ammo(), self.kills()
        self.step_shots, self.step_kills = self._ammo - ammo, kills - self._kills
        self._ammo, self._kills = ammo, kills
        self.steps += 1
        after = self.game.get_episode_time()
        if after > 0:
            self.tics += after - before
        else:
            # A kill ends the episode and the engine then reports time 0; the tics this
            # step ran are what the living cost charged for, the rest of its reward aside.
            sc = self.scenario
            rest = reward - sc.shot_reward * self.step_shots - sc.kill_reward * self.step_kills
            self.tics += round(rest / sc.living_reward)
        return reward

    @property
    def finished(self) -> bool:
        return self.game.is_episode_finished()

    def screen(self) -> np.ndarray:
        """The current grayscale screen, ``[height, width]`` uint8."""
        return self.game.get_state().screen_buffer

    def state(self) -> vzd.GameState:
        return self.game.get_state()

    def ammo(self) -> int:
        """Ammo left now (readable after the episode ends too)."""
        return int(self.game.get_game_variable(self._ammo_var))

    def kills(self) -> int:
        return int(self.game.get_game_variable(vzd.GameVariable.KILLCOUNT))

    def record(self) -> GameRecord:
        """The record of the episode played so far (final once ``finished``)."""
        g = self.game
        ammo = self.ammo()
        return GameRecord(
            reward=float(g.get_total_reward()),
            steps=self.steps,
            tics=self.tics,
            shots=self.scenario.ammo_start - ammo,
            ammo_left=ammo,
            killed=self.kills() > 0,
            timed_out=bool(g.is_episode_timeout_reached()),
        )

    def close(self) -> None:
        self.game.close()
