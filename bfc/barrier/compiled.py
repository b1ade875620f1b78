"""A compiled barrier: constants laid out once, evaluated on batched observations.

``Barrier(obs, prev_obs)`` returns ``r_BF = sum_terms weight * (dh/dt + gamma * h)`` per env, each
term by name, each term's ``h``, and the two parts of each term (``gamma * h`` and the ``dh/dt`` part)
separately. It is pure: the memory of the previous observation is kept by the caller (the injection
wrappers), which restarts it from the reset observation at every episode start.

Three estimates of ``dh/dt`` (``hdot``):

- ``analytic``: ``dh/ds(s_t) . v_t`` with ``v_t`` a velocity entry of the observation;
- ``finite_difference``: ``dh/ds(s_t) . (s_t - s_{t-1}) / dt`` (the paper's written discretisation);
- ``difference``: ``(h(s_t) - h(s_{t-1})) / dt``, the only one whose sum over an episode telescopes:
  ``sum_t dh/dt * dt = h(s_T) - h(s_0)`` exactly, so it cannot pay a policy for motion that returns to
  where it started. The first two are biased for a concave ``h`` and a coarse control period.

Finite rewards: the kernels clip the state, rates are clipped to ``max_rate``, and the spec caps every number
(:mod:`bfc.spec.models`), so :meth:`Barrier.reward_bound` is finite and far below float64's range for any state.
float32 observations are evaluated in float32 when that bound (and the exponents' rounding) fits float32, and
otherwise after casting them to float64 (the outputs are then float64); float16 ones are first cast to float32.
An observation narrower than the largest index a term reads is an :class:`ObservationWidthError`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from array_api_compat import array_namespace, device, is_torch_array

from bfc.barrier.registry import Kernel, get_kernel, kernel_def
from bfc.errors import BarrierNaNError, BfcError

__all__ = ["HDOT_MODES", "Barrier", "BarrierOutput", "BarrierTerm", "ObservationWidthError"]

Array = Any  # a NumPy ndarray or a torch.Tensor

# States are clipped to this magnitude before a finite difference, so inf - inf never makes a NaN.
_FINITE_DIFFERENCE_CLIP = 1.0e30

HDOT_MODES = ("analytic", "finite_difference", "difference", "none")
"""The ``dh/dt`` estimates a term can use (see the module docstring)."""
PREVIOUS_MODES = frozenset({"finite_difference", "difference"})
"""Modes that read the previous observation."""
MIN_DT, MAX_DT = 1.0e-9, 1.0e6
"""Accepted control periods (seconds): ``difference`` divides by dt and ``scale_by_dt`` multiplies by it."""
_FLOAT32_BOUND = 1.0e37
"""Largest :meth:`Barrier.reward_bound` evaluated in float32 (float32's max is 3.4e38; the rest is slack for
rounding and for the sums)."""
_FLOAT32_EXPONENT_REACH = 2.0**20
"""Largest ``b * (max |bound| + c / b)`` of an exponential term evaluated in float32: the kernel's exponents are
differences of products of that size, so float32 rounds them by up to ~3 * reach * 2^-24 (0.2 here); at 1e9 the
error would be ~100 and exp() would overflow although the exact exponent is at most c."""


class ObservationWidthError(BfcError, ValueError):
    """An observation has fewer entries than the barrier reads (it would silently read nothing, or a shifted entry)."""


@dataclass(frozen=True)
class BarrierTerm:
    """One named barrier over ``D`` observation entries.

    The physical state of entry ``l`` is ``obs[:, obs_indices[l]] / obs_scale[l] + obs_offset[l]`` (an env
    may observe joint positions relative to a default pose, or scaled); bounds are in physical units.
    """

    name: str
    """Term name, used in logs (``reward_barrier/<name>``)."""
    kernel_name: str
    """Registered kernel name (or ``module:function``)."""
    params: Mapping[str, float]
    """Keyword parameters of the kernel (``a``, ``b``, guards)."""
    entry_names: tuple[str, ...]
    """Name of each constrained entry (joint name or ``obs[i]``), for messages. Length ``D``."""
    obs_indices: tuple[int, ...]
    """Observation index of each entry. Length ``D``."""
    lower: tuple[float, ...]
    """Lower bounds, physical units. Length ``D``."""
    upper: tuple[float, ...]
    """Upper bounds, physical units. Length ``D``."""
    gamma: float = 1.0
    """Weight of ``h`` in ``dh/dt + gamma * h``."""
    weight: float = 1.0
    """Multiplies the term's ``r_BF``."""
    hdot: str = "analytic"
    """``analytic`` (uses ``velocity_indices``), ``finite_difference``, ``difference`` or ``none``."""
    velocity_indices: tuple[int, ...] | None = None
    """Observation index of each entry's rate (analytic hdot). Length ``D``."""
    obs_offset: tuple[float, ...] | None = None
    """Offset added after unscaling the observation (None: zeros)."""
    obs_scale: tuple[float, ...] | None = None
    """Scale the env applied to positions (None: ones)."""
    velocity_scale: tuple[float, ...] | None = None
    """Scale the env applied to rates (None: ones)."""
    max_rate: float = 1.0e4
    """Rates are clipped to ``+/- max_rate`` before ``dh/dt``."""

    def __post_init__(self) -> None:
        d = len(self.obs_indices)
        lengths = {"entry_names": self.entry_names, "lower": self.lower, "upper": self.upper}
        lengths |= {
            k: v
            for k, v in (
                ("velocity_indices", self.velocity_indices),
                ("obs_offset", self.obs_offset),
                ("obs_scale", self.obs_scale),
                ("velocity_scale", self.velocity_scale),
            )
            if v is not None
        }
        for key, value in lengths.items():
            if len(value) != d:
                raise ValueError(f"barrier term {self.name!r}: {key} has {len(value)} entries, obs_indices has {d}")
        if self.hdot == "analytic" and self.velocity_indices is None:
            raise ValueError(f"barrier term {self.name!r}: analytic hdot needs velocity_indices")
        if self.hdot not in HDOT_MODES:
            raise ValueError(f"barrier term {self.name!r}: unknown hdot {self.hdot!r}")

    @property
    def kernel(self) -> Kernel:
        """The kernel function."""
        return get_kernel(self.kernel_name)


@dataclass
class BarrierOutput:
    """Result of evaluating a barrier on ``N`` observations."""

    reward: Array
    """Total shaping reward ``sum_terms weight * (dh/dt + gamma * h)`` (times dt if scaled). Shape: ``[N]``."""
    terms: dict[str, Array]
    """Each term's contribution to ``reward`` (they sum to it). Shape: ``[N]`` each."""
    h: dict[str, Array]
    """Each term's barrier value ``h(s)``. Shape: ``[N]`` each."""
    gamma_h: dict[str, Array] = field(default_factory=dict)
    """Each term's ``gamma * h`` part of ``terms`` (weighted, times dt if scaled). Shape: ``[N]`` each."""
    hdot: dict[str, Array] = field(default_factory=dict)
    """Each term's ``dh/dt`` part of ``terms`` (weighted, times dt if scaled; 0 where the term has none).
    ``terms[k] == gamma_h[k] + hdot[k]``. Shape: ``[N]`` each."""
    rate: dict[str, Array] = field(default_factory=dict)
    """Each term's unweighted ``dh/dt`` estimate (0 where it has none), for the telescoping check
    ``sum_t rate * dt == h_T - h_0``. Shape: ``[N]`` each."""

    @property
    def h_total(self) -> Array:
        """Sum of ``h`` over terms. Shape: ``[N]``."""
        return sum(self.h.values())

    @property
    def gamma_h_total(self) -> Array:
        """Sum of the ``gamma * h`` parts over terms. Shape: ``[N]``."""
        return sum(self.gamma_h.values())

    @property
    def hdot_total(self) -> Array:
        """Sum of the ``dh/dt`` parts over terms. Shape: ``[N]``."""
        return sum(self.hdot.values())


def _real(xp: Any, obs: Array, like: Array | None = None) -> Array:  # an array namespace
    """``obs`` as a real floating array: integers in float64 (or ``like``'s dtype), float16 in float32.

    float16 overflows at 65504, so ``exp`` of the guarded exponents (up to 30) and squared excesses would give
    inf; computing in float32 keeps every reward finite.
    """
    if like is not None and obs.dtype != like.dtype:
        return xp.astype(obs, like.dtype)
    if not xp.isdtype(obs.dtype, "real floating"):
        return xp.astype(obs, xp.float64)
    if obs.dtype == xp.float16:
        return xp.astype(obs, xp.float32)
    return obs


def _index(indices: tuple[int, ...]) -> slice | np.ndarray:
    """A slice when the indices are contiguous (a view, no gather), else an index array."""
    if all(b - a == 1 for a, b in zip(indices, indices[1:], strict=False)):
        return slice(indices[0], indices[-1] + 1)
    return np.asarray(indices, dtype=np.int64)


def _exponent_reach(term: BarrierTerm) -> float:
    """The size of the products the term's kernel subtracts (its definition's ``float32_reach``; 0 for others)."""
    kernel = kernel_def(term.kernel_name)
    if kernel is None or kernel.float32_reach is None:
        return 0.0
    try:
        return kernel.float32_reach(term.params, term.lower, term.upper)
    except (KeyError, TypeError, ValueError):
        return math.inf  # not a valid term of that kernel; the kernel call will say so


def _kernel_bounds(term: BarrierTerm) -> tuple[float, float]:
    """``(bound of sum |h|, bound of sum |dh/ds|)`` over all states, from the kernel definition's ``bounds``.

    Raises:
        ValueError: A kernel without a definition or without bounds (a custom kernel).
    """
    kernel = kernel_def(term.kernel_name)
    if kernel is None or kernel.bounds is None:
        raise ValueError(f"no bound known for kernel {term.kernel_name!r}")
    return kernel.bounds(term.params, term.lower, term.upper)


def _term_bound(term: BarrierTerm, dt: float, scale_by_dt: bool) -> float:
    """Bound of every number computed for one term over all states, exact arithmetic (``inf`` for custom kernels).

    The kernel's definition bounds ``sum |h|`` and ``sum |dh/ds|`` (after its clip of the state; see ``_bounds`` in
    :mod:`bfc.barrier.quadratic` and :mod:`bfc.barrier.exponential`). Then ``|dh/dt| <= sum |dh/ds| * max_rate``
    (analytic, finite_difference) or ``2 sum |h| / dt`` (difference), and the term is
    ``|weight| * (dt if scaled) * (gamma * sum |h| + |dh/dt|)``. The unweighted values count too: with weight 0 an
    infinite ``h`` would still make ``0 * inf = NaN``.
    """
    try:
        h_bound, slope_bound = _kernel_bounds(term)
    except (KeyError, TypeError, ValueError, OverflowError):
        return math.inf  # a custom kernel, or parameters the kernel call will reject
    if term.hdot == "difference":
        rate_bound = 2.0 * h_bound / dt
    elif term.hdot == "none":
        rate_bound = 0.0
    else:
        rate_bound = slope_bound * term.max_rate
    scale = dt if scale_by_dt else 1.0
    gamma_h = abs(term.gamma) * h_bound
    weighted = abs(term.weight) * scale * (gamma_h + rate_bound)
    return max(2.0 * h_bound, gamma_h, slope_bound, rate_bound, weighted)


@dataclass
class _TermConstants:
    """One term's constants in one array namespace / device / dtype."""

    kernel: Kernel
    lower: Array
    upper: Array
    pos: slice | Array
    vel: slice | Array | None
    offset: Array | None
    inv_scale: Array | None
    inv_velocity_scale: Array | None


@dataclass
class Barrier:
    """A compiled set of barrier terms.

    Example:
        >>> import numpy as np
        >>> term = BarrierTerm(name="pole", kernel_name="quadratic", params={"a": 1.0}, entry_names=("theta",),
        ...                    obs_indices=(2,), velocity_indices=(3,), lower=(-0.2,), upper=(0.2,))
        >>> barrier = Barrier(terms=(term,), dt=0.02)
        >>> out = barrier(np.array([[0.0, 0.0, 0.1, 0.5]]))
        >>> round(float(out.reward[0]), 4)  # -2 a theta omega + a (phi^2 - theta^2)
        -0.07
    """

    terms: tuple[BarrierTerm, ...]
    """The terms, in spec order."""
    dt: float
    """Control period (seconds), for finite differences and ``scale_by_dt``."""
    scale_by_dt: bool = False
    """Multiply every term by ``dt``."""
    check_nan: bool = True
    """Raise :class:`BarrierNaNError` naming the entry when a constrained state entry is NaN."""
    obs_dim: int | None = None
    """Observation width the terms were resolved against (set by the compiler); the wrappers refuse an env of
    another width, wider ones included, so a barrier never reads shifted entries. None: only ``max_index`` is
    checked."""
    _cache: dict[tuple[str, str, str], list[_TermConstants]] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if not self.terms:
            raise ValueError("a barrier needs at least one term")
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise ValueError(f"dt must be a positive finite number, got {self.dt}")
        if not MIN_DT <= self.dt <= MAX_DT:
            raise ValueError(f"dt must lie in [{MIN_DT:g}, {MAX_DT:g}] seconds, got {self.dt:g}")
        # Where the widest read is, once: __call__ compares it with the observation's width.
        self._widest = max(
            ((i, t.name) for t in self.terms for i in t.obs_indices + (t.velocity_indices or ())),
            key=lambda pair: pair[0],
        )
        self._float32_ok = self.reward_bound() <= _FLOAT32_BOUND and all(
            _exponent_reach(t) <= _FLOAT32_EXPONENT_REACH for t in self.terms
        )

    @property
    def names(self) -> tuple[str, ...]:
        """Term names, in order."""
        return tuple(t.name for t in self.terms)

    def check_width(self, width: int, what: str) -> None:
        """Refuse an env whose observation is not as wide as the one the terms were resolved against.

        Raises:
            BfcError: :attr:`obs_dim` is set and differs from ``width`` (a wider env shifts the entries too).
        """
        if self.obs_dim is not None and width != self.obs_dim:
            raise BfcError(
                f"{what} has {width} observation entries but the barrier was resolved against {self.obs_dim}, so "
                "its indices would point at the wrong entries",
                fix="shape the env you built with bfc.wrap(env, spec), or pass its kwargs to bfc.make_env",
            )

    @property
    def needs_previous(self) -> bool:
        """Whether any term reads the previous observation (the caller must pass ``prev_obs``)."""
        return any(t.hdot in PREVIOUS_MODES for t in self.terms)

    @property
    def max_index(self) -> int:
        """Largest observation index any term reads."""
        return self._widest[0]

    def reward_bound(self) -> float:
        """An upper bound of ``|reward|`` (and of every term, ``h`` and ``dh/dt`` part) over all states.

        Exact arithmetic, from each term's bounds and parameters (see :func:`_term_bound`); ``inf`` when a term
        uses a custom kernel, whose range bfc cannot know.
        """
        return sum(_term_bound(t, self.dt, self.scale_by_dt) for t in self.terms)

    def _check_width(self, obs: Array, what: str = "observation") -> None:
        """Raise :class:`ObservationWidthError` when ``obs`` is narrower than the widest index read."""
        index, name = self._widest
        if obs.ndim != 2 or obs.shape[-1] <= index:
            width = obs.shape[-1] if obs.ndim else 0
            raise ObservationWidthError(
                f"barrier term '{name}' reads observation index {index}, but the {what} has shape "
                f"{tuple(obs.shape)} ({width} entries; the barrier needs [N, {index + 1}] or wider)",
                fix="pass batched observations [N, obs_dim] of the env the spec was compiled for (check the env id "
                "and its observation wrappers, or the term's indices)",
            )

    def _constants(self, obs: Array) -> list[_TermConstants]:
        xp = array_namespace(obs)
        key = (xp.__name__, str(device(obs)), str(obs.dtype))
        cached = self._cache.get(key)
        if cached is not None:
            return cached

        def const(values: tuple[float, ...] | None) -> Array | None:
            if values is None:
                return None
            return xp.asarray(values, dtype=obs.dtype, device=device(obs))

        def index(values: tuple[int, ...] | None) -> slice | Array | None:
            if values is None:
                return None
            idx = _index(values)
            if isinstance(idx, slice) or not is_torch_array(obs):
                return idx
            return xp.asarray(idx, device=device(obs))

        def inverse(values: tuple[float, ...] | None) -> Array | None:
            if values is None or all(v == 1.0 for v in values):
                return None
            return const(tuple(1.0 / v for v in values))

        built = [
            _TermConstants(
                kernel=t.kernel,
                lower=const(t.lower),
                upper=const(t.upper),
                pos=index(t.obs_indices),
                vel=index(t.velocity_indices),
                offset=const(t.obs_offset) if t.obs_offset and any(t.obs_offset) else None,
                inv_scale=inverse(t.obs_scale),
                inv_velocity_scale=inverse(t.velocity_scale),
            )
            for t in self.terms
        ]
        self._cache[key] = built
        return built

    def _physical(self, obs: Array, c: _TermConstants) -> Array:
        s = obs[:, c.pos]
        if c.inv_scale is not None:
            s = s * c.inv_scale
        if c.offset is not None:
            s = s + c.offset
        return s

    def __call__(self, obs: Array, prev_obs: Array | None = None) -> BarrierOutput:
        """Evaluate every term.

        Args:
            obs: Observations after the step. Shape: ``[N, obs_dim]``; NumPy or torch, any device.
            prev_obs: Observations before the step, for finite-difference terms. Shape: ``[N, obs_dim]``.
                ``None`` at episode start (those terms then contribute no ``dh/dt``).

        Returns:
            The total, per-term rewards and per-term ``h``, each of shape ``[N]``, in the namespace of ``obs``.

        Raises:
            BarrierNaNError: A constrained entry (or its rate) is NaN, with the entry's name and env index.
            ObservationWidthError: ``obs`` (or ``prev_obs``) is not ``[N, obs_dim]`` with ``obs_dim`` above
                :attr:`max_index`.
        """
        xp = array_namespace(obs)
        self._check_width(obs)
        if prev_obs is not None and self.needs_previous:
            self._check_width(prev_obs, "previous observation")
        obs = _real(xp, obs)
        if obs.dtype == xp.float32 and not self._float32_ok:
            obs = xp.astype(obs, xp.float64)  # this barrier's numbers may exceed float32's range (reward_bound)
        constants = self._constants(obs)
        scale = self.dt if self.scale_by_dt else 1.0
        terms: dict[str, Array] = {}
        hs: dict[str, Array] = {}
        gamma_hs: dict[str, Array] = {}
        hdots: dict[str, Array] = {}
        rates: dict[str, Array] = {}
        total = None
        for term, c in zip(self.terms, constants, strict=True):
            s = self._physical(obs, c)
            h, dh_ds = c.kernel(s, c.lower, c.upper, **term.params)
            factor = term.weight * scale
            gamma_h = h if term.gamma == 1.0 else term.gamma * h
            if factor != 1.0:  # skipping a multiply by one saves a pass over [N] on big batches
                gamma_h = gamma_h * factor
            rate = self._hdot(term, c, obs, prev_obs, s, h, dh_ds)
            if rate is None:
                rate = xp.zeros_like(h)
                hdot = rate
                r = gamma_h
            else:
                hdot = rate * factor if factor != 1.0 else rate
                r = gamma_h + hdot
            terms[term.name] = r
            hs[term.name] = h
            gamma_hs[term.name] = gamma_h
            hdots[term.name] = hdot
            rates[term.name] = rate
            total = r if total is None else total + r
        if self.check_nan and bool(xp.any(xp.isnan(total))):
            self._raise_nan(obs, prev_obs)
        return BarrierOutput(reward=total, terms=terms, h=hs, gamma_h=gamma_hs, hdot=hdots, rate=rates)

    def range_fraction(self, obs: Array) -> dict[str, Array]:
        """Where each term's constrained entries sit in their bound range: 0 at the lower bound, 1 at the upper.

        Below 0 or above 1 is outside the bounds. Physical units (the observation's scale and offset undone),
        as :meth:`excess` measures.

        Args:
            obs: Observations. Shape: ``[N, obs_dim]``.

        Returns:
            Per term name, ``(s - lower) / (upper - lower)``. Shape: ``[N, D_k]`` (``D_k`` entries of term ``k``).

        Raises:
            ObservationWidthError: ``obs`` is narrower than :attr:`max_index` + 1.
        """
        xp = array_namespace(obs)
        self._check_width(obs)
        obs = _real(xp, obs)
        return {
            term.name: (self._physical(obs, c) - c.lower) / (c.upper - c.lower)
            for term, c in zip(self.terms, self._constants(obs), strict=True)
        }

    def entry_excess(self, obs: Array) -> Array:
        """How far each constrained entry is outside its bounds.

        Args:
            obs: Observations. Shape: ``[N, obs_dim]``.

        Returns:
            ``max(0, s - upper, lower - s)`` per entry (physical units), the terms' entries side by side in term
            order (as :attr:`entry_names`). Shape: ``[N, E]``, ``E`` the entries of all terms; 0 inside.

        Raises:
            ObservationWidthError: ``obs`` is narrower than :attr:`max_index` + 1.
        """
        xp = array_namespace(obs)
        self._check_width(obs)
        obs = _real(xp, obs)
        parts = []
        for c in self._constants(obs):
            s = self._physical(obs, c)
            parts.append(xp.maximum(s - c.upper, c.lower - s))
        return xp.clip(xp.concat(parts, axis=-1), min=0.0)

    @property
    def entry_names(self) -> tuple[str, ...]:
        """``term/entry`` for each column of :meth:`entry_excess`, in order."""
        return tuple(f"{t.name}/{name}" for t in self.terms for name in t.entry_names)

    def excess(self, obs: Array) -> Array:
        """How far the constrained entries are outside their bounds, the largest over entries and terms.

        Args:
            obs: Observations. Shape: ``[N, obs_dim]``.

        Returns:
            ``max(0, s - upper, lower - s)`` over all entries (physical units). Shape: ``[N]``; 0 inside.

        Raises:
            ObservationWidthError: ``obs`` is narrower than :attr:`max_index` + 1.
        """
        xp = array_namespace(obs)
        return xp.max(self.entry_excess(obs), axis=-1)

    def _hdot(
        self,
        term: BarrierTerm,
        c: _TermConstants,
        obs: Array,
        prev_obs: Array | None,
        s: Array,
        h: Array,
        dh_ds: Array,
    ) -> Array | None:
        """The term's unweighted ``dh/dt`` estimate, shape ``[N]``; None where it has none (no previous obs)."""
        xp = array_namespace(obs)
        if term.hdot == "analytic":
            rate = obs[:, c.vel]
            rate = rate * c.inv_velocity_scale if c.inv_velocity_scale is not None else rate
        elif term.hdot in PREVIOUS_MODES and prev_obs is not None:
            prev_obs = _real(xp, prev_obs, like=obs)
            s_prev = self._physical(prev_obs, c)
            if term.hdot == "difference":
                h_prev, _ = c.kernel(s_prev, c.lower, c.upper, **term.params)
                return (h - h_prev) / self.dt  # the kernels' guards keep h finite, so this never makes a NaN
            clip = _FINITE_DIFFERENCE_CLIP
            rate = (xp.clip(s, -clip, clip) - xp.clip(s_prev, -clip, clip)) / self.dt
        else:
            return None
        return xp.sum(dh_ds * xp.clip(rate, -term.max_rate, term.max_rate), axis=-1)

    def _raise_nan(self, obs: Array, prev_obs: Array | None) -> None:
        """Find the first NaN among the constrained entries and name it."""
        values = np.asarray(obs.detach().cpu() if is_torch_array(obs) else obs)
        prev = None
        if prev_obs is not None:
            prev = np.asarray(prev_obs.detach().cpu() if is_torch_array(prev_obs) else prev_obs)
        for term in self.terms:
            sources = [("state", values, term.obs_indices)]
            if term.hdot == "analytic":
                sources.append(("rate", values, term.velocity_indices))
            elif term.hdot in PREVIOUS_MODES and prev is not None:
                sources.append(("previous state", prev, term.obs_indices))
            for what, array, indices in sources:
                bad = np.isnan(array[:, list(indices)])
                if bad.any():
                    env, entry = (int(i) for i in np.argwhere(bad)[0])
                    raise BarrierNaNError(
                        f"NaN in the {what} of entry '{term.entry_names[entry]}' (observation index "
                        f"{indices[entry]}) of env {env}, {int(bad.sum())} NaN value(s) in all, in barrier "
                        f"'{term.name}'",
                        fix="the environment produced a NaN observation; check its physics (time step, "
                        "actuator limits) or the policy's actions for NaN",
                    )
        raise BarrierNaNError(
            "the barrier reward is NaN although no constrained entry is NaN",
            fix="check the kernel parameters (a custom kernel may return NaN)",
        )
