"""``make demo``: the main job end to end, with the ``bfc`` commands a user runs, one result line per step.

1. ``bfc compile`` every bundled spec (``specs/*/*.yaml``; lock files into ``runs/demo/locks``).
2. ``bfc inspect bounds`` the Go1 URDF against its MJCF.
3. ``bfc train`` PPO on CartPole-v1 shaped by ``specs/cartpole/quadratic.yaml``, a short budget at a time
   (``--resume``), until ``bfc evaluate`` says it balances: a mean task return of at least 475 (Gymnasium's
   "solved" threshold for CartPole-v1, whose episodes end at 500).
4. ``bfc export`` a committed Go1 velocity policy that walks (``results/go1/velocity-cpu/exponential/seed_1``,
   the CPU recipe's exponential seed 1) into a deploy bundle, run it for 5 s at 0.5 m/s with
   ``bfc deploy go1 --backend sim`` and print its tracking figures from the deploy's ``summary.json``.

Everything is written under ``runs/demo/`` (removed first); nothing in the repository changes. Exit code 1
if any step failed (the other steps still run). About 1.5 minutes on a quiet 2-core machine.
Run: ``python benchmarks/demo.py`` (``make demo`` does, after installing).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BFC = str(Path(sys.executable).parent / "bfc")
OUT = Path("runs") / "demo"
"""Relative to the repository root, which every command runs in."""

CARTPOLE_SPEC = Path("specs/cartpole/quadratic.yaml")
BALANCED = 475.0
"""Mean task return that counts as balancing CartPole-v1 (episodes are cut at 500 steps)."""
TRAIN_CHUNK, TRAIN_MAX = 20_000, 60_000
"""Steps per training round and the most the demo spends before it gives up."""
GO1_RUN = Path("results/go1/velocity-cpu/exponential/seed_1")
DEPLOY_SECONDS = 5


@dataclass
class Step:
    """What one step reports: a result line, and whether it worked."""

    ok: bool
    line: str


def bfc(*args: str | Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """Run ``bfc ARGS`` in the repository root, capturing its output."""
    argv = [BFC, *(str(a) for a in args)]
    return subprocess.run(argv, cwd=REPO, capture_output=True, text=True, timeout=timeout, check=False)


def failure(what: str, done: subprocess.CompletedProcess[str]) -> Step:
    """A failed command as a step result: its exit code and the last lines it printed."""
    tail = (done.stderr.strip() or done.stdout.strip()).splitlines()[-3:]
    return Step(False, f"{what} FAILED (exit {done.returncode}): {' | '.join(tail)}")


def compile_one(spec: Path) -> tuple[Path, subprocess.CompletedProcess[str]]:
    return spec, bfc("compile", spec, "-o", OUT / "locks" / f"{spec.parent.name}-{spec.stem}.lock.json")


def compile_all() -> Step:
    """``bfc compile`` every bundled spec, as many at a time as there are CPUs."""
    specs = sorted(p.relative_to(REPO) for p in (REPO / "specs").rglob("*.yaml"))
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        results = list(pool.map(compile_one, specs))
    failed = [(spec, done) for spec, done in results if done.returncode != 0]
    if failed:
        spec, done = failed[0]
        return failure(f"{len(failed)}/{len(specs)} specs failed to compile, first {spec}:", done)
    warned = sum("WARNING" in done.stdout for _, done in results)
    return Step(True, f"{len(specs)}/{len(specs)} bundled specs compiled ({warned} with a printed warning)")


def inspect_go1() -> Step:
    """``bfc inspect bounds`` of the Go1 URDF against its MJCF, counted from the JSON rows."""
    done = bfc("inspect", "bounds", "robots/go1/go1.urdf", "--compare", "robots/go1/go1.xml", "--json")
    if done.returncode != 0:
        return failure("inspect", done)
    rows = json.loads(done.stdout)
    values = sum(len(r["differs"]) for r in rows)
    joints = sum(1 for r in rows if r["differs"])
    return Step(True, f"go1.urdf vs go1.xml: {values} value(s) differ in {joints} of {len(rows)} joints")


def eval_return(run: Path) -> float:
    """Mean task return of the run's last ``bfc evaluate``."""
    summary = json.loads((REPO / run / "eval" / "summary.json").read_text(encoding="utf-8"))
    return float(summary["mean"]["return_vanilla"])


def train_until_balanced() -> Step:
    """Train in rounds of :data:`TRAIN_CHUNK` steps (resuming) and evaluate after each, until it balances."""
    run = OUT / "cartpole"
    start = time.perf_counter()
    budget, mean = 0, float("nan")
    while budget < TRAIN_MAX:
        budget += TRAIN_CHUNK
        resume = ["--resume"] if budget > TRAIN_CHUNK else []
        done = bfc("train", CARTPOLE_SPEC, "--timesteps", str(budget), "--seed", "0", "--out", run, *resume)
        if done.returncode != 0:
            return failure(f"train to {budget} steps", done)
        done = bfc("evaluate", run, "--episodes", "5")
        if done.returncode != 0:
            return failure(f"evaluate after {budget} steps", done)
        mean = eval_return(run)
        if mean >= BALANCED:
            took = time.perf_counter() - start
            return Step(
                True,
                f"PPO on CartPole-v1 ({CARTPOLE_SPEC}) balances after {budget:,} steps: mean return {mean:.1f} "
                f"over 5 deterministic episodes (>= {BALANCED:g}); {took:.0f} s with evaluation; run in {run}",
            )
    return Step(False, f"CartPole did not balance within {TRAIN_MAX:,} steps: mean return {mean:.1f} < {BALANCED:g}")


def deploy_go1() -> Step:
    """Export the committed Go1 policy into a bundle and run it in the sim deploy for a few seconds."""
    bundle = OUT / "go1-bundle"
    done = bfc("export", GO1_RUN, "-o", bundle)
    if done.returncode != 0:
        return failure(f"export of {GO1_RUN}", done)
    log = OUT / "go1-deploy"
    done = bfc("deploy", "go1", bundle, "--backend", "sim", "--duration", str(DEPLOY_SECONDS),
               "--command", "0.5,0,0", "--log", log)  # fmt: skip
    if done.returncode != 0 or not (REPO / log / "summary.json").is_file():
        return failure(f"deploy of {bundle}", done)
    summary = json.loads((REPO / log / "summary.json").read_text())
    return Step(
        True,
        f"{GO1_RUN} exported and run {DEPLOY_SECONDS} s at 0.5 m/s: v_x {summary['mean_forward_velocity']:.2f} m/s, "
        f"mean |v - c| {summary['tracking_error']:.3f} m/s, {summary['energy_per_step']:.2f} J per step, "
        f"trip {summary['trip']}; log in {log}",
    )


STEPS: tuple[tuple[str, Callable[[], Step]], ...] = (
    ("compile", compile_all),
    ("inspect", inspect_go1),
    ("train + evaluate", train_until_balanced),
    ("deploy", deploy_go1),
)


def main() -> int:
    """Run every step, print one line each, return the exit code."""
    shutil.rmtree(REPO / OUT, ignore_errors=True)
    (REPO / OUT / "locks").mkdir(parents=True)
    start = time.perf_counter()
    failed = 0
    for name, step in STEPS:
        t0 = time.perf_counter()
        try:
            result = step()
        except (subprocess.TimeoutExpired, OSError, ValueError, KeyError) as e:  # report it, run the rest
            result = Step(False, f"FAILED: {type(e).__name__}: {e}")
        failed += not result.ok
        print(f"[{'ok' if result.ok else 'FAIL'}] {name} ({time.perf_counter() - t0:.0f} s): {result.line}", flush=True)
    verdict = "all steps passed" if not failed else f"{failed} step(s) failed"
    print(f"demo: {verdict} in {time.perf_counter() - start:.0f} s; outputs in {OUT}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
