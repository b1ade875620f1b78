"""Overhead of barrier shaping, measured side by side in one run (not a timed test).

1. The shaping wrapper on a single HalfCheetah-v5 env: seconds per step of ``bfc.make_env(halfcheetah-exp)``
   divided by seconds per step of the same ``gymnasium.make("HalfCheetah-v5")`` (target <= 1.03).
2. The compiled torch barrier at N=4096, D=12 (exponential, analytic hdot, overflow guards and NaN check
   on) against a hand-written torch expression of the same formula without guards (target <= 1.2).

Both measurements interleave the two contenders in alternating rounds and report the median round, so
drifting machine load hits both alike. Run: ``python benchmarks/overhead.py`` (or ``make bench``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

REPO = Path(__file__).resolve().parents[1]


def interleaved(contenders: dict[str, Callable[[], None]], rounds: int, warmup: int = 2) -> dict[str, float]:
    """Median seconds per call of each contender, run in alternating rounds."""
    for _ in range(warmup):
        for fn in contenders.values():
            fn()
    samples: dict[str, list[float]] = {name: [] for name in contenders}
    for r in range(rounds):
        order = list(contenders.items()) if r % 2 == 0 else list(reversed(contenders.items()))
        for name, fn in order:
            start = time.perf_counter()
            fn()
            samples[name].append(time.perf_counter() - start)
    return {name: statistics.median(values) for name, values in samples.items()}


def wrapper_overhead(steps_per_round: int, rounds: int) -> dict[str, float]:
    import gymnasium as gym

    import bfc

    spec = REPO / "specs/walkers/halfcheetah-exp.yaml"
    bare = gym.make("HalfCheetah-v5")
    shaped = bfc.make_env(spec)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(steps_per_round, 6)).astype(np.float32)

    def runner(env: gym.Env) -> Callable[[], None]:
        env.reset(seed=0)

        def run() -> None:
            for a in actions:
                _, _, terminated, truncated, _ = env.step(a)
                if terminated or truncated:
                    env.reset()

        return run

    times = interleaved({"bare": runner(bare), "shaped": runner(shaped)}, rounds)
    barrier_only = shaped._evaluate  # the per-step barrier evaluation alone
    obs = np.asarray(shaped.unwrapped._get_obs(), dtype=np.float64)

    def evaluate_only() -> None:
        for _ in range(steps_per_round):
            barrier_only(obs, None)

    times |= interleaved({"barrier": evaluate_only}, rounds)
    return {k: v / steps_per_round for k, v in times.items()}


def batched_overhead(n: int, d: int, calls: int, rounds: int) -> dict[str, float]:
    from bfc.barrier import Barrier, BarrierTerm

    torch.set_num_threads(torch.get_num_threads())
    gen = torch.Generator().manual_seed(0)
    obs = 0.5 * torch.randn(n, 2 * d + 5, generator=gen)  # inside the exponent clip, so both agree
    lower = torch.full((d,), -0.8)
    upper = torch.full((d,), 0.9)
    a, b, gamma = 0.1, 10.0, 1.0
    term = BarrierTerm(
        name="joints",
        kernel_name="exponential",
        params={"a": a, "b": b, "max_exponent": 30.0},
        entry_names=tuple(f"q{i}" for i in range(d)),
        obs_indices=tuple(range(5, 5 + d)),
        velocity_indices=tuple(range(5 + d, 5 + 2 * d)),
        lower=tuple(lower.tolist()),
        upper=tuple(upper.tolist()),
        gamma=gamma,
    )
    barrier = Barrier(terms=(term,), dt=0.02)
    unchecked = Barrier(terms=(term,), dt=0.02, check_nan=False)

    def hand_written() -> torch.Tensor:
        q, qd = obs[:, 5 : 5 + d], obs[:, 5 + d : 5 + 2 * d]
        e_hi, e_lo = torch.exp(b * (q - upper)), torch.exp(b * (lower - q))
        h = (a * (1.0 - e_hi - e_lo)).sum(-1)
        return (a * b * (e_lo - e_hi) * qd).sum(-1) + gamma * h

    torch.testing.assert_close(barrier(obs).reward, hand_written(), rtol=1e-4, atol=1e-3)  # float32, other op order

    def loop(fn: Callable[[], object]) -> Callable[[], None]:
        def run() -> None:
            for _ in range(calls):
                fn()

        return run

    contenders = {"hand": loop(hand_written), "compiled": loop(lambda: barrier(obs))}
    contenders["unchecked"] = loop(lambda: unchecked(obs))
    times = interleaved(contenders, rounds)
    return {k: v / calls for k, v in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="env steps per round")
    parser.add_argument("--rounds", type=int, default=21)
    parser.add_argument("--calls", type=int, default=200, help="batched barrier calls per round")
    args = parser.parse_args()

    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, numpy {np.__version__}")
    w = wrapper_overhead(args.steps, args.rounds)
    print("\n[1] shaping wrapper on HalfCheetah-v5 (single env, exponential barrier on 6 joints)")
    print(f"    bare step          {w['bare'] * 1e6:8.2f} us")
    print(f"    shaped step        {w['shaped'] * 1e6:8.2f} us")
    print(f"    barrier eval alone {w['barrier'] * 1e6:8.2f} us")
    print(f"    ratio shaped/bare  {w['shaped'] / w['bare']:8.3f}   (target <= 1.03)")

    t = batched_overhead(4096, 12, args.calls, args.rounds)
    print("\n[2] batched torch barrier, N=4096, D=12 (exponential, analytic hdot)")
    print(f"    hand-written       {t['hand'] * 1e6:8.2f} us")
    print(f"    compiled bfc       {t['compiled'] * 1e6:8.2f} us")
    print(f"    ratio compiled/hand {t['compiled'] / t['hand']:7.3f}   (target <= 1.2)")
    print(f"    without NaN check   {t['unchecked'] * 1e6:8.2f} us, ratio {t['unchecked'] / t['hand']:.3f}")


if __name__ == "__main__":
    main()
