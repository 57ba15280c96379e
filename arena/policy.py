"""Policy files by contract version 1: checked, then run with onnxruntime on one thread.

A policy file is untrusted input. It is read as bytes once, parsed as protobuf (never
unpickled), refused if it names external data or operators outside the standard ONNX domain,
checked against the contract, and only then handed to onnxruntime, from those same bytes.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import onnxruntime as ort

from arena.observation import ObservationSpec

CONTRACT_VERSION = "1"
MAX_FILE_BYTES = 64 * 2**20
MAX_CHANNELS = 16
MAX_SIDE = 1024
MAX_FRAME_SKIP = 64
OUTPUT_KINDS = ("logits", "q_values")
STANDARD_DOMAINS = ("", "ai.onnx")
_ALGO = re.compile(r"^[a-z][a-z0-9_-]{0,31}$")


def contract_metadata(role: str, algo: str, output: str, frame_skip: int,
                      obs: ObservationSpec | None = None) -> dict[str, str]:
    """The metadata contract 1 requires, plus the observation declarations of ``obs``."""
    meta = {
        "arena.contract": CONTRACT_VERSION,
        "arena.role": role,
        "arena.algo": algo,
        "arena.output": output,
        "arena.frame_skip": str(frame_skip),
    }
    if obs is not None:
        meta.update({
            "arena.screen": f"{obs.screen[0]}x{obs.screen[1]}",
            "arena.crop": ",".join(map(str, obs.crop)),
            "arena.stack_start": obs.stack_start,
            "arena.frames": obs.frames,
        })
    return meta


class ContractError(ValueError):
    """A policy file that breaks the contract; the message names the file and the fault."""

    def __init__(self, path: Path | str, reason: str) -> None:
        super().__init__(f"{path}: {reason}")
        self.path = str(path)
        self.reason = reason


@dataclass(frozen=True)
class PolicyInfo:
    """What a checked policy file declares."""

    path: str
    sha256: str
    role: str
    algo: str
    output: str
    frame_skip: int
    obs: ObservationSpec
    n_actions: int
    metadata: dict[str, str] = field(default_factory=dict, compare=False, hash=False)


def session_options() -> ort.SessionOptions:
    """onnxruntime options for a pinned worker: one thread, no spinning."""
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    opts.log_severity_level = 3
    opts.add_session_config_entry("session.intra_op.allow_spinning", "0")
    return opts


class Policy:
    """A checked policy file and its onnxruntime session."""

    def __init__(self, info: PolicyInfo, model_bytes: bytes) -> None:
        self.info = info
        self._session = ort.InferenceSession(
            model_bytes, sess_options=session_options(), providers=["CPUExecutionProvider"]
        )
        self._out = self._session.get_outputs()[0].name

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Outputs ``[batch, A]`` for observations ``[batch, C, H, W]`` float32."""
        return self._session.run([self._out], {"obs": obs})[0]


def read_policy_bytes(path: Path | str) -> bytes:
    p = Path(path)
    if not p.exists():
        raise ContractError(p, "no such file")
    if not p.is_file():
        raise ContractError(p, "not a regular file")
    size = p.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ContractError(p, f"{size} bytes is above the {MAX_FILE_BYTES // 2**20} MiB limit")
    return p.read_bytes()


def load_policy(path: Path | str, data: bytes | None = None) -> Policy:
    """Read, check and open one policy file; raises ContractError with a one-line reason."""
    import onnx
    from google.protobuf.message import DecodeError

    from arena.contract import check_metadata, check_model

    data = read_policy_bytes(path) if data is None else data
    try:
        model = onnx.load_model_from_string(data)
    except (DecodeError, ValueError, RuntimeError):
        raise ContractError(path, "not an ONNX model (it does not parse)") from None
    if not model.graph.node and not model.graph.output:
        raise ContractError(path, "not an ONNX model (it holds no graph)")
    meta, chw, n_actions = check_model(model, path)
    role, algo, output, frame_skip, spec = check_metadata(meta, chw, n_actions, path)
    info = PolicyInfo(
        path=str(path),
        sha256=hashlib.sha256(data).hexdigest(),
        role=role,
        algo=algo,
        output=output,
        frame_skip=frame_skip,
        obs=spec,
        n_actions=n_actions,
        metadata=meta,
    )
    try:
        policy = Policy(info, data)
        probe = policy(np.zeros((1, *spec.shape), dtype=np.float32))
    except Exception as e:  # onnxruntime's errors are untyped; the file is at fault
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ContractError(path, f"onnxruntime cannot run it: {first[:200]}") from None
    if probe.shape != (1, n_actions) or probe.dtype != np.float32:
        raise ContractError(path, f"it outputs {probe.shape} {probe.dtype}, not [1, {n_actions}]")
    return policy
