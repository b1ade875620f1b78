"""A bundle's policy behind one interface: ``policy(obs [45] float32) -> action [12] float32``.

Two runtimes: onnxruntime (``policy.onnx``, the default: no torch needed on the robot's computer) and TorchScript
(``policy.pt``). Both files take raw observations (the normaliser is folded in at export). The file's sha256 is
checked against the manifest before it is loaded.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from bfc.deploy.manifest import Manifest
from bfc.errors import BfcError

__all__ = ["OnnxPolicy", "Policy", "TorchScriptPolicy", "load_policy"]


@runtime_checkable
class Policy(Protocol):
    """Maps one observation to one action."""

    obs_dim: int
    action_dim: int

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Args: ``obs`` ``[obs_dim]`` float32. Returns: the action ``[action_dim]`` float32."""
        ...


class OnnxPolicy:
    """A policy run by onnxruntime on the CPU (one intra-op thread: the control loop runs alongside).

    Args:
        path: The ``.onnx`` file.
        obs_dim: Observation size.
        action_dim: Action size.
        input_name: The model's input name.
    """

    def __init__(self, path: str | Path, obs_dim: int, action_dim: int, input_name: str = "obs") -> None:
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        self.session = ort.InferenceSession(str(path), sess_options=options, providers=["CPUExecutionProvider"])
        self.input_name = input_name
        self.obs_dim = obs_dim
        self.action_dim = action_dim

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Run one observation ``[obs_dim]``; returns ``[action_dim]`` float32."""
        x = np.asarray(obs, dtype=np.float32).reshape(1, self.obs_dim)
        return self.session.run(None, {self.input_name: x})[0].reshape(self.action_dim)


class TorchScriptPolicy:
    """A policy run by TorchScript on the CPU.

    Args:
        path: The ``.pt`` file.
        obs_dim: Observation size.
        action_dim: Action size.
    """

    def __init__(self, path: str | Path, obs_dim: int, action_dim: int) -> None:
        import torch

        self._torch = torch
        with warnings.catch_warnings():  # torch 2.13 deprecates torch.jit.load; TorchScript files still load
            warnings.simplefilter("ignore", DeprecationWarning)
            self.module = torch.jit.load(str(path), map_location="cpu")
        self.module.eval()
        self.obs_dim = obs_dim
        self.action_dim = action_dim

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Run one observation ``[obs_dim]``; returns ``[action_dim]`` float32."""
        torch = self._torch
        x = torch.from_numpy(np.asarray(obs, dtype=np.float32).reshape(1, self.obs_dim))
        with torch.inference_mode():
            return self.module(x).numpy().reshape(self.action_dim).astype(np.float32, copy=False)


def load_policy(bundle: str | Path, runtime: str = "onnx", manifest: Manifest | None = None) -> Policy:
    """Load a bundle's policy.

    Args:
        bundle: The bundle directory.
        runtime: ``onnx`` (onnxruntime) or ``torchscript``.
        manifest: The bundle's manifest (read from ``bundle`` when not given).

    Returns:
        The policy.

    Raises:
        BfcError: Unknown runtime, the bundle lacks that format, or the file's sha256 does not match.
    """
    bundle = Path(bundle)
    manifest = manifest or Manifest.load(bundle)
    if runtime not in {"onnx", "torchscript"}:
        raise BfcError(f"unknown policy runtime {runtime!r}", fix="choose onnx or torchscript")
    entry = manifest.policy.get(runtime)
    if entry is None:
        raise BfcError(
            f"the bundle has no {runtime} policy (it has {sorted(manifest.policy)})",
            file=bundle,
            fix=f"re-export with --format {runtime} or pick another runtime",
        )
    path = manifest.verify_file(bundle, runtime)
    obs_dim, action_dim = manifest.obs.size, len(manifest.joints)
    if runtime == "onnx":
        return OnnxPolicy(path, obs_dim, action_dim, entry.input_name)
    return TorchScriptPolicy(path, obs_dim, action_dim)
