import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper

from arena.policy import ContractError, load_policy
from arena.testing import external_data_model, write_linear_policy


def _refused(path) -> str:
    with pytest.raises(ContractError) as e:
        load_policy(path)
    message = str(e.value)
    assert message.startswith(str(path)), "the message names the file"
    assert "\n" not in message
    return message


def _save(model, path):
    onnx.save(model, path)
    return path


def test_valid_policy_loads_and_runs(tmp_path):
    path = write_linear_policy(tmp_path / "p.onnx", role="mover", algo="mappo",
                               metadata={"arena.screen": "320x240", "arena.crop": "10,20,0,0"})
    policy = load_policy(path)
    info = policy.info
    assert (info.role, info.algo, info.output, info.frame_skip, info.n_actions) == (
        "mover", "mappo", "logits", 4, 3)
    assert info.obs.shape == (4, 30, 40)
    assert info.obs.screen == (320, 240) and info.obs.crop == (10, 20, 0, 0)
    assert len(info.sha256) == 64
    out = policy(np.zeros((5, 4, 30, 40), np.float32))
    assert out.shape == (5, 3) and out.dtype == np.float32


@pytest.mark.parametrize("kwargs, fault", [
    ({"n_actions": 5}, "must output 6"),
    ({"role": "mover", "n_actions": 6}, "must output 3"),
    ({"drop": ("arena.role",)}, "arena.role is missing"),
    ({"drop": ("arena.contract",)}, "arena.contract is missing"),
    ({"metadata": {"arena.contract": "2"}}, "contract 1"),
    ({"metadata": {"arena.role": "pilot"}}, "arena.role"),
    ({"metadata": {"arena.algo": "My Algo!"}}, "arena.algo"),
    ({"metadata": {"arena.output": "probs"}}, "arena.output"),
    ({"metadata": {"arena.frame_skip": "0"}}, "arena.frame_skip"),
    ({"metadata": {"arena.frame_skip": "four"}}, "arena.frame_skip"),
    ({"metadata": {"arena.screen": "123x45"}}, "no 123x45 screen"),
    ({"metadata": {"arena.crop": "1,2,3"}}, "arena.crop"),
    ({"metadata": {"arena.crop": "60,60,0,0"}}, "leaves nothing"),
    ({"metadata": {"arena.stack_start": "ones"}}, "arena.stack_start"),
    ({"metadata": {"arena.frames": "int8"}}, "arena.frames"),
])
def test_metadata_and_output_breaches(tmp_path, kwargs, fault):
    path = write_linear_policy(tmp_path / "bad.onnx", **kwargs)
    assert fault in _refused(path)


def _graph_model(inputs, outputs, nodes, initializers=(), domain=""):
    graph = helper.make_graph(nodes, "g", inputs, outputs, initializer=list(initializers))
    opsets = [helper.make_opsetid("", 17)]
    if domain:
        opsets.append(helper.make_opsetid(domain, 1))
    model = helper.make_model(graph, opset_imports=opsets)
    model.ir_version = 8
    helper.set_model_props(model, {"arena.contract": "1", "arena.role": "shooter",
                                   "arena.algo": "x", "arena.output": "logits",
                                   "arena.frame_skip": "4"})
    return model


def _vi(name, shape, elem=TensorProto.FLOAT):
    return helper.make_tensor_value_info(name, elem, shape)


def test_wrong_input_rank(tmp_path):
    model = _graph_model([_vi("obs", ["b", 2])], [_vi("out", ["b", 2])],
                         [helper.make_node("Identity", ["obs"], ["out"])])
    assert "rank 2" in _refused(_save(model, tmp_path / "rank.onnx"))


def test_wrong_input_name_and_type(tmp_path):
    model = _graph_model([_vi("x", ["b", 1, 1, 2])], [_vi("out", ["b", 2])],
                         [helper.make_node("Flatten", ["x"], ["out"])])
    assert "named 'x'" in _refused(_save(model, tmp_path / "name.onnx"))
    model = _graph_model([_vi("obs", ["b", 1, 1, 2], TensorProto.INT64)],
                         [_vi("out", ["b", 2], TensorProto.INT64)],
                         [helper.make_node("Flatten", ["obs"], ["out"])])
    assert "float32" in _refused(_save(model, tmp_path / "int.onnx"))


def test_fixed_batch_and_dynamic_sides_refused(tmp_path):
    node = [helper.make_node("Flatten", ["obs"], ["out"])]
    model = _graph_model([_vi("obs", [1, 1, 1, 2])], [_vi("out", [1, 2])], node)
    assert "dynamic batch" in _refused(_save(model, tmp_path / "fixed.onnx"))
    model = _graph_model([_vi("obs", ["b", 1, "h", 2])], [_vi("out", ["b", 2])], node)
    assert "fix C, H, W" in _refused(_save(model, tmp_path / "dyn.onnx"))


def test_two_inputs_refused(tmp_path):
    model = _graph_model([_vi("obs", ["b", 1, 1, 2]), _vi("extra", ["b", 2])],
                         [_vi("out", ["b", 2])],
                         [helper.make_node("Flatten", ["obs"], ["f"]),
                          helper.make_node("Add", ["f", "extra"], ["out"])])
    assert "exactly one input" in _refused(_save(model, tmp_path / "two.onnx"))


def test_custom_domain_refused(tmp_path):
    model = _graph_model([_vi("obs", ["b", 1, 1, 2])], [_vi("out", ["b", 2])],
                         [helper.make_node("Evil", ["obs"], ["out"], domain="com.evil")],
                         domain="com.evil")
    assert "custom operator domain" in _refused(_save(model, tmp_path / "custom.onnx"))


def test_external_data_refused(tmp_path):
    model = external_data_model("../../etc/passwd")
    path = tmp_path / "ext.onnx"
    path.write_bytes(model.SerializeToString())
    assert "external data" in _refused(path)


def test_not_onnx_and_missing(tmp_path):
    garbage = tmp_path / "garbage.onnx"
    garbage.write_bytes(b"\x00\xffnot a model at all" * 50)
    assert "not an ONNX model" in _refused(garbage)
    text = tmp_path / "notes.onnx"
    text.write_text("hello")
    assert "not an ONNX model" in _refused(text)
    assert "no such file" in _refused(tmp_path / "absent.onnx")
    assert "not a regular file" in _refused(tmp_path)
