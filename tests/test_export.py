import json

import numpy as np
import pytest
import torch

from arena.policy import load_policy
from training.config import TrainConfig
from training.export import export_policy
from training.networks import PaperNet


@pytest.mark.parametrize("role, n", [("joint", 6), ("mover", 3), ("shooter", 2)])
def test_torch_and_onnxruntime_agree(tmp_path, role, n):
    cfg = TrainConfig()
    torch.manual_seed(0)
    net = PaperNet(cfg.obs.shape, n)
    path = export_policy(net, tmp_path / f"p_{role}.onnx", role=role, algo="ppo",
                         output="logits", frame_skip=4, obs=cfg.obs, train_seed=3,
                         train_steps=1000, train_seconds=12.5, config=cfg.to_dict())
    policy = load_policy(path)
    obs = np.random.default_rng(1).uniform(0, 255, (32, *cfg.obs.shape)).astype(np.float32)
    ours = policy(obs)
    theirs = net(torch.from_numpy(obs)).detach().numpy()
    np.testing.assert_allclose(ours, theirs, atol=1e-5, rtol=0)
    np.testing.assert_array_equal(ours.argmax(1), theirs.argmax(1))
    info = policy.info
    assert (info.role, info.algo, info.frame_skip) == (role, "ppo", 4)
    assert info.obs == cfg.obs
    meta = info.metadata
    assert meta["arena.train_seed"] == "3" and meta["arena.train_steps"] == "1000"
    assert json.loads(meta["arena.config"])["crop"] == cfg.crop


def test_paper_network_size():
    net = PaperNet((4, 84, 84), 3)
    assert sum(p.numel() for p in net.parameters()) == 333_827  # PAPER.md: about 334k
