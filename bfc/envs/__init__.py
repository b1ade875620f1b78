"""Envs that do not exist elsewhere. Importing this package registers them (Gymnasium and batched)."""

from __future__ import annotations

from bfc.envs.registry import register_batched_env

register_batched_env("bfc/PointMass", "bfc.envs.point_mass:PointMassEnv")

__all__ = ["register_batched_env"]
