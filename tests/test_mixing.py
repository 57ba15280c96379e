import pandas as pd
import pytest
from conftest import run_cli

from arena.entrants import EntrantError
from arena.mixing import all_mixes, candidates, discover, matrix, mix_entrant, resolve
from arena.store import VOLATILE
from arena.testing import write_linear_policy
from arena.tournament import run_tournament


@pytest.fixture
def folder(tmp_path):
    d = tmp_path / "policies"
    write_linear_policy(d / "pp.onnx", role="joint", algo="pp", seed=1)
    write_linear_policy(d / "ma_mover.onnx", role="mover", algo="ma", seed=2)
    write_linear_policy(d / "ma_shooter.onnx", role="shooter", algo="ma", seed=3)
    return d


def test_resolution_by_algo_path_builtin_and_joint_marginal(folder):
    infos = discover(folder).infos
    m = resolve("ma", "mover", infos)
    assert m.policy.role == "mover" and not m.projected
    j = resolve("pp", "shooter", infos)
    assert j.policy.role == "joint" and j.projected
    assert resolve("random", "mover", infos).builtin == "random"
    assert resolve(str(folder / "ma_shooter.onnx"), "shooter", infos).label == "ma"
    with pytest.raises(EntrantError, match="is a shooter, it cannot play the mover"):
        resolve(str(folder / "ma_shooter.onnx"), "mover", infos)
    with pytest.raises(EntrantError, match=r"no mover called 'zz' \(available: ma, oracle, pp"):
        resolve("zz", "mover", infos)


def test_ambiguous_name_lists_candidates(folder):
    write_linear_policy(folder / "ma2_mover.onnx", role="mover", algo="ma", seed=9)
    infos = discover(folder).infos
    with pytest.raises(EntrantError, match="ambiguous: .*ma2_mover.onnx.*ma_mover.onnx"):
        resolve("ma", "mover", infos)


def test_different_frame_skips_are_refused(folder):
    write_linear_policy(folder / "slow_shooter.onnx", role="shooter", algo="slow",
                        frame_skip=8)
    infos = discover(folder).infos
    with pytest.raises(EntrantError, match="frame skip"):
        mix_entrant(resolve("ma", "mover", infos), resolve("slow", "shooter", infos))
    specs, skipped = all_mixes(infos)
    assert any("slow" in s for s in skipped)
    assert not any(s.name.endswith("+slow") and not s.name.startswith("random") for s in specs)


def test_a_mix_plays_and_records_both_halves(folder, tmp_path):
    infos = discover(folder).infos
    spec = mix_entrant(resolve("ma", "mover", infos), resolve("pp", "shooter", infos))
    run = run_tournament([spec], games=3, seed=5, leaderboard=tmp_path / "lb")
    rows = run.rows
    assert set(rows["entrant"]) == {"ma+pp"} and set(rows["kind"]) == {"mix"}
    assert set(rows["mover_file"]) == {str(folder / "ma_mover.onnx")}
    assert set(rows["shooter_file"]) == {str(folder / "pp.onnx")}
    assert set(rows["mover_algo"]) == {"ma"} and set(rows["shooter_algo"]) == {"pp"}
    assert rows["mover_sha256"].iloc[0] != rows["shooter_sha256"].iloc[0]


def test_matrix_has_one_cell_per_pair_equal_to_single_mixes(folder, tmp_path):
    infos = discover(folder).infos
    specs, skipped = all_mixes(infos)
    movers = [h.label for h in candidates(infos, "mover") if h.builtin != "oracle"]
    shooters = [h.label for h in candidates(infos, "shooter") if h.builtin != "oracle"]
    assert not skipped and len(specs) == len(movers) * len(shooters) == 9
    run = run_tournament(specs, games=4, seed=11, workers=2, leaderboard=tmp_path / "lb")
    grid = matrix(run.rows)
    assert grid.shape == (3, 3) and grid.notna().all().all()
    single = run_tournament([mix_entrant(resolve("pp", "mover", infos),
                                         resolve("ma", "shooter", infos))],
                            games=4, seed=11, leaderboard=tmp_path / "lb")
    assert grid.loc["pp", "ma"] == single.rows["reward"].mean()
    cell = run.rows[run.rows["entrant"] == "pp+ma"].drop(columns=list(VOLATILE))
    pd.testing.assert_frame_equal(cell.reset_index(drop=True),
                                  single.rows.drop(columns=list(VOLATILE)))


def test_mix_cli_all_png_and_list(folder, tmp_path):
    lb, png = tmp_path / "lb", tmp_path / "m.png"
    proc = run_cli("mix", "--mover", "ma", "--shooter", "pp", "-p", folder, "--games", "2",
                   "-l", lb, check=True)
    assert "ma+pp" in proc.stdout
    proc = run_cli("mix", "--all", "-p", folder, "--games", "2", "-l", lb, "--png", png,
                   check=True)
    assert "mover \\ shooter" in proc.stdout and "random" in proc.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    listing = run_cli("list", "-p", folder, check=True)
    for name in ("pp.onnx", "ma_mover.onnx", "ma_shooter.onnx", "joint", "mover"):
        assert name in listing.stdout
    bad = run_cli("mix", "--mover", "nope", "--shooter", "pp", "-p", folder, "-l", lb)
    assert bad.returncode == 1 and "no mover called 'nope'" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
