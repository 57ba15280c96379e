import base64
import re

from conftest import run_cli

from arena import load_leaderboard
from arena.report import build_report
from arena.tournament import build_entrants, run_tournament


def test_report_of_a_small_real_run_has_every_section(tmp_path, policies):
    lb = tmp_path / "lb"
    run_tournament(build_entrants([str(policies["joint"])]), games=3, seed=1, leaderboard=lb)
    page = build_report(load_leaderboard(lb), tmp_path / "none", tmp_path / "rep").read_text()
    for title in ("Leaderboard", "Mean reward with 95% CI", "Reward per game",
                  "Steps and ammo", "This project beside the paper", "Missing"):
        assert f"<h2>{title}</h2>" in page
    assert "no mixes are stored" in page and "no training logs" in page
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    assert len(images) == 3
    for data in images:
        assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"
    assert "oracle *" in page and "leader" in page


def test_report_cli_with_mixes_and_curves(tmp_path, policies):
    lb, folder = tmp_path / "lb", policies["joint"].parent
    run_cli("run", policies["joint"], "--games", "2", "-l", lb, check=True)
    run_cli("mix", "--all", "-p", folder, "--games", "2", "-l", lb, check=True)
    proc = run_cli("report", "-l", lb, "-p", "policies", "--out", tmp_path / "r", check=True)
    page = (tmp_path / "r" / "index.html").read_text()
    assert "<h2>Cross-play (mover x shooter)</h2>" in page
    assert "<h2>Training curves</h2>" in page and "Missing" not in page
    assert "report written" in proc.stderr
