"""Envs that do not exist elsewhere. Importing this package registers them (Gymnasium and batched)."""

from __future__ import annotations

from bfc.envs.registry import register_batched_env

register_batched_env("bfc/PointMass", "bfc.envs.point_mass:PointMassEnv")
import bfc.envs.go1  # noqa: E402, F401 - registers bfc/Go1-Velocity, bfc/Go1-Angle, bfc/Go1-Jump

__all__ = ["register_batched_env"]
