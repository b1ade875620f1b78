"""The interface of a batched torch env: N envs stepped together, tensors in and out, auto-reset.

bfc's own envs (the toy point mass here, the Go1 later) implement it; :mod:`bfc.inject.rsl_rl` turns
one into an rsl-rl ``VecEnv`` with the barrier added on the env's device, and
:class:`bfc.envs.single.SingleEnvView` shows one as a Gymnasium env.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:  # torch is imported by the envs themselves; the interface must not pull it into `bfc compile`
    import torch

__all__ = ["BatchedEnv", "BatchedStep"]


@dataclass
class BatchedStep:
    """What one step of a batched env returns."""

    obs: torch.Tensor
    """Observations to act on next, after auto-reset of finished envs. Shape: ``[N, num_obs]``."""
    reward: torch.Tensor
    """Task (vanilla) reward of the step. Shape: ``[N]``."""
    terminated: torch.Tensor
    """Episode ended in a terminal state (fall, ...). Shape: ``[N]``, bool."""
    truncated: torch.Tensor
    """Episode ended by time-out; bootstrap from ``final_obs``. Shape: ``[N]``, bool."""
    final_obs: torch.Tensor
    """Observation reached by the step, before any reset (equals ``obs`` where not done). Shape: ``[N, num_obs]``."""
    log: dict[str, torch.Tensor] = field(default_factory=dict)
    """Per-step quantities to log (reward terms, ...), each of shape ``[N]`` or scalar."""


@runtime_checkable
class BatchedEnv(Protocol):
    """N envs stepped together on one torch device."""

    num_envs: int
    """Number of environments ``N``."""
    num_obs: int
    """Length of one observation."""
    num_actions: int
    """Length of one action."""
    max_episode_length: int
    """Steps before a time-out."""
    episode_length_buf: torch.Tensor
    """Steps since each env's last reset. Shape: ``[N]``, long."""
    device: torch.device
    """Device of every tensor."""
    dt: float
    """Control period in seconds."""

    def reset(self, seed: int | None = None) -> torch.Tensor:
        """Reset every env; return observations of shape ``[N, num_obs]``."""
        ...

    def step(self, actions: torch.Tensor) -> BatchedStep:
        """Apply ``actions`` of shape ``[N, num_actions]`` (clipped as the env documents); auto-reset finished envs."""
        ...
