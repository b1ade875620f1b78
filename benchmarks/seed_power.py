"""Would more seeds tell a comparison's relative actuation coefficient from 1? A rough power estimate.

Reads a comparison's ``summary.json`` (written by ``bfc compare`` / ``bfc report``): each run's own pooled actuation
coefficient, the numbers of the report's per-seed table (``paper.pooled_actuation.<variant>.per_seed``). For each
shaped variant and each seed count n, it simulates futures in which the comparison grows to n seeds per arm: the
runs so far are kept, each new one is drawn from a normal fit of its arm's runs (their mean and sample std). In
each future it takes the 95% percentile-bootstrap CI of the ratio of run means (variant / vanilla, runs resampled
per arm) and counts how often that CI lies wholly below 1 (the paper's direction) or wholly above it.

It assumes the arms' means and spread hold as measured, which five seeds pin down only loosely, so read the output
as an order of magnitude. The ratio of run means stands in for the report's pooled ratio (which pools episodes
over runs) and can differ from it by a few hundredths.

Run: ``python benchmarks/seed_power.py results/walkers-ppo-10m/halfcheetah [--seeds 10,20] [--futures 400]``
(reads JSON only; no training; a few seconds).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from bfc.experiment.statistics import bootstrap_ratio

REFERENCE = "vanilla"
BOOTSTRAP = 800
"""Bootstrap resamples per simulated future (the CI's ends move by about 0.01 between 800 and 10,000)."""


def per_seed_coefficients(summary: dict[str, Any]) -> dict[str, np.ndarray]:
    """Per variant, its runs' pooled actuation coefficients, shape ``[runs]`` (runs without one left out).

    Raises:
        ValueError: The summary has no per-seed coefficients (not a walker comparison, or written before bfc drew
            the per-seed table), or none for the reference.
    """
    pooled = (summary.get("paper") or {}).get("pooled_actuation") or {}
    out = {}
    for variant, entry in pooled.items():
        values = [v for v in (entry.get("per_seed") or {}).values() if isinstance(v, int | float) and np.isfinite(v)]
        if values:
            out[variant] = np.asarray(values, dtype=np.float64)
    if REFERENCE not in out:
        raise ValueError("no per-seed actuation coefficients of vanilla runs")
    return out


def ratio_ci(arm: np.ndarray, reference: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """95% percentile-bootstrap CIs of ``mean(arm) / mean(reference)``, one per future (the reports' own bootstrap).

    Args:
        arm: Shape ``[F, n]``: F futures of n runs each.
        reference: Shape ``[F, m]``.
        rng: Draws the resamples.

    Returns:
        Shape ``[F, 2]``: each future's CI (low, high).
    """
    cis = [bootstrap_ratio(a, b, rng, n_boot=BOOTSTRAP)[1:] for a, b in zip(arm, reference, strict=True)]
    return np.asarray(cis, dtype=np.float64).reshape(len(cis), 2)


def grow(runs: np.ndarray, n: int, futures: int, rng: np.random.Generator) -> np.ndarray:
    """``futures`` copies of ``runs`` grown to ``n`` runs each from a normal fit; shape ``[futures, max(n, runs)]``."""
    extra = max(n - runs.size, 0)
    spread = runs.std(ddof=1) if runs.size > 1 else 0.0
    drawn = rng.normal(runs.mean(), spread, (futures, extra))
    return np.concatenate([np.broadcast_to(runs, (futures, runs.size)), drawn], axis=1)


def power(
    coefficients: dict[str, np.ndarray], seeds: list[int], futures: int, rng: np.random.Generator
) -> list[dict[str, Any]]:
    """Per shaped variant: its runs, ratio of run means, and per seed count the share of futures whose CI excludes 1."""
    reference = coefficients[REFERENCE]
    rows = []
    for variant, runs in coefficients.items():
        if variant == REFERENCE:
            continue
        row: dict[str, Any] = {"variant": variant, "runs": int(runs.size), "reference_runs": int(reference.size),
                               "ratio_of_means": float(runs.mean() / reference.mean()), "by_seeds": {}}  # fmt: skip
        for n in seeds:
            ci = ratio_ci(grow(runs, n, futures, rng), grow(reference, n, futures, rng), rng)
            row["by_seeds"][n] = {"below": float(np.mean(ci[:, 1] < 1)), "above": float(np.mean(ci[:, 0] > 1))}
        rows.append(row)
    return rows


def render(directory: Path, rows: list[dict[str, Any]], seeds: list[int], futures: int) -> str:
    head = " | ".join(f"n = {n}: CI below 1 / above 1" for n in seeds)
    title = f"Seed power for {directory} ({futures} futures per cell; new seeds from a normal fit of each arm)"
    lines = [title, "", f"| variant | runs (vanilla) | ratio of run means | {head} |", "|---" * (3 + len(seeds)) + "|"]
    for row in rows:
        cells = " | ".join(f"{row['by_seeds'][n]['below']:.2f} / {row['by_seeds'][n]['above']:.2f}" for n in seeds)
        lines.append(f"| {row['variant']} | {row['runs']} ({row['reference_runs']}) | {row['ratio_of_means']:.2f} | "
                     f"{cells} |")  # fmt: skip
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory", type=Path, help="A comparison directory (with summary.json).")
    parser.add_argument("--seeds", default="10,20", help="Seed counts per arm to simulate, e.g. 10,20.")
    parser.add_argument("--futures", type=int, default=400, help="Simulated futures per cell.")
    args = parser.parse_args(argv)
    path = args.directory / "summary.json"
    try:
        seeds = [int(part) for part in args.seeds.split(",") if part.strip()]
        if not seeds or min(seeds) < 2 or args.futures < 1:
            raise ValueError("--seeds needs whole numbers of at least 2 and --futures a positive one")
        summary = json.loads(path.read_text(encoding="utf-8"))
        coefficients = per_seed_coefficients(summary)
    except (OSError, ValueError) as error:  # json.JSONDecodeError is a ValueError
        print(f"seed_power: {path}: {error}. Give a comparison directory whose summary.json was written by "
              "`bfc report` (rerun `bfc report DIR --no-evaluate` to add the per-seed coefficients) and "
              "--seeds such as 10,20.", file=sys.stderr)  # fmt: skip
        return 2
    rows = power(coefficients, seeds, args.futures, np.random.default_rng(20240513))
    print(render(args.directory, rows, seeds, args.futures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
