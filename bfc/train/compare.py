"""``bfc compare``: train every variant of a spec over a list of seeds, in parallel processes, then report.

Layout of the output directory (shared by ``bfc report``):

    <out>/compare.json            what was asked: spec, variants, seeds, budget
    <out>/<variant>/seed_<k>/     one run directory per variant and seed (see bfc.train.rundir)
    <out>/report.md, *.png        written by bfc.evaluate.report

Each run is a separate ``bfc train ... --resume`` process, so a killed compare continues where every
run left off, and a failed run is reported instead of silently dropped.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from bfc.compiler.lock import write_json_atomic
from bfc.errors import BfcError
from bfc.spec.load import load_spec
from bfc.train.variants import ALIASES, VARIANTS

__all__ = ["RunRequest", "compare", "parse_seeds", "plan_runs"]


def parse_seeds(text: str) -> list[int]:
    """``"0-4"`` -> ``[0, 1, 2, 3, 4]``; ``"1,3,7"`` -> ``[1, 3, 7]``; ``"0-2,9"`` -> ``[0, 1, 2, 9]``.

    Raises:
        BfcError: Not a list of non-negative integers or ranges.
    """
    seeds: list[int] = []
    try:
        for part in text.split(","):
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if hi < lo:
                    raise ValueError
                seeds += range(lo, hi + 1)
            else:
                seeds.append(int(part))
    except ValueError as e:
        raise BfcError(f"cannot read seeds {text!r}", field="--seeds", fix="write e.g. 0-4 or 0,1,2") from e
    if any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise BfcError(f"seeds {text!r} must be distinct and >= 0", field="--seeds", fix="write e.g. 0-4")
    return seeds


@dataclass(frozen=True)
class RunRequest:
    """One training run of a comparison."""

    variant: str
    seed: int
    out: Path

    def command(self, spec: Path, timesteps: int | None) -> list[str]:
        """The ``bfc train`` command line of this run."""
        cmd = [sys.executable, "-m", "bfc.cli", "train", str(spec), "--variant", self.variant]
        cmd += ["--seed", str(self.seed), "--out", str(self.out), "--resume"]
        return cmd + (["--timesteps", str(timesteps)] if timesteps else [])


def plan_runs(out: Path, variants: list[str], seeds: list[int]) -> list[RunRequest]:
    """Every (variant, seed) pair, seeds interleaved so partial results cover every variant."""
    names = [ALIASES.get(v, v) for v in variants]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        raise BfcError(f"unknown variants {unknown}", field="--variants", fix=f"use some of {', '.join(VARIANTS)}")
    return [RunRequest(v, s, out / v / f"seed_{s}") for s in seeds for v in names]


def _run_one(request: RunRequest, spec: Path, timesteps: int | None, retries: int) -> tuple[RunRequest, int]:
    request.out.mkdir(parents=True, exist_ok=True)
    log = request.out / "train.log"
    code = 1
    for _attempt in range(retries + 1):
        with log.open("a", encoding="utf-8") as f:
            f.write(f"--- {time.strftime('%Y-%m-%dT%H:%M:%S')} {' '.join(request.command(spec, timesteps))}\n")
            f.flush()
            code = subprocess.call(request.command(spec, timesteps), stdout=f, stderr=subprocess.STDOUT)
        if code == 0:
            break
    return request, code


def compare(
    spec: str | Path,
    out: str | Path,
    seeds: list[int],
    variants: list[str],
    timesteps: int | None = None,
    jobs: int = 1,
    retries: int = 1,
    report: bool = True,
) -> dict[str, int]:
    """Train all runs (``jobs`` at a time; a failed run is retried ``retries`` times, resuming), then report.

    Returns:
        Exit code of every run, by ``<variant>/seed_<k>``.
    """
    spec = Path(spec).resolve()
    load_spec(spec)  # fail fast on a bad spec, before any process starts
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = plan_runs(out, variants, seeds)
    shown = os.path.relpath(spec) if not os.path.relpath(spec).startswith("..") else str(spec)
    write_json_atomic(
        out / "compare.json",
        {"spec": shown, "variants": sorted({r.variant for r in runs}, key=[r.variant for r in runs].index),
         "seeds": seeds, "timesteps": timesteps, "jobs": jobs},
    )  # fmt: skip
    results: dict[str, int] = {}
    with ThreadPoolExecutor(max_workers=max(jobs, 1)) as pool:
        for request, code in pool.map(lambda r: _run_one(r, spec, timesteps, retries), runs):
            key = f"{request.variant}/seed_{request.seed}"
            results[key] = code
            print(f"{key}: {'finished' if code == 0 else f'FAILED (exit {code}), see {request.out}/train.log'}")
    if report:
        from bfc.evaluate.report import write_report

        write_report(out)
    return results
