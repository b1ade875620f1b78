"""Lay out resolved barrier terms as the compiled :class:`bfc.barrier.BarrierTerm` constants."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from bfc.barrier.compiled import BarrierTerm

__all__ = ["compile_terms"]


def compile_terms(barriers: Sequence[Any]) -> tuple[BarrierTerm, ...]:
    """Lay out barrier terms as batched constants.

    Args:
        barriers: :class:`ResolvedBarrier` objects, or anything with the same attributes (``name``, ``kernel``,
            ``params``, ``gamma``, ``weight``, ``hdot``, ``max_rate`` and ``entries`` with ``name``, ``obs_index``,
            ``velocity_index``, ``lower``, ``upper``, ``obs_offset``, ``obs_scale``, ``velocity_scale``), such as
            a deploy manifest's terms.
    """
    terms = []
    for b in barriers:
        entries = b.entries

        def column(name: str, entries: Sequence[Any] = entries) -> tuple[float, ...]:
            return tuple(float(getattr(e, name)) for e in entries)

        terms.append(
            BarrierTerm(
                name=b.name,
                kernel_name=b.kernel,
                params=dict(b.params),
                entry_names=tuple(e.name for e in entries),
                obs_indices=tuple(e.obs_index for e in entries),
                velocity_indices=tuple(e.velocity_index for e in entries) if b.hdot == "analytic" else None,
                lower=column("lower"),
                upper=column("upper"),
                gamma=b.gamma,
                weight=b.weight,
                hdot=b.hdot,
                obs_offset=column("obs_offset"),
                obs_scale=column("obs_scale"),
                velocity_scale=column("velocity_scale"),
                max_rate=b.max_rate,
            )
        )
    return tuple(terms)
