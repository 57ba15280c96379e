"""One game as pictures: an animated GIF of the screen with each step's action overlaid, and
a strip of frames along the game marking when it moved, shot and hit (the paper's Fig. 5)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from arena.actions import joint_name, split_action
from arena.engine import Engine, GameRecord
from arena.entrants import EntrantSpec, make_controller, sampling_rng
from arena.policy import load_policy
from arena.scenarios import load_scenario

SCALE = 2


@dataclass
class Step:
    screen: np.ndarray  # the grayscale screen the action was chosen on
    action: int
    reward: float  # what this step earned
    shot: bool
    hit: bool


def record_game(spec: EntrantSpec, seed: int, scenario: str = "basic",
                stochastic: bool = False, base_seed: int = 0,
                game: int = 0) -> tuple[list[Step], GameRecord]:
    """Play the episode of engine seed ``seed`` with ``spec``, keeping every step."""
    policies = {}

    def policy(info):
        if info.sha256 not in policies:
            policies[info.sha256] = load_policy(info.path)
        return policies[info.sha256]

    controller = make_controller(spec, policy, stochastic)
    engine = Engine(load_scenario(scenario), spec.screen, objects=controller.needs_objects)
    try:
        engine.new_episode(seed)
        controller.reset(engine, sampling_rng(base_seed, game, spec.name))
        steps = []
        while not engine.finished:
            screen = engine.screen().copy()
            action = controller.act(engine)
            reward = engine.step(action, spec.frame_skip)
            steps.append(Step(screen, action, reward, engine.step_shots > 0,
                              engine.step_kills > 0))
        return steps, engine.record()
    finally:
        engine.close()


def _frame(step: Step, index: int, total: float) -> Image.Image:
    img = Image.fromarray(step.screen).convert("RGB")
    img = img.resize((img.width * SCALE, img.height * SCALE), Image.NEAREST)
    draw = ImageDraw.Draw(img)
    text = f"step {index + 1}  {joint_name(step.action)}  total {total:+.0f}"
    draw.rectangle([0, 0, img.width, 14], fill=(0, 0, 0))
    draw.text((4, 2), text, fill=(255, 255, 255))
    if step.hit:
        draw.text((4, img.height - 14), "HIT", fill=(255, 60, 60))
    elif step.shot:
        draw.text((4, img.height - 14), "shot", fill=(255, 200, 0))
    return img


def _frames(steps: list[Step]) -> list[Image.Image]:
    total, frames = 0.0, []
    for i, step in enumerate(steps):
        total += step.reward
        frames.append(_frame(step, i, total))
    return frames


def write_gif(steps: list[Step], path: Path | str, ms_per_step: int = 140) -> Path:
    """An animated GIF, one frame per decision step, the action and running reward on top."""
    frames = _frames(steps)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=ms_per_step,
                   loop=0)
    return Path(path)


def write_mp4(steps: list[Step], path: Path | str, fps: float = 7.0) -> Path:
    """The same animation as an H.264 MP4 (imageio with its bundled ffmpeg)."""
    import imageio.v2 as imageio

    with imageio.get_writer(path, fps=fps, codec="libx264", macro_block_size=8,
                            ffmpeg_log_level="error") as writer:
        for frame in _frames(steps):
            writer.append_data(np.asarray(frame))
    return Path(path)


WRITERS = {".gif": write_gif, ".mp4": write_mp4}


def write_strip(steps: list[Step], path: Path | str, title: str, most: int = 8) -> Path:
    """Up to ``most`` frames along the game side by side, each captioned with its step,
    action and whether the player moved, shot or hit."""
    picks = sorted(set(np.linspace(0, len(steps) - 1, min(most, len(steps))).round()
                       .astype(int)))
    tiles = []
    for i in picks:
        step = steps[i]
        move, shoot = split_action(step.action)
        marks = [m for m, on in (("moved", move != 0), ("shot", step.shot), ("HIT", step.hit))
                 if on]
        tile = Image.fromarray(step.screen).convert("RGB")
        tile = tile.resize((tile.width * SCALE, tile.height * SCALE), Image.NEAREST)
        canvas = Image.new("RGB", (tile.width, tile.height + 30), (255, 255, 255))
        canvas.paste(tile, (0, 0))
        draw = ImageDraw.Draw(canvas)
        draw.text((4, tile.height + 2), f"step {i + 1}: {joint_name(step.action)}",
                  fill=(0, 0, 0))
        draw.text((4, tile.height + 16), " ".join(marks) or "-", fill=(180, 0, 0))
        tiles.append(canvas)
    width = sum(t.width for t in tiles) + 4 * (len(tiles) - 1)
    strip = Image.new("RGB", (width, tiles[0].height + 18), (255, 255, 255))
    ImageDraw.Draw(strip).text((4, 2), title, fill=(0, 0, 0))
    x = 0
    for t in tiles:
        strip.paste(t, (x, 18))
        x += t.width + 4
    strip.save(path)
    return Path(path)
