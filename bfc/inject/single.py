"""Evaluate a compiled barrier on one 1-D NumPy observation, cheaply.

A single-env wrapper calls the barrier once per env step, where a bare MuJoCo step costs tens of
microseconds; the general batched path spends most of its time in array-API dispatch on ``[1, D]``
arrays. This evaluator precomputes per-term constants and uses a handful of in-place NumPy ufunc
calls for the built-in kernels (and falls back to the general path for custom kernels or scaled
observations). It returns exactly what :class:`bfc.barrier.Barrier` returns for ``obs[None]``
(tested equal).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from bfc.barrier.compiled import _FINITE_DIFFERENCE_CLIP, Barrier, BarrierTerm

__all__ = ["SingleObservationBarrier"]

TermResult = tuple[float, float, float]  # (r_BF of the term, h of the term, its weighted gamma * h part)
TermFn = Callable[[np.ndarray, np.ndarray | None], TermResult]


def _rate_fn(
    term: BarrierTerm, dt: float, doubled: bool
) -> Callable[[np.ndarray, np.ndarray | None], np.ndarray | None]:
    """Rates of the term's entries, clipped to +/- max_rate; ``doubled`` gives ``[-v, v]`` (length 2D)."""
    d = len(term.obs_indices)
    idx = np.asarray(term.obs_indices * (2 if doubled else 1), dtype=np.intp)
    sign = np.concatenate([-np.ones(d), np.ones(d)]) if doubled else np.ones(d)
    high = np.full(len(idx), term.max_rate)
    low = -high
    if term.hdot == "analytic":
        vidx = np.asarray(term.velocity_indices * (2 if doubled else 1), dtype=np.intp)

        def analytic(obs: np.ndarray, prev: np.ndarray | None) -> np.ndarray:
            v = obs.take(vidx)
            np.minimum(v, high, out=v)
            np.maximum(v, low, out=v)
            if doubled:
                np.multiply(v, sign, out=v)
            return v

        return analytic
    if term.hdot == "finite_difference":
        c = _FINITE_DIFFERENCE_CLIP

        def finite_difference(obs: np.ndarray, prev: np.ndarray | None) -> np.ndarray | None:
            if prev is None:
                return None
            v = np.clip(obs.take(idx), -c, c)
            v -= np.clip(prev.take(idx), -c, c)
            v /= dt
            np.minimum(v, high, out=v)
            np.maximum(v, low, out=v)
            if doubled:
                np.multiply(v, sign, out=v)
            return v

        return finite_difference
    return lambda obs, prev: None


def _exponential_fn(term: BarrierTerm, dt: float) -> TermFn:
    a, b = float(term.params["a"]), float(term.params["b"])
    max_exponent = float(term.params.get("max_exponent", 30.0))
    d = len(term.obs_indices)
    lower, upper = np.asarray(term.lower), np.asarray(term.upper)
    # The kernel clips s to [lower - c/b, upper + c/b]; here the same clip is applied to the doubled gather,
    # then z[:D] = b (s - upper), z[D:] = b (lower - s) by one multiply and one add.
    idx2 = np.asarray(term.obs_indices * 2, dtype=np.intp)
    reach = max_exponent / b
    low_clip = np.tile(lower - reach, 2)
    high_clip = np.tile(upper + reach, 2)
    sign = np.concatenate([np.full(d, b), np.full(d, -b)])
    offset = np.concatenate([-b * upper, b * lower])
    ones = np.ones(2 * d)  # z.dot(ones) is several times cheaper than z.sum() on tiny arrays
    rate = _rate_fn(term, dt, doubled=True)  # [-v, v], so that z . rate = e_lo . v - e_hi . v
    gamma, weight, ab = term.gamma, term.weight, a * b

    def exponents(obs: np.ndarray) -> np.ndarray:
        z = obs.take(idx2)
        np.maximum(z, low_clip, out=z)
        np.minimum(z, high_clip, out=z)
        np.multiply(z, sign, out=z)
        np.add(z, offset, out=z)
        np.exp(z, out=z)
        return z

    def evaluate(obs: np.ndarray, prev: np.ndarray | None) -> TermResult:
        z = exponents(obs)
        h = a * (d - z.dot(ones))
        if term.hdot == "difference":
            hdot = 0.0 if prev is None else (h - a * (d - exponents(prev).dot(ones))) / dt
        else:
            v = rate(obs, prev)
            hdot = 0.0 if v is None else ab * z.dot(v)
        return float((gamma * h + hdot) * weight), float(h), float(gamma * h * weight)

    return evaluate


def _quadratic_fn(term: BarrierTerm, dt: float) -> TermFn:
    a = float(term.params["a"])
    k = float(term.params.get("max_excess", 10.0))
    lower, upper = np.asarray(term.lower), np.asarray(term.upper)
    low_clip, high_clip = lower - k * (upper - lower), upper + k * (upper - lower)
    idx = np.asarray(term.obs_indices, dtype=np.intp)
    mid2 = lower + upper
    rate = _rate_fn(term, dt, doubled=False)
    gamma, weight = term.gamma, term.weight

    def clipped(obs: np.ndarray) -> np.ndarray:
        s = obs.take(idx)
        np.maximum(s, low_clip, out=s)
        np.minimum(s, high_clip, out=s)
        return s

    def evaluate(obs: np.ndarray, prev: np.ndarray | None) -> TermResult:
        s = clipped(obs)
        h = a * (s - upper).dot(lower - s)
        if term.hdot == "difference":
            if prev is None:
                hdot = 0.0
            else:
                s_prev = clipped(prev)
                hdot = (h - a * (s_prev - upper).dot(lower - s_prev)) / dt
        else:
            v = rate(obs, prev)
            hdot = 0.0 if v is None else a * (mid2 - 2.0 * s).dot(v)
        return float((gamma * h + hdot) * weight), float(h), float(gamma * h * weight)

    return evaluate


def _general_fn(barrier: Barrier, term: BarrierTerm) -> TermFn:
    one = Barrier(terms=(term,), dt=barrier.dt, scale_by_dt=False, check_nan=False)

    def evaluate(obs: np.ndarray, prev: np.ndarray | None) -> TermResult:
        out = one(obs[None], None if prev is None else prev[None])
        return float(out.reward[0]), float(out.h[term.name][0]), float(out.gamma_h[term.name][0])

    return evaluate


class SingleObservationBarrier:
    """``(obs [D_obs], prev_obs [D_obs] | None) -> (reward, [r_BF per term], [h per term])`` as Python floats.

    After each call, :attr:`gamma_h` holds each term's weighted ``gamma * h`` part of its ``r_BF`` (the rest is
    the ``dh/dt`` part), as :class:`bfc.barrier.BarrierOutput` has them.
    """

    def __init__(self, barrier: Barrier) -> None:
        self.barrier = barrier
        self._scale = barrier.dt if barrier.scale_by_dt else 1.0
        self._fns: list[TermFn] = []
        self.gamma_h: list[float] = []
        """Each term's weighted ``gamma * h`` of the last call (times dt if scaled)."""
        for term in barrier.terms:
            plain = not any(
                v is not None and any(x != default for x in v)
                for v, default in ((term.obs_offset, 0.0), (term.obs_scale, 1.0), (term.velocity_scale, 1.0))
            )
            if plain and term.kernel_name == "exponential":
                self._fns.append(_exponential_fn(term, barrier.dt))
            elif plain and term.kernel_name == "quadratic":
                self._fns.append(_quadratic_fn(term, barrier.dt))
            else:
                self._fns.append(_general_fn(barrier, term))

    def __call__(self, obs: np.ndarray, prev: np.ndarray | None = None) -> tuple[float, list[float], list[float]]:
        """Evaluate every term on one observation.

        Raises:
            BarrierNaNError: A constrained entry is NaN (named by the general path's check).
        """
        if not isinstance(obs, np.ndarray) or obs.dtype != np.float64:
            obs = np.asarray(obs, dtype=np.float64)
        if prev is not None and (not isinstance(prev, np.ndarray) or prev.dtype != np.float64):
            prev = np.asarray(prev, dtype=np.float64)
        terms, hs, gamma_hs = [], [], []
        total = 0.0
        scale = self._scale
        for fn in self._fns:
            r, h, gamma_h = fn(obs, prev)
            if scale != 1.0:
                r *= scale
                gamma_h *= scale
            terms.append(r)
            hs.append(h)
            gamma_hs.append(gamma_h)
            total += r
        self.gamma_h = gamma_hs
        if self.barrier.check_nan and math.isnan(total):
            self.barrier(obs[None], None if prev is None else prev[None])  # raises, naming the entry
        return total, terms, hs
