"""arena: seeded ViZDoom tournaments for ONNX policies, every game kept in a Parquet leaderboard."""

import os

# One thread per process for every numeric library, set before numpy or onnxruntime load:
# OpenBLAS's spinning threads starve a pinned game worker (measured 27x slower; PAPER.md).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

__version__ = "0.1.0"


def load_leaderboard(path="leaderboard", **filters):
    """Every stored game row under ``path`` as a pandas DataFrame (see ``arena.store``)."""
    from arena.store import load_leaderboard as _load

    return _load(path, **filters)


__all__ = ["__version__", "load_leaderboard"]
