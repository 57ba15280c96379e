"""Export a trained network to an ONNX policy file by contract v1.

The graph is written node by node with ``onnx.helper`` from the network's weights (the
network family is fixed: see ``networks.py``), so the file holds only standard operators and
inline weights, whatever torch's exporters do next.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper
from torch import nn

from arena.observation import ObservationSpec
from arena.policy import contract_metadata
from training.networks import PaperNet

OPSET = 17


def _arr(t) -> np.ndarray:
    return t.detach().cpu().numpy().astype(np.float32)


def network_model(net: PaperNet, output: str) -> onnx.ModelProto:
    """The network as an ONNX graph ``obs [batch, C, H, W] -> output [batch, A]``."""
    inits = [numpy_helper.from_array(np.array(1.0 / 255.0, np.float32), "scale")]
    nodes = [helper.make_node("Mul", ["obs", "scale"], ["x0"])]
    x = "x0"
    convs = [m for m in net.convs if isinstance(m, nn.Conv2d)]
    for i, conv in enumerate(convs):
        w, b = f"conv{i}.w", f"conv{i}.b"
        inits += [numpy_helper.from_array(_arr(conv.weight), w),
                  numpy_helper.from_array(_arr(conv.bias), b)]
        nodes += [
            helper.make_node("Conv", [x, w, b], [f"c{i}"], kernel_shape=list(conv.kernel_size),
                             strides=list(conv.stride)),
            helper.make_node("Relu", [f"c{i}"], [f"r{i}"]),
        ]
        x = f"r{i}"
    nodes.append(helper.make_node("Flatten", [x], ["flat"], axis=1))
    x = "flat"
    linears = [m for m in net.fc if hasattr(m, "weight")] + [net.out]
    for i, lin in enumerate(linears):
        w, b = f"fc{i}.w", f"fc{i}.b"
        inits += [numpy_helper.from_array(_arr(lin.weight), w),
                  numpy_helper.from_array(_arr(lin.bias), b)]
        last = i == len(linears) - 1
        y = output if last else f"g{i}"
        nodes.append(helper.make_node("Gemm", [x, w, b], [y], transB=1))
        if not last:
            nodes.append(helper.make_node("Relu", [y], [f"h{i}"]))
            x = f"h{i}"
    c, h, w = net.obs_shape
    graph = helper.make_graph(
        nodes, "paper_net",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", c, h, w])],
        [helper.make_tensor_value_info(output, TensorProto.FLOAT, ["batch", net.n_out])],
        initializer=inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                              producer_name="arena-training")
    model.ir_version = 8
    return model


def export_policy(net: PaperNet, path: Path | str, *, role: str, algo: str, output: str,
                  frame_skip: int, obs: ObservationSpec, train_seed: int | None = None,
                  train_steps: int | None = None, train_seconds: float | None = None,
                  config: dict | None = None, scenario: str = "basic") -> Path:
    """Write ``net`` as a contract-1 policy file with full metadata; returns the path."""
    model = network_model(net, output)
    meta = contract_metadata(role, algo, output, frame_skip, obs)
    meta.update({
        "arena.scenario": scenario,
        "arena.created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    })
    if train_seed is not None:
        meta["arena.train_seed"] = str(train_seed)
    if train_steps is not None:
        meta["arena.train_steps"] = str(train_steps)
    if train_seconds is not None:
        meta["arena.train_seconds"] = f"{train_seconds:.1f}"
    if config is not None:
        meta["arena.config"] = json.dumps(config, sort_keys=True)
    helper.set_model_props(model, meta)
    onnx.checker.check_model(model)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".onnx.tmp")
    tmp.write_bytes(model.SerializeToString())
    tmp.replace(path)
    return path
