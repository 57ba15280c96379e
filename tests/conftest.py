import os
import subprocess
import sys
from pathlib import Path

import pytest

from arena.testing import write_linear_policy

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def policies(tmp_path):
    """A joint file A and a mover/shooter pair B, small random-weight linear policies."""
    d = tmp_path / "policies"
    return {
        "joint": write_linear_policy(d / "A.onnx", role="joint", algo="alpha", seed=1),
        "mover": write_linear_policy(d / "B_mover.onnx", role="mover", algo="beta", seed=2,
                                     shape=(2, 24, 32)),
        "shooter": write_linear_policy(d / "B_shooter.onnx", role="shooter", algo="beta",
                                       seed=3, shape=(3, 30, 40),
                                       metadata={"arena.stack_start": "zeros",
                                                 "arena.frames": "uint8"}),
    }


def run_cli(*args, cwd=None, check=False):
    """Run the real ``arena`` console script; returns the CompletedProcess."""
    env = {**os.environ, "COLUMNS": "160"}
    proc = subprocess.run([sys.executable, "-m", "arena", *map(str, args)], cwd=cwd or ROOT,
                          capture_output=True, text=True, env=env, timeout=300)
    if check and proc.returncode != 0:
        raise AssertionError(f"arena {args} failed ({proc.returncode}):\n{proc.stderr}")
    return proc
