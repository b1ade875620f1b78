"""The batched MuJoCo Unitree Go1 envs: velocity tracking, angle tracking and jumping (Nilaksh et al., ICRA 2024).

Importing this package registers ``bfc/Go1-Velocity``, ``bfc/Go1-Angle`` and ``bfc/Go1-Jump`` (batched, and
as Gymnasium single-env views) without importing MuJoCo; the classes load on first use.

Modules, one job each: :mod:`~bfc.envs.go1.model` (the compiled model, joint order, default pose),
:mod:`~bfc.envs.go1.physics` (backends that step ``N`` envs with the PD law every physics step),
:mod:`~bfc.envs.go1.tasks` (commands and reward terms), :mod:`~bfc.envs.go1.randomization` (domain
randomisation), :mod:`~bfc.envs.go1.rotations` (quaternion helpers), :mod:`~bfc.envs.go1.env` (the envs).
"""

from __future__ import annotations

from typing import Any

from bfc.envs.registry import register_batched_env

__all__ = ["ENV_IDS", "Go1AngleEnv", "Go1Env", "Go1JumpEnv", "Go1VelocityEnv"]

ENV_IDS = {
    "bfc/Go1-Velocity": "bfc.envs.go1.env:Go1VelocityEnv",
    "bfc/Go1-Angle": "bfc.envs.go1.env:Go1AngleEnv",
    "bfc/Go1-Jump": "bfc.envs.go1.env:Go1JumpEnv",
}
"""Env id -> entry point."""

for _env_id, _entry_point in ENV_IDS.items():
    register_batched_env(_env_id, _entry_point)


def __getattr__(name: str) -> Any:
    if name in {"Go1Env", "Go1VelocityEnv", "Go1AngleEnv", "Go1JumpEnv"}:
        from bfc.envs.go1 import env

        return getattr(env, name)
    raise AttributeError(f"module 'bfc.envs.go1' has no attribute {name!r}")
