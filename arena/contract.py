"""Contract version 1, checked on the parsed file: graph, shapes, domains, metadata.

Only the process that admits a file needs this (and the onnx package, slow to import: about
1.3 s, mostly ml_dtypes); worker processes run already-admitted bytes, matched by hash.
"""

from __future__ import annotations

from pathlib import Path

import onnx

from arena.actions import ROLE_ACTIONS
from arena.engine import screen_resolution
from arena.observation import FRAME_KINDS, STACK_STARTS, ObservationSpec
from arena.policy import (
    _ALGO,
    CONTRACT_VERSION,
    MAX_CHANNELS,
    MAX_FRAME_SKIP,
    MAX_SIDE,
    OUTPUT_KINDS,
    STANDARD_DOMAINS,
    ContractError,
)


def _graph_tensors(graph: onnx.GraphProto):
    """Every tensor stored in a graph, its subgraphs included."""
    yield from graph.initializer
    for sparse in graph.sparse_initializer:
        yield sparse.values
        yield sparse.indices
    for node in graph.node:
        for attr in node.attribute:
            if attr.HasField("t"):
                yield attr.t
            yield from attr.tensors
            if attr.HasField("g"):
                yield from _graph_tensors(attr.g)
            for sub in attr.graphs:
                yield from _graph_tensors(sub)


def _dim(d: onnx.TensorShapeProto.Dimension) -> int | None:
    return d.dim_value if d.HasField("dim_value") else None


def _parse_pair(value: str, sep: str, n: int, what: str) -> tuple[int, ...]:
    parts = value.split(sep)
    if len(parts) != n or not all(p.strip().isdigit() for p in parts):
        raise ValueError(f"{what} must be {n} integers separated by {sep!r}, got {value!r}")
    return tuple(int(p) for p in parts)


def check_model(model: onnx.ModelProto, path: Path | str) -> tuple[dict[str, str], tuple, int]:
    """Check graph and metadata against contract v1; returns (metadata, obs CHW, outputs)."""

    def fail(reason: str):
        raise ContractError(path, reason)

    for t in _graph_tensors(model.graph):
        if t.data_location == onnx.TensorProto.EXTERNAL or t.external_data:
            fail("uses external data files, which the arena never loads")
    domains = {op.domain for op in model.opset_import}
    domains |= {n.domain for n in model.graph.node}
    custom = sorted(d for d in domains if d not in STANDARD_DOMAINS)
    if custom or model.functions:
        fail(f"uses custom operator domain(s) {custom or [f.domain for f in model.functions]}")
    try:
        onnx.checker.check_model(model)
    except Exception as e:  # onnx raises several types for a malformed graph
        fail(f"invalid ONNX graph: {str(e).splitlines()[0] if str(e) else type(e).__name__}")

    initialisers = {t.name for t in model.graph.initializer}
    inputs = [i for i in model.graph.input if i.name not in initialisers]
    if len(inputs) != 1:
        fail(f"must have exactly one input 'obs', has {len(inputs)}")
    (inp,) = inputs
    if inp.name != "obs":
        fail(f"its input is named {inp.name!r}, the contract names it 'obs'")
    tt = inp.type.tensor_type
    if tt.elem_type != onnx.TensorProto.FLOAT:
        fail("input 'obs' must be float32")
    dims = list(tt.shape.dim)
    if len(dims) != 4:
        fail(f"input 'obs' must be [batch, C, H, W], has rank {len(dims)}")
    if _dim(dims[0]) is not None:
        fail("input 'obs' must have a dynamic batch dimension")
    chw = tuple(_dim(d) for d in dims[1:])
    if any(v is None or v < 1 for v in chw):
        fail(f"input 'obs' must fix C, H, W to positive sizes, has {chw}")
    if chw[0] > MAX_CHANNELS or max(chw[1:]) > MAX_SIDE:
        fail(f"input 'obs' size {chw} is beyond the limits "
             f"(C <= {MAX_CHANNELS}, H, W <= {MAX_SIDE})")

    if len(model.graph.output) != 1:
        fail(f"must have exactly one output, has {len(model.graph.output)}")
    out = model.graph.output[0].type.tensor_type
    if out.elem_type != onnx.TensorProto.FLOAT:
        fail("its output must be float32")
    odims = list(out.shape.dim)
    if len(odims) != 2 or _dim(odims[1]) is None:
        fail("its output must be [batch, A] with A fixed")
    n_actions = _dim(odims[1])
    meta = {p.key: p.value for p in model.metadata_props}
    return meta, chw, n_actions


def check_metadata(
    meta: dict[str, str], chw: tuple, n_actions: int, path: Path | str
) -> tuple[str, str, str, int, ObservationSpec]:
    """Validate contract metadata; returns (role, algo, output, frame_skip, observation spec)."""

    def fail(reason: str):
        raise ContractError(path, reason)

    for key in ("arena.contract", "arena.role", "arena.algo", "arena.output", "arena.frame_skip"):
        if key not in meta:
            fail(f"metadata {key} is missing")
    if meta["arena.contract"] != CONTRACT_VERSION:
        fail(f"arena.contract is {meta['arena.contract']!r}, this arena reads contract 1")
    role = meta["arena.role"]
    if role not in ROLE_ACTIONS:
        fail(f"arena.role is {role!r}, must be one of {', '.join(ROLE_ACTIONS)}")
    if n_actions != ROLE_ACTIONS[role]:
        fail(f"a {role} must output {ROLE_ACTIONS[role]} values, this outputs {n_actions}")
    algo = meta["arena.algo"]
    if not _ALGO.match(algo):
        fail(f"arena.algo {algo!r} must be a short lowercase name like 'mappo'")
    output = meta["arena.output"]
    if output not in OUTPUT_KINDS:
        fail(f"arena.output is {output!r}, must be one of {', '.join(OUTPUT_KINDS)}")
    fs = meta["arena.frame_skip"]
    if not fs.isdigit() or not 1 <= int(fs) <= MAX_FRAME_SKIP:
        fail(f"arena.frame_skip is {fs!r}, must be an integer from 1 to {MAX_FRAME_SKIP}")
    try:
        screen = _parse_pair(meta.get("arena.screen", "160x120"), "x", 2, "arena.screen")
        screen_resolution(*screen)
        crop = _parse_pair(meta.get("arena.crop", "0,0,0,0"), ",", 4, "arena.crop")
        stack_start = meta.get("arena.stack_start", "repeat")
        if stack_start not in STACK_STARTS:
            raise ValueError(f"arena.stack_start must be one of {', '.join(STACK_STARTS)}")
        frames = meta.get("arena.frames", "float")
        if frames not in FRAME_KINDS:
            raise ValueError(f"arena.frames must be one of {', '.join(FRAME_KINDS)}")
        spec = ObservationSpec(*chw, screen=screen, crop=crop, stack_start=stack_start,
                               frames=frames)
    except ValueError as e:
        fail(str(e))
    return role, algo, output, int(fs), spec
