"""Injection: the barrier reward added to Gymnasium envs, vector envs and rsl-rl batched envs."""

from __future__ import annotations

from bfc.inject.factory import make_env, make_rsl_rl_env, make_vector_env

__all__ = ["make_env", "make_rsl_rl_env", "make_vector_env"]
