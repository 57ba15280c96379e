import numpy as np
import pytest

from training.advantages import discounted_returns, gae, next_values

VALUES = np.array([[0.5], [0.4], [0.3]])
LAST = np.array([0.2])
REWARDS = np.array([[1.0], [0.0], [2.0]])
NO = np.zeros((3, 1), bool)


def _flags(t):
    f = NO.copy()
    f[t] = True
    return f


def test_gae_without_episode_ends_by_hand():
    nxt = next_values(VALUES, LAST, NO, NO)
    np.testing.assert_allclose(nxt[:, 0], [0.4, 0.3, 0.2])
    adv, ret = gae(REWARDS, VALUES, nxt, NO.astype(float), gamma=0.9, lam=0.5)
    # deltas 0.86, -0.13, 1.88; A2 = 1.88, A1 = -0.13 + 0.45 * 1.88, A0 = 0.86 + 0.45 * A1
    np.testing.assert_allclose(adv[:, 0], [1.1822, 0.716, 1.88])
    np.testing.assert_allclose(ret, adv + VALUES)


def test_gae_terminal_step_has_no_future():
    term = _flags(1)
    nxt = next_values(VALUES, LAST, term, NO)
    assert nxt[1, 0] == 0.0
    adv, _ = gae(REWARDS, VALUES, nxt, term.astype(float), gamma=0.9, lam=0.5)
    np.testing.assert_allclose(adv[:, 0], [0.68, -0.4, 1.88])


def test_gae_timeout_bootstraps_from_its_own_state():
    trunc = _flags(1)
    nxt = next_values(VALUES, LAST, NO, trunc)
    assert nxt[1, 0] == pytest.approx(0.4)
    adv, _ = gae(REWARDS, VALUES, nxt, trunc.astype(float), gamma=0.9, lam=0.5)
    np.testing.assert_allclose(adv[:, 0], [0.842, -0.04, 1.88])


def test_lambda_one_gives_discounted_returns_minus_values():
    nxt = next_values(VALUES, LAST, NO, NO)
    adv, ret = gae(REWARDS, VALUES, nxt, NO.astype(float), gamma=0.9, lam=1.0)
    expected = discounted_returns(REWARDS, NO.astype(float), LAST, gamma=0.9)
    np.testing.assert_allclose(ret, expected)
    # R2 = 2 + 0.9 * 0.2, R1 = 0.9 * R2, R0 = 1 + 0.9 * R1
    np.testing.assert_allclose(expected[:, 0], [1 + 0.81 * 2.18, 0.9 * 2.18, 2.18])


def test_returns_stop_at_episode_end():
    done = _flags(0).astype(float)
    out = discounted_returns(REWARDS, done, LAST, gamma=0.5)
    np.testing.assert_allclose(out[:, 0], [1.0, 0.5 * 2.1, 2.1])
