"""Nothing lost: killed workers and engines, interrupted and resumed runs, concurrent runs,
policies that output NaN. Real processes killed for real."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import onnx
import pandas as pd
import pytest
from conftest import ROOT, run_cli
from onnx import numpy_helper

from arena import load_leaderboard
from arena.runner import MAX_ATTEMPTS, Worker, play_games
from arena.store import VOLATILE
from arena.testing import linear_policy_model
from arena.tournament import build_entrants, run_tournament


def _children(pid: int, comm: str | None = None) -> list[int]:
    """Live child processes of ``pid`` (optionally only those named ``comm``)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        name = text[text.index("(") + 1:text.rindex(")")]
        fields = text[text.rindex(")") + 2:].split()
        if int(fields[1]) == pid and fields[0] != "Z" and comm in (None, name):
            found.append(int(stat.parent.name))
    return found


def _key(results):
    return [(r.entrant, r.game, r.seed, r.record) for r in results]


@pytest.fixture
def specs(policies):
    return build_entrants([str(policies["joint"])], builtins=("random",))


def test_a_worker_killed_with_sigkill_is_replaced_and_its_chunk_replayed(specs):
    reference = play_games(specs, 20, 7, in_process=True)
    killed = []

    def kill_a_worker(result):
        if not killed:
            # A pool worker (not multiprocessing's resource tracker, also a child).
            victim = next(pid for pid in _children(os.getpid())
                          if b"spawn_main" in Path(f"/proc/{pid}/cmdline").read_bytes())
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    failures = []
    results = play_games(specs, 20, 7, workers=2, on_result=kill_a_worker, failures=failures)
    assert killed and failures == []
    assert _key(results) == _key(reference)


def test_an_engine_killed_mid_run_is_restarted_and_the_game_replayed(specs):
    reference = play_games(specs, 12, 3, in_process=True)
    killed = []

    def kill_the_engine(result):
        if not killed:
            engines = _children(os.getpid(), "vizdoom")
            assert engines, "the in-process worker's engine is a child process"
            for pid in engines:
                os.kill(pid, signal.SIGKILL)
            killed.extend(engines)

    failures = []
    results = play_games(specs, 12, 3, in_process=True, on_result=kill_the_engine,
                         failures=failures)
    assert killed and failures == []
    assert _key(results) == _key(reference)


def test_games_that_fail_every_attempt_are_reported_and_the_rest_play(specs, monkeypatch):
    """A chunk that breaks its engine every time (a fault we cannot cause for real on
    demand, so faked): retried MAX_ATTEMPTS times, then reported; the other entrant plays."""
    real_play = Worker.play
    calls = []

    def play(self, entrant, games):
        if entrant == 1 and 5 in games:
            calls.append(games)
            raise RuntimeError("the engine died")
        return real_play(self, entrant, games)

    monkeypatch.setattr(Worker, "play", play)
    failures = []
    results = play_games(specs, 10, 0, in_process=True, failures=failures)
    assert len(calls) == MAX_ATTEMPTS
    assert sorted(f.game for f in failures) == [5, 6, 7, 8, 9]
    assert {f.entrant for f in failures} == {1} and "engine died" in failures[0].reason
    assert [(r.entrant, r.game) for r in results] == (
        [(0, g) for g in range(10)] + [(1, g) for g in range(5)])


def _arena(*args, **kw):
    env = {**os.environ, "COLUMNS": "160"}
    return subprocess.Popen([sys.executable, "-m", "arena", *map(str, args)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            **kw)


def _stable(df: pd.DataFrame) -> pd.DataFrame:
    cols = [c for c in df.columns if c not in VOLATILE]
    return df[cols].sort_values(["entrant", "game"]).reset_index(drop=True)


def _wait_for_parts(lb: Path, n: int, proc, timeout=120) -> None:
    t0 = time.monotonic()
    while len(list(lb.glob("run-*.part-*.parquet"))) < n:
        assert proc.poll() is None, "the run ended before it could be interrupted"
        assert time.monotonic() - t0 < timeout
        time.sleep(0.01)


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGINT])
def test_an_interrupted_run_keeps_its_games_and_the_same_command_finishes_it(tmp_path, how):
    lb = tmp_path / "lb"
    args = ["run", "--games", 150, "--workers", 1, "-l", lb]
    proc = _arena(*args)
    _wait_for_parts(lb, 3, proc)
    proc.send_signal(how)
    _, stderr = proc.communicate(timeout=60)
    kept = load_leaderboard(lb)
    assert 15 <= len(kept) < 300 and not kept.duplicated(["entrant", "game"]).any()
    if how == signal.SIGINT:
        assert proc.returncode == 130
        assert stderr.strip().splitlines()[-1].startswith("arena: interrupted")
        assert "Traceback" not in stderr
    # The same command plays only the missing games, in the same run.
    done = run_cli(*args, check=True)
    assert f"{len(kept)} of them from the interrupted run, resumed" in done.stderr
    rows = load_leaderboard(lb)
    assert rows["run_id"].nunique() == 1 and len(rows) == 300
    assert sorted(p.name for p in lb.iterdir()) == [f"run-{rows['run_id'][0]}.parquet"]
    # ... and ends with the rows of an uninterrupted run.
    fresh = tmp_path / "fresh"
    run_cli("run", "--games", 150, "--workers", 1, "-l", fresh, check=True)
    pd.testing.assert_frame_equal(_stable(rows), _stable(load_leaderboard(fresh)))


def test_resume_by_id_and_new(tmp_path):
    lb = tmp_path / "lb"
    args = ["run", "--games", 150, "--workers", 1, "-l", lb]
    proc = _arena(*args)
    _wait_for_parts(lb, 2, proc)
    proc.kill()
    proc.wait()
    run_id = load_leaderboard(lb)["run_id"][0]
    # A command that plays other games cannot take that run over ...
    other = run_cli("run", "--games", 100, "--workers", 1, "--resume", run_id, "-l", lb)
    assert other.returncode == 1 and "arena: error: --resume" in other.stderr
    assert len(other.stderr.strip().splitlines()) == 1
    # ... --new leaves it alone and starts another ...
    run_cli(*args, "--new", "--games", 5, check=True)
    assert load_leaderboard(lb)["run_id"].nunique() == 2
    # ... and --resume RUN_ID finishes it.
    run_cli(*args, "--resume", run_id, check=True)
    rows = load_leaderboard(lb)
    assert (rows["run_id"] == run_id).sum() == 300


def test_two_concurrent_runs_into_one_leaderboard_both_keep_every_row(tmp_path):
    lb = tmp_path / "lb"
    procs = [_arena("run", "--games", 40, "--workers", 1, "--seed", s, "-l", lb)
             for s in (0, 1000)]
    for p in procs:
        p.communicate(timeout=300)
        assert p.returncode == 0
    rows = load_leaderboard(lb)
    assert rows.groupby("run_id").size().tolist() == [80, 80]
    assert sorted(rows["base_seed"].unique()) == [0, 1000]


def _nan_policy(path: Path) -> Path:
    """A policy whose every output is NaN (its bias is): it passes the load-time checks,
    which run it once, and breaks the contract in play."""
    model = linear_policy_model(role="joint", algo="broken", seed=4)
    for init in model.graph.initializer:
        if init.name == "bias":
            init.CopyFrom(numpy_helper.from_array(
                np.full(numpy_helper.to_array(init).shape, np.nan, np.float32), "bias"))
    path.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, path)
    return path


def test_a_policy_that_outputs_nan_forfeits_and_the_others_play_on(tmp_path, policies):
    bad = _nan_policy(tmp_path / "bad" / "broken.onnx")
    specs = build_entrants([str(policies["joint"]), str(bad)], builtins=("random",))
    run = run_tournament(specs, games=4, seed=0, leaderboard=tmp_path / "lb")
    rows = run.rows
    broken = rows[rows["entrant"] == "broken"]
    assert len(broken) == 4 and broken["forfeit"].str.contains("broken.onnx output NaN").all()
    # It stood still for the rest of each game: no shot, a timeout.
    assert (broken["shots"] == 0).all() and broken["timed_out"].all()
    assert rows[rows["entrant"] != "broken"]["forfeit"].isna().all()
    assert len(rows) == 12
    proc = run_cli("run", bad, "--games", 2, "--workers", 1, "-l", tmp_path / "lb2")
    assert proc.returncode == 0
    assert "warning: broken forfeited 2 of 2 games" in proc.stderr
