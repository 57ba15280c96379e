from conftest import run_cli
from PIL import Image

from arena.entrants import builtin_entrant
from arena.recording import record_game, write_gif, write_mp4, write_strip


def test_recording_has_one_frame_per_step(tmp_path):
    steps, record = record_game(builtin_entrant("random", 4), seed=100005)
    assert len(steps) == record.steps > 0
    assert sum(s.shot for s in steps) == record.shots
    assert any(s.hit for s in steps) == record.killed
    gif = write_gif(steps, tmp_path / "g.gif")
    with Image.open(gif) as im:
        assert im.n_frames == record.steps and im.size == (320, 240)
    import imageio.v3 as iio

    video = iio.imread(write_mp4(steps, tmp_path / "g.mp4"))
    assert video.shape == (record.steps, 240, 320, 3)
    strip = write_strip(steps, tmp_path / "s.png", "random")
    with Image.open(strip) as im:
        assert im.width == min(8, record.steps) * 320 + 4 * (min(8, record.steps) - 1)


def test_record_cli(tmp_path, policies):
    out = tmp_path / "oracle.gif"
    proc = run_cli("record", "oracle", "--out", out, "--seed", "100001", check=True)
    assert "oracle (privileged)" in proc.stderr
    assert out.exists() and (tmp_path / "oracle_strip.png").exists()
    joint = run_cli("record", policies["joint"], "--out", tmp_path / "a.gif", check=True)
    assert "A, seed 100000" in joint.stderr
    bad = run_cli("record", "oracle", "--out", tmp_path / "x.avi")
    assert bad.returncode == 1 and len(bad.stderr.strip().splitlines()) == 1
    unknown = run_cli("record", "nobody", "--out", out, "-p", tmp_path)
    assert unknown.returncode == 1 and "no entrant called 'nobody'" in unknown.stderr
