"""bfc: a declarative compiler for barrier-function reward shaping.

``bfc.make_env(spec)`` is the one-line entry point; heavy imports happen on first use so that
``import bfc`` and ``bfc --help`` stay fast.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

__all__ = ["__version__", "make_env", "make_rsl_rl_env", "make_vector_env", "wrap"]


def __getattr__(name: str) -> Any:  # noqa: ANN401 - lazy module attribute
    if name in {"make_env", "make_vector_env", "make_rsl_rl_env", "wrap"}:
        from bfc.inject import factory

        return getattr(factory, name)
    raise AttributeError(f"module 'bfc' has no attribute {name!r}")
