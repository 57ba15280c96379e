"""The one observation pipeline of training and arena alike.

screen (grayscale) -> crop -> exact area resize to H x W -> optional uint8 rounding -> stack of
C frames, oldest first. Each policy file declares its own variant (``arena.screen``,
``arena.crop``, ``arena.stack_start``, ``arena.frames``), and each is honoured, because a
policy plays well only on what it was trained on.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

STACK_STARTS = ("repeat", "zeros")
FRAME_KINDS = ("float", "uint8")


@dataclass(frozen=True)
class ObservationSpec:
    """How screens become one policy's observation ``[C, H, W]`` float32, values 0-255."""

    channels: int = 4
    height: int = 84
    width: int = 84
    screen: tuple[int, int] = (160, 120)  # width, height of the engine's screen
    crop: tuple[int, int, int, int] = (0, 0, 0, 0)  # top, bottom, left, right
    stack_start: str = "repeat"
    frames: str = "float"

    def __post_init__(self) -> None:
        if min(self.channels, self.height, self.width) < 1:
            raise ValueError("observation channels, height and width must be >= 1")
        top, bottom, left, right = self.crop
        if min(self.crop) < 0:
            raise ValueError("crop margins must be >= 0")
        if top + bottom >= self.screen[1] or left + right >= self.screen[0]:
            raise ValueError(f"crop {self.crop} leaves nothing of a {self.screen} screen")
        if self.stack_start not in STACK_STARTS:
            raise ValueError(f"stack_start must be one of {STACK_STARTS}")
        if self.frames not in FRAME_KINDS:
            raise ValueError(f"frames must be one of {FRAME_KINDS}")

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.channels, self.height, self.width)


@lru_cache(maxsize=64)
def area_weights(n_in: int, n_out: int) -> np.ndarray:
    """``[n_out, n_in]`` matrix of exact area averaging along one axis.

    Output cell j covers input interval [j * s, (j + 1) * s) with s = n_in / n_out; each input
    cell contributes its overlap with that interval, divided by s. Rows sum to 1.
    """
    scale = n_in / n_out
    lo = np.arange(n_out)[:, None] * scale
    hi = lo + scale
    cells = np.arange(n_in)[None, :]
    overlap = np.clip(np.minimum(hi, cells + 1) - np.maximum(lo, cells), 0.0, None)
    weights = overlap / scale
    weights.setflags(write=False)
    return weights


def crop(frame: np.ndarray, margins: tuple[int, int, int, int]) -> np.ndarray:
    """``frame[top : H - bottom, left : W - right]`` (a view)."""
    top, bottom, left, right = margins
    h, w = frame.shape
    return frame[top : h - bottom, left : w - right]


def resize_area(frame: np.ndarray, height: int, width: int) -> np.ndarray:
    """Exact area-average resize of a 2-D frame to ``[height, width]`` float64."""
    h, w = frame.shape
    if (h, w) == (height, width):
        return frame.astype(np.float64)
    return area_weights(h, height) @ frame.astype(np.float64) @ area_weights(w, width).T


def round_half_up(frame: np.ndarray) -> np.ndarray:
    """Round to integers with .5 going up, as a uint8 pipeline stores frames."""
    return np.floor(frame + 0.5)


def preprocess(screen: np.ndarray, spec: ObservationSpec) -> np.ndarray:
    """One grayscale screen ``[h, w]`` -> one frame ``[H, W]`` float32 by ``spec``."""
    if screen.ndim != 2:
        raise ValueError(f"expected a grayscale screen [h, w], got shape {screen.shape}")
    frame = resize_area(crop(screen, spec.crop), spec.height, spec.width)
    if spec.frames == "uint8":
        frame = round_half_up(frame)
    return frame.astype(np.float32)


class FrameStack:
    """The last C preprocessed frames, oldest first, as one policy sees them."""

    def __init__(self, spec: ObservationSpec) -> None:
        self.spec = spec
        self._buf = np.zeros(spec.shape, dtype=np.float32)

    def reset(self, screen: np.ndarray) -> np.ndarray:
        """Start a game from its first screen. Returns the stack (a view: copy to keep it)."""
        frame = preprocess(screen, self.spec)
        if self.spec.stack_start == "repeat":
            self._buf[:] = frame
        else:
            self._buf[:-1] = 0.0
            self._buf[-1] = frame
        return self._buf

    def push(self, screen: np.ndarray) -> np.ndarray:
        """Add the newest screen, dropping the oldest. Returns the stack (a view)."""
        self._buf[:-1] = self._buf[1:]
        self._buf[-1] = preprocess(screen, self.spec)
        return self._buf
