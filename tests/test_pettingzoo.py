from pettingzoo.test import parallel_api_test

from training.config import TrainConfig
from training.pettingzoo_env import MoverShooterEnv


def test_parallel_api():
    env = MoverShooterEnv(obs=TrainConfig().obs)
    parallel_api_test(env, num_cycles=100)
    env.close()


def test_each_agent_is_paid_its_own_part():
    env = MoverShooterEnv(obs=TrainConfig().obs)
    env.reset(seed=3)
    total = {"mover": 0.0, "shooter": 0.0}
    while env.agents:
        _, rewards, *_ = env.step({"mover": 0, "shooter": 1})
        for a, r in rewards.items():
            total[a] += r
    # Standing and shooting at a side-offset monster: the mover pays the time, the shooter
    # the shots, and nobody is paid a hit.
    assert total["mover"] == -300.0
    assert total["shooter"] < 0 and total["shooter"] % 5 == 0
    env.close()
