import json

import pandas as pd
import pytest
from conftest import run_cli

from arena.testing import write_linear_policy


def _one_line_error(proc, *fragments):
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    for f in fragments:
        assert f in lines[0], lines[0]
    return lines[0]


def test_run_end_to_end_then_leaderboard_export(tmp_path, policies):
    lb = tmp_path / "lb"
    args = ["run", policies["joint"], policies["mover"], policies["shooter"], "--games", "4",
            "--seed", "7", "--workers", "2", "-l", lb]
    proc = run_cli(*args, check=True)
    for name in ("A", "beta", "oracle*", "random", "privileged"):
        assert name in proc.stdout
    assert "16 games stored" in proc.stderr
    files = list(lb.glob("run-*.parquet"))
    assert len(files) == 1
    stored = pd.read_parquet(files[0])
    assert len(stored) == 16 and set(stored["entrant"]) == {"A", "beta", "oracle", "random"}

    board = run_cli("leaderboard", "-l", lb, check=True)
    assert "oracle*" in board.stdout and "beta" in board.stdout
    only = run_cli("leaderboard", "-l", lb, "--entrant", "beta", check=True)
    assert "beta" in only.stdout and "random" not in only.stdout

    for suffix in ("parquet", "csv", "json"):
        out = tmp_path / f"rows.{suffix}"
        run_cli("export", out, "-l", lb, "--entrant", "A", check=True)
        if suffix == "parquet":
            df = pd.read_parquet(out)
        elif suffix == "csv":
            df = pd.read_csv(out)
        else:
            df = pd.DataFrame(json.loads(out.read_text()))
        assert len(df) == 4 and set(df["entrant"]) == {"A"}
        assert df["reward"].tolist() == stored[stored.entrant == "A"]["reward"].tolist()


def test_inspect_shows_declarations_and_refuses_breaches(tmp_path, policies):
    proc = run_cli("inspect", policies["shooter"], check=True)
    assert "accepted" in proc.stdout and "shooter / beta" in proc.stdout
    assert "zeros" in proc.stdout and "uint8" in proc.stdout
    bad = write_linear_policy(tmp_path / "bad.onnx", n_actions=4)
    _one_line_error(run_cli("inspect", bad), "bad.onnx", "must output 6")


@pytest.mark.parametrize("make_args, fragments", [
    (lambda d, p: ["run", d / "nothing*.onnx"], ["matches no file"]),
    (lambda d, p: ["run", d / "absent.onnx"], ["absent.onnx", "no such file"]),
    (lambda d, p: ["run", p["joint"], "--games", "0"], ["--games"]),
    (lambda d, p: ["run", p["joint"], "--games", "-3"], ["--games"]),
    (lambda d, p: ["run", p["joint"], "--workers", "0"], ["--workers"]),
    (lambda d, p: ["run", p["joint"], "--workers", "999"], ["--workers"]),
    (lambda d, p: ["run", p["joint"], "--seed", "abc"], ["--seed"]),
    (lambda d, p: ["run", p["joint"], "--scenario", "nope"], ["unknown scenario", "basic"]),
    (lambda d, p: ["run", p["mover"]], ["B_mover.onnx", "no shooter"]),
    (lambda d, p: ["run", p["joint"], "--bogus"], ["--bogus"]),
    (lambda d, p: ["export", d / "rows.xlsx", "-l", d], ["unknown format"]),
    (lambda d, p: ["leaderboard", "-l", d / "none"], ["no such leaderboard"]),
])
def test_user_errors_are_one_line(tmp_path, policies, make_args, fragments):
    _one_line_error(run_cli(*make_args(tmp_path, policies)), *fragments)


def test_bad_policy_file_refused_and_nothing_recorded_lost(tmp_path, policies):
    lb = tmp_path / "lb"
    run_cli("run", policies["joint"], "--games", "2", "--no-builtins", "-l", lb, check=True)
    before = {p.name: p.read_bytes() for p in lb.iterdir()}
    garbage = tmp_path / "garbage.onnx"
    garbage.write_bytes(b"this is not a model" * 20)
    _one_line_error(run_cli("run", policies["joint"], garbage, "-l", lb), "garbage.onnx",
                    "not an ONNX model")
    assert {p.name: p.read_bytes() for p in lb.iterdir()} == before
