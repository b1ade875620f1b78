"""Registry of bfc's batched envs by id (``bfc/...``); each also gets a Gymnasium single-env view."""

from __future__ import annotations

import difflib
import inspect
from collections.abc import Callable
from typing import Any

from bfc.envs.batched import BatchedEnv
from bfc.errors import BfcSpecError
from bfc.spec.models import EnvSpec

__all__ = [
    "batched_env_factory",
    "batched_env_ids",
    "make_batched_env",
    "make_eval_batched_env",
    "register_batched_env",
]

BatchedFactory = Callable[..., BatchedEnv]
_BATCHED: dict[str, str] = {}


def register_batched_env(env_id: str, entry_point: str) -> None:
    """Register a batched env factory (``'module:Class'``, called as ``Class(num_envs=, device=, **kwargs)``).

    Also registers ``env_id`` with Gymnasium as a single-env view, so ``gymnasium.make(env_id)`` works.
    """
    import gymnasium as gym

    _BATCHED[env_id] = entry_point
    if env_id not in gym.registry:
        gym.register(
            id=env_id,
            entry_point="bfc.envs.single:SingleEnvView",
            kwargs={"entry_point": entry_point},
        )


def batched_env_ids() -> list[str]:
    """Ids of the registered batched envs."""
    return sorted(_BATCHED)


def batched_env_factory(env_id: str) -> BatchedFactory:
    """The registered class (factory) of a batched env id, without building an env.

    E.g. to read its class-level ``bfc_tracking_protocol``.

    Raises:
        KeyError: ``env_id`` is not a registered batched env.
    """
    return resolve_entry_point(_BATCHED[env_id])


def resolve_entry_point(entry_point: str) -> BatchedFactory:
    """Import ``'module:Class'``."""
    import importlib

    module_name, _, attr = entry_point.partition(":")
    return getattr(importlib.import_module(module_name), attr)


def make_batched_env(env_spec: EnvSpec, num_envs: int | None = None, device: str = "cpu", **overrides: Any) -> Any:
    """Build a batched env from a spec's ``env`` section.

    Raises:
        BfcSpecError: Unknown id (with close matches) or bad kwargs.
    """
    ids = batched_env_ids()
    if env_spec.id not in ids:
        close = difflib.get_close_matches(env_spec.id, ids, n=3, cutoff=0.5)
        raise BfcSpecError(
            f"{env_spec.id!r} is not a batched bfc env; batched envs are {ids}",
            field="env.id",
            fix=f"did you mean {', '.join(close)}?" if close else "use one of those ids",
        )
    factory = batched_env_factory(env_spec.id)
    kwargs = {**env_spec.kwargs, **overrides}
    if env_spec.backend is not None:
        params = inspect.signature(factory).parameters.values()
        if not any(p.name == "backend" or p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
            raise BfcSpecError(
                f"env {env_spec.id!r} has a single physics backend, so backend: {env_spec.backend} does not apply",
                field="env.backend",
                fix="remove env.backend (only the Go1 envs offer mujoco and warp)",
            )
        kwargs.setdefault("backend", env_spec.backend)  # an override (probing on the CPU backend) wins
    try:
        return factory(num_envs=num_envs or env_spec.num_envs, device=device, **kwargs)
    except TypeError as e:
        raise BfcSpecError(
            f"cannot build env {env_spec.id!r} with kwargs {kwargs} ({e})",
            field="env.kwargs",
            fix="check the keyword arguments against the env's constructor",
        ) from e


def make_eval_batched_env(env_spec: EnvSpec, num_envs: int, **overrides: Any) -> Any:
    """:func:`make_batched_env` in evaluation mode, for evaluation, export and periodic evaluation.

    ``eval_mode=True`` where the env takes it: domain randomisation, observation noise and pushes off.

    Raises:
        BfcSpecError: As :func:`make_batched_env`.
    """
    ids = batched_env_ids()
    if env_spec.id in ids:
        factory = batched_env_factory(env_spec.id)
        if "eval_mode" in inspect.signature(factory).parameters:
            overrides = {"eval_mode": True, **overrides}
    return make_batched_env(env_spec, num_envs=num_envs, **overrides)
