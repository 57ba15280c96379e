"""The replay buffer, the target update, the exploration schedule and MADDPG's critic form,
by hand; and the buffer's next observations against a real rollout."""

import numpy as np
import pytest
import torch
from torch import nn

from training.config import preset_config
from training.dqn import epsilon
from training.maddpg import joint_q
from training.replay import ReplayBuffer, update_target
from training.rollout import VecEnv, collect_rollout


def _frames(values, h=2, w=3):
    """Frames filled with one value each: [len(values), h, w] uint8-valued floats."""
    return np.stack([np.full((h, w), v, np.float32) for v in values])


def test_add_sample_and_wrap_by_hand():
    buf = ReplayBuffer(3, (2, 2, 3), agents=1)
    # Four transitions into a ring of three: the first is overwritten by the fourth.
    for k in range(4):
        obs = _frames([10 * k, 10 * k + 1])[None]
        buf.add(obs, np.array([[k]]), np.array([[k - 0.5]]), _frames([10 * k + 2]),
                np.array([k == 2]))
    assert len(buf) == 3 and buf.pos == 1
    assert buf.actions[:, 0].tolist() == [3, 1, 2]
    assert buf.rewards[:, 0].tolist() == [2.5, 0.5, 1.5]
    assert buf.dones.tolist() == [0.0, 0.0, 1.0]
    batch = buf.sample(200, torch.Generator().manual_seed(0))
    assert set(batch.actions[:, 0].tolist()) == {1, 2, 3}
    for a, o, n, d in zip(batch.actions[:, 0], batch.obs, batch.next_obs, batch.dones,
                          strict=True):
        k = int(a)
        # The observation as stored; the next is the stack moved on by the stored frame.
        assert o[:, 0, 0].tolist() == [10 * k, 10 * k + 1]
        assert n[:, 0, 0].tolist() == [10 * k + 1, 10 * k + 2]
        assert float(d) == (k == 2)


def test_the_buffer_refuses_float_frames():
    buf = ReplayBuffer(4, (1, 1, 1), agents=1)
    with pytest.raises(ValueError, match="uint8"):
        buf.add(np.full((1, 1, 1, 1), 0.5, np.float32), np.zeros((1, 1)), np.zeros((1, 1)),
                np.zeros((1, 1, 1)), np.zeros(1))


def test_save_and_load_round_trip(tmp_path):
    buf = ReplayBuffer(5, (2, 1, 1), agents=2)
    buf.add(np.arange(6, dtype=np.float32).reshape(3, 2, 1, 1), np.ones((3, 2)),
            np.full((3, 2), -1.0), np.zeros((3, 1, 1)), np.array([0, 1, 0]))
    buf.save(tmp_path / "b.npz")
    other = ReplayBuffer(5, (2, 1, 1), agents=2)
    other.load(tmp_path / "b.npz")
    assert (len(other), other.pos) == (3, 3)
    for key in ("obs", "next_frame", "actions", "rewards", "dones"):
        np.testing.assert_array_equal(getattr(other, key), getattr(buf, key))


def test_next_observations_match_a_real_rollout():
    """Rebuilt next observations equal the env's own for every step that did not end."""
    cfg = preset_config("fast", "dqn")

    class Random:
        role, reward_parts = "joint", ("r_move", "r_shoot", "r_hit")

        def act(self, obs):
            return np.random.default_rng(len(obs)).integers(6, size=len(obs)), np.zeros(len(obs))

    envs = VecEnv(2, cfg.obs, cfg.frame_skip, seed=3)
    try:
        rollout = collect_rollout(envs, [Random()], 40)
    finally:
        envs.close()
    buf = ReplayBuffer(80, cfg.obs.shape, agents=1)
    buf.add_rollout(rollout)
    obs = np.concatenate([rollout.obs, rollout.last_obs[None]])
    ended = rollout.terminated | rollout.truncated
    assert ended.any() and not ended.all()
    for t in range(40):
        for e in range(2):
            i = 2 * t + e
            assert buf.dones[i] == ended[t, e]
            rebuilt = np.concatenate([buf.obs[i, 1:], buf.next_frame[i][None]])
            if not ended[t, e]:
                np.testing.assert_array_equal(rebuilt, obs[t + 1, e])


def test_target_update_by_hand():
    online, target = nn.Linear(2, 1), nn.Linear(2, 1)
    with torch.no_grad():
        online.weight[:] = torch.tensor([[1.0, 2.0]])
        online.bias[:] = 4.0
        target.weight[:] = torch.tensor([[3.0, -2.0]])
        target.bias[:] = 0.0
    update_target(target, online, 0.25)  # 0.25 * online + 0.75 * target
    assert target.weight.tolist() == [[2.5, -1.0]] and target.bias.tolist() == [1.0]
    update_target(target, online, 1.0)  # a copy
    assert target.weight.tolist() == [[1.0, 2.0]] and target.bias.tolist() == [4.0]


def test_hard_target_updates_every_n_gradient_steps(tmp_path):
    """DQN's target network changes exactly on every target_every-th gradient step."""
    from training.agents import JOINT
    from training.dqn import DQN
    from training.rollout import Rollout

    cfg = preset_config("fast", "dqn").replace(learning_starts=4, minibatch=4, gradient_steps=1,
                                                target_every=3, torch_threads=1)
    torch.manual_seed(0)
    dqn = DQN(JOINT, cfg)
    shape = cfg.obs.shape
    rng = np.random.default_rng(0)
    rollout = Rollout(rng.integers(0, 256, (2, 4, *shape)).astype(np.float32),
                      [rng.integers(6, size=(2, 4))], [np.zeros((2, 4), np.float32)],
                      [np.full((2, 4), -4.0, np.float32)], np.zeros((2, 4), bool),
                      np.zeros((2, 4), bool), rng.integers(0, 256, (4, *shape)).astype(np.float32))
    gen = torch.Generator().manual_seed(0)

    def same():
        return all(torch.equal(a, b) for a, b in zip(dqn.q.parameters(),
                                                     dqn.q_target.parameters(), strict=True))

    assert same()
    history = []
    for _ in range(6):
        dqn.learn(rollout, gen)
        history.append(same())
    assert history == [False, False, True, False, False, True]


def test_epsilon_schedule_by_hand():
    cfg = preset_config("fast", "dqn").replace(steps=1000, eps_start=1.0, eps_end=0.1,
                                                eps_fraction=0.5)
    assert [round(epsilon(cfg, s), 6) for s in (0, 250, 500, 900)] == [1.0, 0.55, 0.1, 0.1]


def test_maddpg_critic_form_by_hand():
    q_all = torch.arange(6, dtype=torch.float32)[None]  # Q(m, s) = 2 m + s
    # One-hot (right = 2, shoot = 1) picks the joint action 2 * 2 + 1 = 5.
    assert joint_q(q_all, torch.tensor([[0.0, 0, 1]]), torch.tensor([[0.0, 1]])).item() == 5.0
    # Uniform mixes average: mean of 0..5.
    avg = joint_q(q_all, torch.full((1, 3), 1 / 3), torch.full((1, 2), 0.5)).item()
    assert avg == pytest.approx(2.5)
