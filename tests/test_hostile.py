"""Hostile policy files, built here: each refused with one line before any game. And the
contract checker fuzzed: whatever the bytes, it answers with a policy or a ContractError."""


import numpy as np
import onnx
import pytest
from conftest import run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from onnx import TensorProto, helper

from arena.policy import MAX_FILE_BYTES, ContractError, load_policy
from arena.testing import external_data_model, linear_policy_model


def _obs_model(c, h, w, outputs=1):
    """Identity-like graph obs [b, c, h, w] -> ``outputs`` outputs, with given sizes."""
    inp = helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["b", c, h, w])
    outs = [helper.make_tensor_value_info(f"out{k}", TensorProto.FLOAT, ["b", 2])
            for k in range(outputs)]
    nodes = [helper.make_node("ReduceMean", ["obs"], [f"m{k}"], axes=[2, 3], keepdims=0)
             for k in range(outputs)]
    nodes += [helper.make_node("Slice", [f"m{k}", "st", "en", "ax"], [f"out{k}"])
              for k in range(outputs)]
    inits = [helper.make_tensor("st", TensorProto.INT64, [1], [0]),
             helper.make_tensor("en", TensorProto.INT64, [1], [2]),
             helper.make_tensor("ax", TensorProto.INT64, [1], [1])]
    graph = helper.make_graph(nodes, "g", [inp], outs, initializer=inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    helper.set_model_props(model, {"arena.contract": "1", "arena.role": "shooter",
                                   "arena.algo": "x", "arena.output": "logits",
                                   "arena.frame_skip": "4"})
    return model


def _one_line_refusal(path, fragment):
    with pytest.raises(ContractError) as e:
        load_policy(path)
    message = str(e.value)
    assert "\n" not in message and str(path) in message and fragment in message, message


@pytest.mark.parametrize("chw, fragment", [
    ((0, 30, 40), "positive sizes"),
    ((4, -3, 40), "positive sizes"),
    ((4, 30, 0), "positive sizes"),
    ((4, 30, 10**7), "beyond the limits"),
    ((10**4, 30, 40), "beyond the limits"),
])
def test_zero_negative_and_huge_dimensions_refused(tmp_path, chw, fragment):
    path = tmp_path / "dims.onnx"
    onnx.save(_obs_model(*chw), path)
    _one_line_refusal(path, fragment)


def test_the_probe_model_itself_is_fine(tmp_path):
    """The hostile variants above differ from a valid file only in what they break."""
    path = tmp_path / "ok.onnx"
    onnx.save(_obs_model(4, 30, 40), path)
    assert load_policy(path).info.n_actions == 2


def test_two_outputs_refused(tmp_path):
    path = tmp_path / "two.onnx"
    onnx.save(_obs_model(4, 30, 40, outputs=2), path)
    _one_line_refusal(path, "exactly one output")


def test_a_file_above_the_size_limit_is_refused_unread(tmp_path):
    path = tmp_path / "huge.onnx"
    with open(path, "wb") as f:  # sparse: costs no disk
        f.truncate(MAX_FILE_BYTES + 1)
    _one_line_refusal(path, "MiB limit")


def test_hostile_files_end_a_run_before_any_game(tmp_path):
    bad = tmp_path / "evil.onnx"
    bad.write_bytes(external_data_model("../../../etc/passwd").SerializeToString())
    proc = run_cli("run", bad, "--games", 2, "-l", tmp_path / "lb")
    assert proc.returncode == 1 and "external data" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert not (tmp_path / "lb").exists() or not any((tmp_path / "lb").iterdir())


VALID = linear_policy_model(shape=(2, 8, 8)).SerializeToString()
FUZZ = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


def _answers(tmp_path, data: bytes) -> None:
    """load_policy either opens the file or refuses it with a one-line ContractError."""
    path = tmp_path / "fuzz.onnx"
    path.write_bytes(data)
    try:
        policy = load_policy(path)
    except ContractError as e:
        assert "\n" not in str(e)
        return
    out = policy(np.zeros((1, *policy.info.obs.shape), np.float32))
    assert out.shape == (1, policy.info.n_actions)


@FUZZ
@given(st.binary(max_size=2048))
def test_fuzz_random_bytes(tmp_path, data):
    _answers(tmp_path, data)


@FUZZ
@given(st.lists(st.tuples(st.integers(0, len(VALID) - 1), st.integers(0, 255)),
                min_size=1, max_size=8),
       st.integers(0, len(VALID)))
def test_fuzz_a_valid_file_with_flipped_bytes_or_cut_short(tmp_path, flips, cut):
    data = bytearray(VALID)
    for pos, value in flips:
        data[pos] = value
    _answers(tmp_path, bytes(data[:cut] if cut % 3 == 0 else data))


_text = st.text(st.characters(codec="utf-8"), max_size=30)


@FUZZ
@given(st.dictionaries(st.sampled_from(["arena.contract", "arena.role", "arena.algo",
                                        "arena.output", "arena.frame_skip", "arena.screen",
                                        "arena.crop", "arena.stack_start", "arena.frames",
                                        "arena.junk"]), _text, max_size=10),
       st.lists(st.sampled_from(["arena.contract", "arena.role", "arena.algo",
                                 "arena.output", "arena.frame_skip"]), max_size=3))
def test_fuzz_metadata(tmp_path, meta, drop):
    model = linear_policy_model(shape=(2, 8, 8), metadata=meta, drop=tuple(drop))
    _answers(tmp_path, model.SerializeToString())


@FUZZ
@given(st.lists(st.one_of(st.integers(-5, 5000), st.text("abc", min_size=1, max_size=2)),
                min_size=0, max_size=6),
       st.sampled_from([TensorProto.FLOAT, TensorProto.INT64, TensorProto.DOUBLE,
                        TensorProto.UINT8]))
def test_fuzz_input_declarations(tmp_path, shape, elem):
    inp = helper.make_tensor_value_info("obs", elem, shape)
    out = helper.make_tensor_value_info("out", elem, ["b", 2])
    graph = helper.make_graph([helper.make_node("Identity", ["obs"], ["out"])], "g", [inp],
                              [out])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    helper.set_model_props(model, {"arena.contract": "1", "arena.role": "shooter",
                                   "arena.algo": "x", "arena.output": "logits",
                                   "arena.frame_skip": "4"})
    _answers(tmp_path, model.SerializeToString())


