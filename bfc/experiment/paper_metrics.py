"""The paper's comparison metrics, computed so that no run, seed or start drops out unseen.

Pure functions of per-run data (each run's eval episodes, periodic evaluations, training curve); variants are
compared with the reference (vanilla) by percentile bootstrap over runs, each sample resampled independently,
with Generators seeded per statistic (``rng(label)``), as in :mod:`bfc.experiment.comparison`.

- **Stabilised starts** (CartPole): per variant the fraction of (run, start) pairs stabilised, with the count
  of runs. Energy to stabilise is compared only over the *common* starts: the initial angles that every
  evaluated run of the variant and of the reference stabilised. A run that stabilised nothing leaves no common
  start, and the table says so instead of averaging the runs that worked; beside it, and labelled so, the
  same comparison over the runs that passed at least one start, with their counts. The same over the *recovered*
  starts (pole still up at the end of the window, stabilised or not): the energy of the whole window, so a
  policy that keeps the pole up without meeting the stabilised tolerances is still compared.
- **Pooled actuation coefficient** (walkers): ``mean E / mean v^2`` over all of a variant's eval episodes,
  relative to the reference's. A mean of per-episode ``E / v^2`` is ruled by the slowest episode; the pooled
  ratio is what the paper reads off its energy-velocity curve.
- **Energy at matched velocity**: the (velocity, energy) points of the periodic evaluations (training
  episodes for runs without any) in common velocity bins over the range every variant covers; per bin the
  mean energy, and the mean over shared bins of the per-bin ratio to the reference.
- **Energy at matched tracking** (the Go1 tasks): the runs' ``bfc evaluate`` tracking protocol (fixed commands,
  :mod:`bfc.evaluate.tracking`); per command, the energy per step of the runs that *track* it (no fall, the mean
  error of the task's quantity, e.g. ``|v_x - c_x|``, within the tolerance), and the mean over commands both
  variants track of the ratio to the reference. A run that falls or does not track is counted in ``tracking``
  and kept out of the energy.
- **Time to target**: steps until a run's learning curve first reaches a fraction (50%, 80%) of the
  reference's final value (the last bin of its mean curve), with the count of runs that reached it.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from bfc.experiment.statistics import as_float, finite_values

__all__ = [
    "FRACTIONS",
    "VELOCITY_BINS",
    "matched_tracking",
    "matched_velocity",
    "pooled_actuation",
    "recovered_angle",
    "stabilised_starts",
    "threshold_target",
    "threshold_times",
]

FRACTIONS = (0.5, 0.8)
"""Fractions of the reference's final performance for the time-to-target columns."""
VELOCITY_BINS = 6
"""Common velocity bins of the matched-velocity energy comparison."""
N_BOOT = 2000
"""Bootstrap resamples of the statistics here (each resample recomputes a pooled or binned statistic)."""

Rng = Callable[[str], np.random.Generator]


def _percentiles(values: np.ndarray, ci: float = 0.95) -> tuple[float, float]:
    v = values[np.isfinite(values)]
    if not v.size:
        return math.nan, math.nan
    low, high = np.percentile(v, [50 * (1 - ci), 50 * (1 + ci)])
    return float(low), float(high)


def _bootstrap_runs(
    own: Sequence[Any], ref: Sequence[Any], statistic: Callable[[Sequence[Any], Sequence[Any]], float], rng: Any
) -> tuple[float, float, float]:
    """``statistic(own, ref)`` and its percentile-bootstrap CI, runs of both samples resampled independently."""
    point = statistic(own, ref)
    if not own or not ref or not math.isfinite(point):
        return point, math.nan, math.nan
    boots = np.empty(N_BOOT)
    for i in range(N_BOOT):
        a = [own[j] for j in rng.integers(0, len(own), len(own))]
        b = [ref[j] for j in rng.integers(0, len(ref), len(ref))]
        boots[i] = statistic(a, b)
    low, high = _percentiles(boots)
    return point, low, high


def _interval(point: float, low: float, high: float, **extra: Any) -> dict[str, Any]:
    return {"mean": float(point), "ci_low": float(low), "ci_high": float(high)} | extra


# ------------------------------------------------------------------------------------ stabilised starts


def recovered_angle(angles: Sequence[float], passed: Sequence[bool]) -> float:
    """The largest ``A`` such that every start with ``|angle| <= A`` passed (0 when the upright start did not).

    ``passed`` is a run's ``recovered`` flags (CartPole's barrier bound phi is read off this for trained vanilla
    policies, issue: "the largest start angle a trained vanilla policy recovers from") or its ``stabilised``
    ones. A start beyond a failed one does not count.
    """
    magnitude = np.round(np.abs(np.asarray(angles, dtype=np.float64)), 9)
    ok = np.asarray(passed, dtype=bool)
    best = 0.0
    for m in np.unique(magnitude):  # ascending; both signs of one magnitude must hold
        if not ok[magnitude == m].all():
            break
        best = float(m)
    return best


def _grid(runs: Sequence[dict[str, list]], key: str, width: int, kind: type) -> np.ndarray | None:
    """``runs``' ``key`` lists as a ``[R, width]`` array of ``kind`` (bool or float); None if a run lacks it."""
    if any(key not in r for r in runs):
        return None
    dtype = bool if kind is bool else np.float64
    return np.asarray([[kind(x) for x in r[key]] for r in runs], dtype=dtype).reshape(len(runs), width)


def _common_energy(
    own: tuple[np.ndarray | None, np.ndarray | None],
    ref: tuple[np.ndarray | None, np.ndarray | None],
    angles: list[float],
    rng: Any,
) -> tuple[list[float], dict[str, Any]]:
    """The starts every run of both passed, and the ratio of mean energy over them (CI over runs).

    ``own`` and ``ref`` are ``(passed [R, A], energy [R, A])``; either part None (not recorded) or no common
    start gives NaN.
    """
    (ok, energy), (ref_ok, ref_energy) = own, ref
    n = 0 if ok is None else int(ok.shape[0])
    ref_n = 0 if ref_ok is None else int(ref_ok.shape[0])
    if ok is None or energy is None or ref_ok is None or ref_energy is None or not n or not ref_n:
        return [], _interval(math.nan, math.nan, math.nan, n=n, reference_n=ref_n)
    common = ok.all(axis=0) & ref_ok.all(axis=0)
    point = low = high = math.nan
    if common.any():
        own_e, ref_e = list(energy[:, common].mean(axis=1)), list(ref_energy[:, common].mean(axis=1))

        def ratio(a: Sequence[float], b: Sequence[float]) -> float:
            return float(np.mean(a) / np.mean(b)) if np.mean(b) > 0 else math.nan

        point, low, high = _bootstrap_runs(own_e, ref_e, ratio, rng)
    common_angles = [a for a, c in zip(angles, common, strict=True) if c]
    return common_angles, _interval(point, low, high, n=n, reference_n=ref_n)


_STABILISE_COMPARISONS = (
    ("stabilised", "energy", "common_angles", "relative_energy", "common_energy"),
    ("recovered", "window", "common_recovered_angles", "relative_window_energy", "window_energy"),
)
"""(pass flags, energy, output keys, bootstrap label) of the two common-start energy comparisons."""


def _learned_only(grid: tuple[np.ndarray | None, np.ndarray | None]) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``(passed [R, A], energy [R, A])`` restricted to the runs that passed at least one start."""
    ok, energy = grid
    if ok is None or energy is None:
        return ok, energy
    keep = ok.any(axis=1)
    return ok[keep], energy[keep]


def _drops_a_run(*grids: tuple[np.ndarray | None, np.ndarray | None]) -> bool:
    return any(ok is not None and ok.size and not ok.any(axis=1).all() for ok, _ in grids)


def stabilised_starts(stabilise: dict[str, list[dict[str, list]]], reference: str, rng: Rng) -> dict[str, Any]:
    """Stabilised and recovered fractions, and the energy over common starts, per variant.

    Args:
        stabilise: Per variant, the ``stabilise`` record of each evaluated run (``angles``, ``energy_abs``,
            ``stabilised``; from newer evals also ``recovered`` and ``energy_abs_window``), all over the same
            angles.
        reference: The reference variant.
        rng: Generator of a statistic by label.

    Returns:
        Per variant: ``runs``, ``starts``, ``stabilised``, ``fraction``, ``per_run_fraction``,
        ``stabilised_angle`` per run (:func:`recovered_angle` of its stabilised flags); ``recovered``,
        ``recovered_fraction`` and ``recovered_angle`` per run (of its recovered flags; None for older evals);
        and against the reference ``common_angles`` with ``relative_energy`` (energy to stabilise over the
        starts every run of both stabilised) and ``common_recovered_angles`` with ``relative_window_energy``
        (energy over the whole window over the starts every run of both recovered); each of the last four
        also with the suffix ``_learned``: the same over only the runs of both that passed at least one start
        (the interval's ``n`` and ``reference_n`` count them), None when every run did.
    """
    grids: dict[str, dict[str, Any]] = {}
    for variant, runs in stabilise.items():
        angles = [round(float(a), 6) for a in runs[0]["angles"]] if runs else []
        width = len(angles)  # a variant with no evaluated run has a [0, 0] grid (reshape(0, -1) is ambiguous)
        grids[variant] = {
            "angles": angles,
            "stabilised": _grid(runs, "stabilised", width, bool),
            "energy": _grid(runs, "energy_abs", width, float),
            "recovered": _grid(runs, "recovered", width, bool),
            "window": _grid(runs, "energy_abs_window", width, float),
        }
    empty = {"angles": [], "stabilised": None, "energy": None, "recovered": None, "window": None}
    ref = grids.get(reference, empty)
    out: dict[str, Any] = {}
    for variant, g in grids.items():
        ok, recovered, angles = g["stabilised"], g["recovered"], g["angles"]
        entry: dict[str, Any] = {
            "runs": int(ok.shape[0]),
            "starts": int(ok.size),
            "stabilised": int(ok.sum()),
            "fraction": float(ok.mean()) if ok.size else math.nan,
            "per_run_fraction": ok.mean(axis=1).tolist() if ok.size else [],
            "stabilised_angle": [recovered_angle(angles, row) for row in ok],
            "recovered": None if recovered is None else int(recovered.sum()),
            "recovered_fraction": float(recovered.mean()) if recovered is not None and recovered.size else math.nan,
            "recovered_angle": None if recovered is None else [recovered_angle(angles, row) for row in recovered],
            "angles": angles,
        }
        same = angles == ref["angles"]
        for flags, energy, common_key, relative_key, label in _STABILISE_COMPARISONS:
            own = (g[flags], g[energy]) if same else (None, None)
            base = (ref[flags], ref[energy]) if same else (None, None)
            entry[common_key], entry[relative_key] = _common_energy(own, base, angles, rng(f"{label}/{variant}"))
            # A run that passed no start empties the common starts of the whole comparison. The same comparison
            # over the runs that passed at least one, with their counts, says what the others show; None when
            # no run of either variant is dropped (it would equal the above).
            learned = None, None
            if _drops_a_run(own, base):
                learned = _common_energy(
                    _learned_only(own), _learned_only(base), angles, rng(f"{label}_learned/{variant}")
                )
            entry[f"{common_key}_learned"], entry[f"{relative_key}_learned"] = learned
        out[variant] = entry
    return out


# ------------------------------------------------------------------------------------ actuation coefficient


def _pooled(runs: Sequence[tuple[np.ndarray, np.ndarray]]) -> float:
    """``mean E / mean v^2`` over every episode of ``runs`` (each ``(E [K], v [K])``)."""
    if not runs:
        return math.nan
    energy = np.concatenate([e for e, _ in runs])
    velocity = np.concatenate([v for _, v in runs])
    keep = np.isfinite(energy) & np.isfinite(velocity)
    if not keep.any():
        return math.nan
    denominator = float(np.mean(velocity[keep] ** 2))
    return float(np.mean(energy[keep]) / denominator) if denominator > 0 else math.nan


def pooled_actuation(
    episodes: dict[str, list[tuple[np.ndarray, np.ndarray]]], reference: str, rng: Rng
) -> dict[str, Any]:
    """Pooled actuation coefficient per variant and its ratio to the reference's.

    Args:
        episodes: Per variant, per evaluated run, its eval episodes' ``(energy [K], mean velocity [K])``.
        reference: The reference variant.
        rng: Generator of a statistic by label.

    Returns:
        Per variant: ``pooled`` (``mean E / mean v^2``), ``mean_energy``, ``mean_velocity_sq``, ``runs``,
        ``episodes``, ``relative`` (ratio to the reference's pooled value, CI over runs) and ``per_run`` (each run's
        own ``mean E / mean v^2`` over its episodes, in the order of ``episodes``).
    """
    ref = episodes.get(reference, [])
    out: dict[str, Any] = {}
    for variant, runs in episodes.items():

        def ratio(a: Sequence[Any], b: Sequence[Any]) -> float:
            den = _pooled(b)
            return _pooled(a) / den if math.isfinite(den) and den != 0 else math.nan

        point, low, high = _bootstrap_runs(runs, ref, ratio, rng(f"pooled_ac/{variant}"))
        energy = np.concatenate([e for e, _ in runs]) if runs else np.zeros(0)
        velocity = np.concatenate([v for _, v in runs]) if runs else np.zeros(0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            out[variant] = {
                "pooled": _pooled(runs),
                "mean_energy": float(np.nanmean(energy)) if energy.size else math.nan,
                "mean_velocity_sq": float(np.nanmean(velocity**2)) if velocity.size else math.nan,
                "runs": len(runs),
                "episodes": int(energy.size),
                "relative": _interval(point, low, high, n=len(runs), reference_n=len(ref)),
                "per_run": [_pooled([run]) for run in runs],
            }
    return out


# ------------------------------------------------------------------------------------ matched velocity


def _bin_means(runs: Sequence[tuple[np.ndarray, np.ndarray]], edges: np.ndarray) -> np.ndarray:
    """Mean energy of all points of ``runs`` (``(v [K], E [K])`` each) per velocity bin. Shape: ``[B]``."""
    if not runs:
        return np.full(len(edges) - 1, np.nan)
    v = np.concatenate([p[0] for p in runs])
    e = np.concatenate([p[1] for p in runs])
    keep = np.isfinite(v) & np.isfinite(e) & (v >= edges[0]) & (v <= edges[-1])
    idx = np.clip(np.searchsorted(edges, v[keep], side="right") - 1, 0, len(edges) - 2)
    sums = np.bincount(idx, weights=e[keep], minlength=len(edges) - 1)
    counts = np.bincount(idx, minlength=len(edges) - 1)
    means = np.full(len(edges) - 1, np.nan)
    means[counts > 0] = sums[counts > 0] / counts[counts > 0]
    return means


def matched_velocity(
    points: dict[str, list[tuple[np.ndarray, np.ndarray]]],
    reference: str,
    rng: Rng,
    source: str,
    n_bins: int = VELOCITY_BINS,
) -> dict[str, Any]:
    """Energy of each variant in common velocity bins, and its mean per-bin ratio to the reference.

    Args:
        points: Per variant, per run, its ``(velocity [K], energy [K])`` points.
        reference: The reference variant.
        rng: Generator of a statistic by label.
        source: Where the points came from (``periodic evaluations`` or ``training episodes``), for the report.
        n_bins: Bins over the common range ``[max_v p10_v, min_v p90_v]`` of the variants' velocities.

    Returns:
        ``edges``, ``source`` and per variant ``energy`` per bin, ``points`` per bin and ``relative`` (mean over
        the bins both have of energy / reference energy, CI over runs), ``bins_shared``.
    """
    ranges = []
    for runs in points.values():
        v = np.concatenate([p[0] for p in runs]) if runs else np.zeros(0)
        v = v[np.isfinite(v)]
        if v.size:
            ranges.append((float(np.percentile(v, 10)), float(np.percentile(v, 90))))
    lo = max((r[0] for r in ranges), default=math.nan)
    hi = min((r[1] for r in ranges), default=math.nan)
    out: dict[str, Any] = {"source": source, "edges": [], "variants": {}}
    if not (len(ranges) == len(points) and math.isfinite(lo) and math.isfinite(hi) and hi > lo):
        out["note"] = "the variants' velocity ranges do not overlap (or a variant has no points)"
        return out
    edges = np.linspace(lo, hi, n_bins + 1)
    out["edges"] = edges.tolist()
    ref = points.get(reference, [])
    ref_means = _bin_means(ref, edges)
    for variant, runs in points.items():
        means = _bin_means(runs, edges)

        def ratio(a: Sequence[Any], b: Sequence[Any]) -> float:
            own, base = _bin_means(a, edges), _bin_means(b, edges)
            shared = np.isfinite(own) & np.isfinite(base) & (base > 0)
            return float(np.mean(own[shared] / base[shared])) if shared.any() else math.nan

        point, low, high = _bootstrap_runs(runs, ref, ratio, rng(f"matched_velocity/{variant}"))
        counts = []
        for k in range(n_bins):
            v = np.concatenate([p[0] for p in runs]) if runs else np.zeros(0)
            inside = (v >= edges[k]) & ((v < edges[k + 1]) if k < n_bins - 1 else (v <= edges[k + 1]))
            counts.append(int(inside.sum()))
        out["variants"][variant] = {
            "energy": means.tolist(),
            "points": counts,
            "bins_shared": int((np.isfinite(means) & np.isfinite(ref_means)).sum()),
            "relative": _interval(point, low, high, n=len(runs), reference_n=len(ref)),
        }
    return out


# ------------------------------------------------------------------------------------ matched tracking

TRACKING_FIELDS = (
    "mean_forward_velocity",
    "matched_error",
    "energy_abs_per_step",
    "energy_per_meter",
    "action_change",
    "action_max",
    "violation_fraction",
)
"""Per-command fields of a tracking row averaged over the runs that track that command."""


def _tracking_row(row: dict[str, Any]) -> dict[str, Any]:
    """A tracking row with ``matched_error`` (older rows are velocity rows: their ``tracking_error_vx``)."""
    return row if "matched_error" in row else row | {"matched_error": row.get("tracking_error_vx")}


def _command_key(command: Sequence[float]) -> str:
    return ",".join(f"{float(c):g}" for c in command)


def _tracking_energy(runs: Sequence[dict[str, dict[str, Any]]], command: str) -> float:
    values = [r[command]["energy_abs_per_step"] for r in runs if command in r and r[command]["tracks"]]
    return float(np.mean(values)) if values else math.nan


def _energy_ratio(own: Sequence[Any], ref: Sequence[Any], command: str) -> float:
    """Mean energy per step of ``own``'s tracking runs / ``ref``'s at ``command`` (NaN where either has none)."""
    base = _tracking_energy(ref, command)
    return _tracking_energy(own, command) / base if base > 0 else math.nan


def matched_tracking(tracking: dict[str, list[dict[str, Any]]], reference: str, rng: Rng) -> dict[str, Any]:
    """Tracking and energy per command at fixed commands, and the energy ratio at matched tracking.

    Args:
        tracking: Per variant, the ``tracking`` section of each evaluated run's eval summary (``rows`` with
            ``command``, ``tracks``, ``energy_abs_per_step`` and :data:`TRACKING_FIELDS`; ``quantity``, ``unit``,
            ``tolerance``).
        reference: The reference variant.
        rng: Generator of a statistic by label.

    Returns:
        ``commands`` (``"c0,c1,c2"`` keys), ``quantity``, ``unit`` and ``tolerance`` of the protocol, and per
        variant ``runs``, per command ``tracking`` (runs that track), ``fell``, ``tracked`` (the quantity's
        mean over the tracking runs), the means of :data:`TRACKING_FIELDS` over the tracking runs, and
        ``relative_energy`` (energy per step / the reference's, CI over runs); ``relative`` is the mean of the
        per-command ratios over the commands both track, with its CI (runs resampled, all commands together).
    """
    by_variant = {
        v: [{_command_key(row["command"]): _tracking_row(row) for row in section["rows"]} for section in sections]
        for v, sections in tracking.items()
    }
    commands = list(dict.fromkeys(k for runs in by_variant.values() for run in runs for k in run))
    sections = [section for runs in tracking.values() for section in runs]
    first = sections[0] if sections else {}
    ref = by_variant.get(reference, [])
    out: dict[str, Any] = {
        "commands": commands,
        "quantity": first.get("quantity", "forward_velocity"),  # older sections: the velocity protocol
        "unit": first.get("unit", "m/s"),
        "tolerance": first.get("tolerance"),
        "variants": {},
    }
    for variant, runs in by_variant.items():
        entry: dict[str, Any] = {"runs": len(runs), "commands": {}}
        for command in commands:
            rows = [r[command] for r in runs if command in r]
            tracking_rows = [row for row in rows if row["tracks"]]
            cell: dict[str, Any] = {
                "runs": len(rows),
                "tracking": len(tracking_rows),
                "fell": sum(bool(row["fell"]) for row in rows),
            }
            for name in TRACKING_FIELDS:
                values = finite_values([as_float(row.get(name)) for row in tracking_rows])
                cell[name] = float(values.mean()) if values.size else math.nan
            tracked = [row["tracked"] for row in tracking_rows if row.get("tracked")]
            cell["tracked"] = [float(x) for x in np.mean(tracked, axis=0)] if tracked else None

            def one(a: Sequence[Any], b: Sequence[Any], command: str = command) -> float:
                return _energy_ratio(a, b, command)

            point, low, high = _bootstrap_runs(runs, ref, one, rng(f"matched_tracking/{variant}/{command}"))
            cell["relative_energy"] = _interval(point, low, high, n=len(tracking_rows))
            entry["commands"][command] = cell

        def mean_ratio(a: Sequence[Any], b: Sequence[Any]) -> float:
            ratios = [x for x in (_energy_ratio(a, b, c) for c in commands) if math.isfinite(x)]
            return float(np.mean(ratios)) if ratios else math.nan

        point, low, high = _bootstrap_runs(runs, ref, mean_ratio, rng(f"matched_tracking/{variant}"))
        shared = [c for c in commands if math.isfinite(_energy_ratio(runs, ref, c))]
        entry["relative"] = _interval(point, low, high, n=len(runs), reference_n=len(ref), commands=shared)
        out["variants"][variant] = entry
    return out


# ------------------------------------------------------------------------------------ time to target


def threshold_target(reference_curve: np.ndarray, fraction: float) -> float:
    """``fraction`` of the reference's final value (its curve's last finite bin).

    A final value <= 0 (a return that stays negative) has no meaningful fraction; then the target is that
    fraction of the way from the curve's first finite value to its last.

    >>> threshold_target(np.array([np.nan, 1.0, 3.0, 4.0]), 0.5)
    2.0
    >>> threshold_target(np.array([-10.0, -6.0, -2.0]), 0.5)
    -6.0
    """
    finite = reference_curve[np.isfinite(reference_curve)]
    if not finite.size:
        return math.nan
    final = float(finite[-1])
    if final > 0:
        return fraction * final
    return float(finite[0] + fraction * (final - finite[0]))


def threshold_times(
    curves: dict[str, dict[str, np.ndarray]], bin_ends: np.ndarray, reference: str, rng: Rng
) -> dict[str, Any]:
    """Steps to reach each of :data:`FRACTIONS` of the reference's final value, per run and relative.

    Args:
        curves: Per variant, per seed (string), the run's binned learning curve. Shape of each: ``[B]``.
        bin_ends: Step count at each bin's end. Shape: ``[B]``.
        reference: The reference variant.
        rng: Generator of a statistic by label.

    Returns:
        ``{"<fraction>": {"target": t, "variants": {v: {"per_seed", "reached", "n", "relative"}}}}``.
    """
    from bfc.metrics.formulas import timesteps_to_reach

    ref_runs = list(curves.get(reference, {}).values())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        ref_mean = np.nanmean(np.asarray(ref_runs), axis=0) if ref_runs else np.full(len(bin_ends), np.nan)
    out: dict[str, Any] = {}
    for fraction in FRACTIONS:
        target = threshold_target(np.asarray(ref_mean, dtype=np.float64), fraction)
        times = {
            v: {seed: timesteps_to_reach(bin_ends, curve, target) for seed, curve in runs.items()}
            for v, runs in curves.items()
        }
        ref_times = [t for t in times.get(reference, {}).values() if math.isfinite(t)]
        entry: dict[str, Any] = {"target": target, "variants": {}}
        for v, per_seed in times.items():
            reached = [t for t in per_seed.values() if math.isfinite(t)]

            def ratio(a: Sequence[float], b: Sequence[float]) -> float:
                return float(np.mean(a) / np.mean(b)) if a and b and np.mean(b) > 0 else math.nan

            point, low, high = _bootstrap_runs(reached, ref_times, ratio, rng(f"time_{fraction}/{v}"))
            entry["variants"][v] = {
                "per_seed": per_seed,
                "reached": len(reached),
                "n": len(per_seed),
                "mean_timesteps": float(np.mean(reached)) if reached else math.nan,
                "relative": _interval(point, low, high, reference_reached=len(ref_times)),
            }
        out[str(fraction)] = entry
    return out
