"""``bfc rollout``: how large the barrier is next to the task reward, and how biased each ``dh/dt`` is.

A probe rollout (:func:`bfc.compiler.probe.record_trajectory`) under random and under zero actions; the
spec's compiled barrier is then evaluated batched over every transition, split into its ``gamma * h`` and
``dh/dt`` parts. The same trajectory is evaluated with each ``hdot`` mode the spec's entries allow, to
measure the telescoping error ``sum_t (dh/dt)_t * dt - sum_episodes (h(s_T) - h(s_0))``: zero (to float
precision) for ``difference``, the bias of the estimate for ``analytic`` and ``finite_difference``. The
``dh/dt`` here is the unweighted estimate, so the error is in units of ``h``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bfc.barrier.compiled import HDOT_MODES, Barrier
from bfc.compiler.compile import CompiledSpec, compile_spec
from bfc.compiler.probe import ProbeActions, Trajectory, record_trajectory
from bfc.compiler.resolved import ResolvedSpec
from bfc.compiler.terms import compile_terms
from bfc.spec.load import LoadedSpec

__all__ = ["PARTS", "EntryExcess", "Magnitude", "RolloutDiagnostics", "Telescoping", "diagnose", "telescoping"]

PARTS = ("task", "gamma_h", "hdot", "barrier")
"""Reward parts reported per step: the task reward, the barrier's two parts and its total ``r_BF``."""


@dataclass(frozen=True)
class Magnitude:
    """Per-step mean and mean absolute value of one reward part."""

    mean: float
    mean_abs: float


@dataclass(frozen=True)
class EntryExcess:
    """How often, and how far, one constrained entry was outside its bounds over a probe."""

    outside: float
    """Share of transitions that reach a state outside the entry's bounds."""
    largest: float
    """Largest distance outside (physical units: radians, metres); 0 if never outside."""
    mean_outside: float
    """Mean distance outside over the transitions that are outside; 0 if none is."""


@dataclass(frozen=True)
class Telescoping:
    """How far ``sum_t (dh/dt)_t * dt`` is from the change of ``h`` it estimates, for one ``hdot`` mode."""

    mode: str
    sum_hdot_dt: float
    """``sum_t (dh/dt)_t * dt`` over every transition (unweighted, summed over terms)."""
    delta_h: float
    """``sum_episodes (h(s_T) - h(s_0))``, summed over terms."""

    @property
    def error(self) -> float:
        """``sum_hdot_dt - delta_h``."""
        return self.sum_hdot_dt - self.delta_h


@dataclass
class RolloutDiagnostics:
    """One probe rollout of a spec: magnitudes of the reward parts, telescoping per mode, bound statistics."""

    actions: ProbeActions
    steps: int
    episodes: int
    parts: dict[str, Magnitude] = field(default_factory=dict)
    """``task``, ``gamma_h``, ``hdot`` and ``barrier`` (see :data:`PARTS`)."""
    telescoping: list[Telescoping] = field(default_factory=list)
    """One entry per ``hdot`` mode that the spec's entries allow (analytic needs observed rates)."""
    h_min: float = float("inf")
    """Smallest ``h`` of any term."""
    steps_outside: int = 0
    """Transitions with a constrained entry outside its bounds."""
    by_entry: dict[str, EntryExcess] = field(default_factory=dict)
    """Per constrained entry (``term/entry``, in term order), how often and how far it was outside."""

    @property
    def barrier_dominates(self) -> bool:
        """The barrier's mean ``|r_BF|`` exceeds the task reward's mean ``|r|``."""
        return self.parts["barrier"].mean_abs > self.parts["task"].mean_abs


def _magnitude(values: np.ndarray) -> Magnitude:
    return Magnitude(mean=float(np.mean(values)), mean_abs=float(np.mean(np.abs(values))))


def _modes(resolved: ResolvedSpec) -> list[str]:
    """The ``hdot`` modes (but ``none``) every term of the spec can use."""
    observed_rates = all(e.velocity_index is not None for b in resolved.barriers for e in b.entries)
    return [m for m in HDOT_MODES if m != "none" and (m != "analytic" or observed_rates)]


def telescoping(resolved: ResolvedSpec, trajectory: Trajectory, mode: str) -> Telescoping:
    """The telescoping check of the spec's terms re-compiled with ``hdot: mode``, over one trajectory."""
    barriers = [b.model_copy(update={"hdot": mode}) for b in resolved.barriers]
    barrier = Barrier(terms=compile_terms(barriers), dt=resolved.dt, scale_by_dt=resolved.scale_by_dt, check_nan=False)
    out = barrier(trajectory.obs, trajectory.prev)
    at_start = barrier(trajectory.prev[trajectory.first]).h_total
    rate = sum(out.rate.values())
    delta = float(np.sum(out.h_total[trajectory.last]) - np.sum(at_start))
    return Telescoping(mode=mode, sum_hdot_dt=float(np.sum(rate) * resolved.dt), delta_h=delta)


def _entry_excess(excess: np.ndarray) -> EntryExcess:
    """Summary of one entry's distances outside its bounds. ``excess``: shape ``[T]``, 0 inside."""
    outside = excess > 0
    return EntryExcess(
        outside=float(np.mean(outside)),
        largest=float(np.max(excess)),
        mean_outside=float(np.mean(excess[outside])) if outside.any() else 0.0,
    )


def _diagnose_one(compiled: CompiledSpec, steps: int, seed: int, actions: ProbeActions) -> RolloutDiagnostics:
    resolved = compiled.resolved
    trajectory = record_trajectory(resolved.env, steps, seed, actions)
    out = compiled.barrier(trajectory.obs, trajectory.prev)
    excess = np.asarray(compiled.barrier.entry_excess(trajectory.obs))  # [T, E]
    parts = {
        "task": _magnitude(trajectory.reward),
        "gamma_h": _magnitude(out.gamma_h_total),
        "hdot": _magnitude(out.hdot_total),
        "barrier": _magnitude(out.reward),
    }
    return RolloutDiagnostics(
        actions=actions,
        steps=trajectory.steps,
        episodes=trajectory.episodes,
        parts=parts,
        telescoping=[telescoping(resolved, trajectory, mode) for mode in _modes(resolved)],
        h_min=float(min(np.min(h) for h in out.h.values())),
        steps_outside=int(np.count_nonzero(excess.max(axis=1) > 0)),
        by_entry={name: _entry_excess(excess[:, i]) for i, name in enumerate(compiled.barrier.entry_names)},
    )


def diagnose(
    spec: str | Path | LoadedSpec | CompiledSpec,
    steps: int = 300,
    seed: int = 0,
    actions: tuple[ProbeActions, ...] = ("random", "zero"),
) -> list[RolloutDiagnostics]:
    """Probe the spec's env under each kind of actions and measure the barrier against the task reward.

    Args:
        spec: A spec path, loaded spec or compiled spec.
        steps: Transitions per probe.
        seed: Seed of the resets and the random actions.
        actions: Which probes to run.

    Returns:
        One :class:`RolloutDiagnostics` per entry of ``actions``.

    Example:
        >>> [d] = diagnose("specs/cartpole/quadratic.yaml", steps=50, actions=("random",))
        >>> {t.mode: abs(t.error) < 1e-9 for t in d.telescoping}["difference"]
        True
    """
    compiled = spec if isinstance(spec, CompiledSpec) else compile_spec(spec)
    return [_diagnose_one(compiled, steps, seed, kind) for kind in actions]
