"""Small random-weight policy files built with ``onnx.helper``, for tests and benchmarks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

from arena.actions import ROLE_ACTIONS
from arena.policy import contract_metadata


def linear_policy_model(
    role: str = "joint",
    algo: str = "test",
    shape: tuple[int, int, int] = (4, 30, 40),
    seed: int = 0,
    output: str = "logits",
    frame_skip: int = 4,
    n_actions: int | None = None,
    metadata: dict[str, str] | None = None,
    drop: tuple[str, ...] = (),
) -> onnx.ModelProto:
    """A linear policy ``obs / 255 -> flatten -> W x + b`` with random weights.

    ``metadata`` adds or overrides keys; ``drop`` removes required ones (to break the contract).
    """
    c, h, w = shape
    a = ROLE_ACTIONS[role] if n_actions is None else n_actions
    rng = np.random.default_rng(seed)
    weight = rng.normal(0.0, 1.0 / np.sqrt(c * h * w), (c * h * w, a)).astype(np.float32)
    bias = rng.normal(0.0, 0.1, a).astype(np.float32)
    nodes = [
        helper.make_node("Div", ["obs", "scale"], ["scaled"]),
        helper.make_node("Flatten", ["scaled"], ["flat"], axis=1),
        helper.make_node("MatMul", ["flat", "weight"], ["mm"]),
        helper.make_node("Add", ["mm", "bias"], ["out"]),
    ]
    graph = helper.make_graph(
        nodes,
        "linear_policy",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", c, h, w])],
        [helper.make_tensor_value_info("out", TensorProto.FLOAT, ["batch", a])],
        initializer=[
            numpy_helper.from_array(np.array(255.0, dtype=np.float32), "scale"),
            numpy_helper.from_array(weight, "weight"),
            numpy_helper.from_array(bias, "bias"),
        ],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    meta = contract_metadata(role, algo, output, frame_skip)
    meta.update(metadata or {})
    for key in drop:
        meta.pop(key, None)
    helper.set_model_props(model, meta)
    return model


def write_linear_policy(path: Path | str, **kwargs) -> Path:
    """Write ``linear_policy_model(**kwargs)`` to ``path``; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(linear_policy_model(**kwargs), path)
    return path


def external_data_model(location: str) -> onnx.ModelProto:
    """A linear policy whose weight claims to live in the external file ``location`` (a
    hostile file: the arena must refuse it without opening anything)."""
    model = linear_policy_model()
    weight = next(t for t in model.graph.initializer if t.name == "weight")
    weight.data_location = TensorProto.EXTERNAL
    entry = weight.external_data.add()
    entry.key, entry.value = "location", location
    weight.ClearField("raw_data")
    return model
