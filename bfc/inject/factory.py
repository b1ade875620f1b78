"""``make_env``, ``make_vector_env``, ``make_rsl_rl_env``: a spec in, a shaped env out."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from bfc.compiler.compile import CompiledSpec, compile_spec
from bfc.errors import BfcSpecError
from bfc.spec.load import LoadedSpec

__all__ = ["make_env", "make_rsl_rl_env", "make_vector_env"]

SpecLike = str | Path | LoadedSpec | CompiledSpec


def _compiled(spec: SpecLike) -> CompiledSpec:
    return spec if isinstance(spec, CompiledSpec) else compile_spec(spec)


def _shaping(compiled: CompiledSpec, shaping: bool | None) -> bool:
    return compiled.loaded.spec.shaping if shaping is None else shaping


def make_env(spec: SpecLike, shaping: bool | None = None, **kwargs: Any) -> Any:  # noqa: ANN401 - gymnasium.Env
    """Build the spec's Gymnasium env with the barrier reward injected.

    Args:
        spec: A spec path, a loaded spec, or an already compiled one.
        shaping: Add the barrier reward (True) or compute and log it only (False, vanilla); None: the spec's.
        **kwargs: Extra env constructor kwargs (override the spec's ``env.kwargs``).

    Returns:
        A ``gymnasium.Env`` whose ``info`` has ``reward_vanilla``, ``reward_barrier``, ``reward_barrier/<name>``, ``h``.
    """
    from bfc.compiler.env_info import make_gym_env
    from bfc.inject.gym import BarrierReward

    compiled = _compiled(spec)
    env = make_gym_env(compiled.resolved.env, **kwargs)
    return BarrierReward(env, compiled.barrier, shaping=_shaping(compiled, shaping))


def make_vector_env(
    spec: SpecLike,
    num_envs: int | None = None,
    shaping: bool | None = None,
    vectorization_mode: str = "sync",
    vector_kwargs: dict[str, Any] | None = None,
    **kwargs: Any,
) -> Any:  # noqa: ANN401 - gymnasium.vector.VectorEnv
    """Build ``num_envs`` copies of the spec's env as a Gymnasium vector env, barrier computed batched.

    Args:
        spec: A spec path, a loaded spec, or an already compiled one.
        num_envs: Number of sub-envs (default: the spec's ``env.num_envs``).
        shaping: Add the barrier reward (True) or compute and log it only (False); None: the spec's.
        vectorization_mode: ``sync`` or ``async`` (Gymnasium's).
        vector_kwargs: Passed to the vector env (e.g. ``{"autoreset_mode": AutoresetMode.SAME_STEP}``).
        **kwargs: Extra env constructor kwargs.
    """
    import gymnasium as gym

    import bfc.envs  # noqa: F401 - registers bfc/ envs
    from bfc.inject.vector import BarrierReward

    compiled = _compiled(spec)
    env_spec = compiled.resolved.env
    envs = gym.make_vec(
        env_spec.id,
        num_envs=num_envs or env_spec.num_envs,
        vectorization_mode=vectorization_mode,
        vector_kwargs=vector_kwargs,
        **{**env_spec.kwargs, **kwargs},
    )
    return BarrierReward(envs, compiled.barrier, shaping=_shaping(compiled, shaping))


def make_rsl_rl_env(
    spec: SpecLike, shaping: bool | None = None, num_envs: int | None = None, device: str = "cpu", **kwargs: Any
) -> Any:  # noqa: ANN401 - RslRlVecEnv
    """Build the spec's batched bfc env as an rsl-rl ``VecEnv`` with the barrier added on ``device``.

    Raises:
        BfcSpecError: The spec's env is not a batched bfc env.
    """
    from bfc.envs.registry import batched_env_ids, make_batched_env
    from bfc.inject.rsl_rl import RslRlVecEnv

    compiled = _compiled(spec)
    env_spec = compiled.resolved.env
    if env_spec.id not in batched_env_ids():
        raise BfcSpecError(
            f"rsl-rl needs a batched torch env, and {env_spec.id!r} is not one (batched: {batched_env_ids()})",
            file=compiled.loaded.path,
            field="env.id",
            fix="use an SB3 trainer for Gymnasium envs, or a bfc/ batched env",
        )
    env = make_batched_env(env_spec, num_envs=num_envs, device=device, **kwargs)
    return RslRlVecEnv(
        env, compiled.barrier, shaping=_shaping(compiled, shaping), cfg={"spec_hash": compiled.resolved.content_hash()}
    )
