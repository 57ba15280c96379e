import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from arena.env import ArenaEnv
from arena.observation import ObservationSpec
from arena.scenarios import UnknownScenario, load_scenario


@pytest.fixture
def env():
    e = ArenaEnv(obs=ObservationSpec(4, 30, 40))
    yield e
    e.close()


def test_passes_gymnasium_checker(env):
    check_env(env, skip_render_check=True)


def test_seeded_reset_replays_the_episode(env):
    def play(seed):
        obs, _ = env.reset(seed=seed)
        frames, rewards = [obs.copy()], []
        for a in [(1, 0), (1, 0), (2, 1), (0, 0), (0, 1)]:
            obs, r, *_ = env.step(a)
            frames.append(obs.copy())
            rewards.append(r)
        return np.stack(frames), rewards

    f1, r1 = play(11)
    play(12)
    f2, r2 = play(11)
    np.testing.assert_array_equal(f1, f2)
    assert r1 == r2


def test_timeout_is_truncated_and_rewards_decompose(env):
    env.reset(seed=3)  # a spawn off to the side: standing and shooting never hits
    total, parts = 0.0, np.zeros(3)
    while True:
        _, r, terminated, truncated, info = env.step((0, 1))  # stand and shoot
        total += r
        parts += [info["r_move"], info["r_shoot"], info["r_hit"]]
        if terminated or truncated:
            break
    record = info["record"]
    assert truncated and not terminated, "standing still never lines up a side-offset monster"
    assert record.timed_out and not record.killed and record.tics == 300
    assert total == pytest.approx(record.reward)
    assert parts[0] == pytest.approx(-300.0)  # one point per tic
    assert parts[1] == pytest.approx(-5.0 * record.shots) and record.shots > 0
    assert record.ammo_left == 50 - record.shots
    assert parts[2] == 0.0


def _stand_and_shoot(env, seed):
    env.reset(seed=seed)
    hits = 0.0
    while True:
        _, _, terminated, truncated, info = env.step((0, 1))
        hits += info["r_hit"]
        if terminated or truncated:
            return terminated, truncated, hits, info["record"]


def test_kill_is_terminated_with_the_hit_reward(env):
    # Some spawns put the monster in line with the player: standing and shooting kills it.
    for seed in range(40):
        terminated, truncated, hits, record = _stand_and_shoot(env, seed)
        if record.killed:
            break
    else:
        pytest.fail("no spawn in 40 seeds was in line with the player")
    assert terminated and not truncated and not record.timed_out
    assert hits == 106.0
    assert record.reward == 106.0 - 5.0 * record.shots - record.tics


def test_unknown_scenario_lists_known():
    with pytest.raises(UnknownScenario, match="known: basic"):
        load_scenario("deathmatch_xl")
    assert load_scenario("basic").timeout_tics == 300
